"""Host memory the device uses in place (vkrender.gpu.host_memory): imported numpy pages and
huge-page advice. The upload that relies on both is tested in test_textures.py."""

from __future__ import annotations

import mmap
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from vkrender.gpu._vk import vk
from vkrender.gpu.device import Device
from vkrender.gpu.host_memory import HUGE_PAGE, HostBuffer, advise_huge_pages


@pytest.fixture(scope="module")
def device() -> Iterator[Device]:
    with Device(validation=True) as dev:
        yield dev


def test_lavapipe_imports_host_memory(device) -> None:
    """Mesa 22.3's lavapipe has VK_EXT_external_memory_host; its pointer alignment is a
    power of two (what HostBuffer rounds the import to)."""
    align = device.host_import_alignment
    assert align > 0 and align & (align - 1) == 0


@pytest.mark.parametrize("start", [0, 4, 100, 4096 + 12])
def test_host_buffer_is_the_arrays_own_memory(device, start) -> None:
    """The buffer's mapped bytes at ``offset`` are the array's bytes, in the same memory
    (a write to the array shows in the buffer, no copy); the import covers whole aligned
    units around the array."""
    raw = np.zeros(start + 3000 * 4, np.uint8)
    array = raw[start:].view(np.uint32)
    array[:] = np.arange(array.size, dtype=np.uint32)
    with HostBuffer(device, array, vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT, name="probe") as buf:
        align = device.host_import_alignment
        assert buf.size % align == 0 and buf.offset < align
        assert (array.ctypes.data - buf.offset) % align == 0
        view = buf.view(np.uint32, (array.size,), offset=buf.offset)
        np.testing.assert_array_equal(view, array)
        array[7] = 123456789
        assert view[7] == 123456789
    assert buf.array is None  # the reference is dropped on close


def test_host_buffer_refuses_what_it_cannot_import(device) -> None:
    """Arrays that are not 4-byte aligned or not contiguous are left to a staging copy."""
    raw = np.zeros(64, np.uint8)
    assert not HostBuffer.importable(device, raw[1:33])
    assert not HostBuffer.importable(device, raw.reshape(8, 8)[:, ::2])
    assert HostBuffer.importable(device, raw[4:36])
    with pytest.raises(ValueError, match="'odd'.*cannot be imported"):
        HostBuffer(device, raw[1:33], vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT, name="odd")


def test_huge_page_advice_covers_whole_aligned_pages_only() -> None:
    """No aligned 2 MiB inside the range: nothing to advise. On Linux with transparent
    huge pages the kernel takes the advice for a fresh anonymous mapping."""
    assert not advise_huge_pages(HUGE_PAGE + 1, HUGE_PAGE)
    assert not advise_huge_pages(HUGE_PAGE, HUGE_PAGE - 4096)
    thp = Path("/sys/kernel/mm/transparent_hugepage/enabled")
    with mmap.mmap(-1, 3 * HUGE_PAGE) as region:
        address = np.frombuffer(region, np.uint8).ctypes.data
        assert advise_huge_pages(address, 3 * HUGE_PAGE) == (
            sys.platform.startswith("linux") and thp.exists()
        )
