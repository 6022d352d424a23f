"""Host memory the device uses in place: a numpy array's own pages imported as a buffer
(VK_EXT_external_memory_host), and huge pages for large fresh allocations.

Under a CPU driver device memory is host memory, and lavapipe takes each allocation from
malloc: anything large is a fresh anonymous mapping, so the first write to each 4 KiB page
is a page fault and the kernel zeroes the page. Measured with a 4096² RGBA8 texture (64 MiB)
on Mesa 22.3 lavapipe: writing a new staging buffer took 42 ms against 7 ms once its pages
existed, and the copy into a new image 45 ms against 8. Two ways around it:

* `HostBuffer` imports the pages of an array the host already holds, so the GPU copies
  from the array itself: no staging buffer to fill (the page-aligned span around the array
  is imported; ``offset`` says where the array starts in it).
* `advise_huge_pages` asks Linux for transparent huge pages (``madvise(MADV_HUGEPAGE)``)
  on a new mapping before it is first written: one fault and one zeroing per 2 MiB instead
  of 512 faults (the same 64 MiB: 10 ms to write). It takes effect where
  ``/sys/kernel/mm/transparent_hugepage/enabled`` is ``madvise`` or ``always``.
"""

from __future__ import annotations

import ctypes
import sys
from typing import Any

import numpy as np

from ..errors import AllocationError
from ._vk import ffi, vk
from .device import Device
from .memory import Buffer

HOST_ALLOCATION = 0x80  # VK_EXTERNAL_MEMORY_HANDLE_TYPE_HOST_ALLOCATION_BIT_EXT
HUGE_PAGE = 2 << 20  # x86-64 and arm64 (4 KiB base pages): a PMD-sized transparent huge page
_MADV_HUGEPAGE = 14
_HOST_VISIBLE = vk.VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT


def advise_huge_pages(address: int, size: int) -> bool:
    """Ask for huge pages on the 2 MiB-aligned part of ``[address, address + size)``, which
    nothing may have written yet; False where the advice cannot apply (not Linux, no
    aligned 2 MiB inside, or the kernel refused)."""
    lo = -(-address // HUGE_PAGE) * HUGE_PAGE
    hi = (address + size) // HUGE_PAGE * HUGE_PAGE
    if hi <= lo or not sys.platform.startswith("linux"):
        return False
    try:
        madvise = ctypes.CDLL(None).madvise
    except (OSError, AttributeError):
        return False
    madvise.argtypes = (ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int)
    madvise.restype = ctypes.c_int
    return madvise(lo, hi - lo, _MADV_HUGEPAGE) == 0


def advise_device_memory(device: Device, memory: object, size: int, type_bits: int) -> bool:
    """`advise_huge_pages` for a new device allocation of ``size`` bytes on a CPU device
    (mapped for the call; ``type_bits``: its requirements' memory types, to check that it is
    host-visible). False, and nothing done, on other devices."""
    if device.info.device_type != "cpu" or size < HUGE_PAGE:
        return False
    index = device.memory_type(type_bits, vk.VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT)
    if not device.memory_properties.memoryTypes[index].propertyFlags & _HOST_VISIBLE:
        return False
    mapped = vk.vkMapMemory(device.device, memory, 0, size, 0)
    try:
        return advise_huge_pages(_address(mapped), size)
    finally:
        del mapped
        vk.vkUnmapMemory(device.device, memory)


def _address(buffer: Any) -> int:
    return int(ffi.cast("uintptr_t", ffi.from_buffer(buffer)))


class HostBuffer(Buffer):
    """A buffer whose memory is the pages of ``array`` (VK_EXT_external_memory_host): the
    GPU reads the array itself. The import starts at the page boundary below the array, so
    the array's bytes begin at ``offset``; the buffer keeps a reference to the array, which
    must not change until the GPU work that reads it has completed.

    `importable` says whether the device and the array allow it (the extension enabled,
    the array C-contiguous and 4-byte aligned, as copies and word reads need)."""

    def __init__(self, device: Device, array: np.ndarray, usage: int, name: str = "buffer") -> None:
        if not self.importable(device, array):
            raise ValueError(
                f"buffer {name!r}: this array cannot be imported as device memory (it must "
                "be non-empty, C-contiguous and 4-byte aligned, on a device with "
                "VK_EXT_external_memory_host)"
            )
        device.check_open()
        self.device = device
        self.name = name
        self.array: np.ndarray | None = array
        self.defer(self._release_array)  # last: the memory lives in the array's pages
        align = device.host_import_alignment
        start = int(array.ctypes.data)
        base = start // align * align
        self.offset = start - base
        self.size = -(-(self.offset + array.nbytes) // align) * align
        dev = device.device
        self.buffer = vk.vkCreateBuffer(
            dev,
            vk.VkBufferCreateInfo(
                pNext=vk.VkExternalMemoryBufferCreateInfo(handleTypes=HOST_ALLOCATION),
                size=self.size,
                usage=usage,
                sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE,
            ),
            None,
        )
        self.defer(device.undo(vk.vkDestroyBuffer, self.buffer))
        self.memory = self._import(dev, self.buffer, ffi.cast("void *", base))
        self.defer(device.undo(vk.vkFreeMemory, self.memory))
        self._bind_and_map()

    def _import(self, dev: object, buffer: object, pointer: object) -> object:
        """Memory of ``buffer``'s size imported from the host pages at ``pointer``."""
        req = vk.vkGetBufferMemoryRequirements(dev, buffer)
        props = vk.VkMemoryHostPointerPropertiesEXT()  # with its sType, as validation asks
        self.device.host_pointer_properties(dev, HOST_ALLOCATION, pointer, props)
        bits = int(req.memoryTypeBits) & int(props.memoryTypeBits)
        index = self.device.memory_type(bits, _HOST_VISIBLE)
        try:
            return vk.vkAllocateMemory(
                dev,
                vk.VkMemoryAllocateInfo(
                    pNext=vk.VkImportMemoryHostPointerInfoEXT(
                        handleType=HOST_ALLOCATION, pHostPointer=pointer
                    ),
                    allocationSize=self.size,
                    memoryTypeIndex=index,
                ),
                None,
            )
        except (vk.VkError, MemoryError) as exc:
            raise AllocationError(
                f"could not import {self.size} bytes of host memory for buffer {self.name!r}: "
                f"{type(exc).__name__}"
            ) from None

    def _release_array(self) -> None:
        self.array = None

    @staticmethod
    def importable(device: Device, array: np.ndarray) -> bool:
        """Whether `HostBuffer` can import ``array`` on ``device``."""
        return (
            device.host_import_alignment > 0
            and array.flags.c_contiguous
            and array.nbytes > 0
            and int(array.ctypes.data) % 4 == 0
        )
