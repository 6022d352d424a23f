"""Buffers and images with their own device memory.

lavapipe exposes one memory type that is device-local and host-visible, so every buffer here
is persistently mapped and visible to numpy without a copy (``Buffer.view``). Images use
optimal tiling and are read back by a GPU copy into a mapped buffer.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import AllocationError, ClosedError, LimitError, VkRenderError
from ._vk import vk
from .device import Device
from .formats import format_info
from .ownership import Owner

HOST_MEMORY = vk.VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | vk.VK_MEMORY_PROPERTY_HOST_COHERENT_BIT


def allocate(device: Device, req: object, flags: int, what: str) -> object:
    """vkAllocateMemory for ``req`` (memory requirements), a refusal as AllocationError
    naming ``what`` and the bytes (the driver's own exception carries no message)."""
    size = int(req.size)  # type: ignore[attr-defined]
    limit = min(device.heap_bytes, device.max_allocation_bytes)
    if size > limit:
        raise LimitError(
            f"{what} needs {size} bytes ({size / 2**20:.1f} MiB) of device memory in one "
            f"allocation; {device.info.name} allows {limit} bytes (heap / maxMemoryAllocationSize)"
        )
    try:
        return vk.vkAllocateMemory(
            device.device,
            vk.VkMemoryAllocateInfo(
                allocationSize=size,
                memoryTypeIndex=device.memory_type(req.memoryTypeBits, flags),  # type: ignore[attr-defined]
            ),
            None,
        )
    except (vk.VkError, MemoryError) as exc:
        raise AllocationError(
            f"could not allocate {size} bytes ({size / 2**20:.1f} MiB) of device memory for "
            f"{what}: {type(exc).__name__}; the device heap holds {device.heap_bytes} bytes"
        ) from None


def _check_image_limits(device: Device, image: Image, usage: int, cube: bool) -> None:
    """LimitError unless the device can make ``image`` (extent, layers, mip levels and
    bytes within vkGetPhysicalDeviceImageFormatProperties' limits for its format and use),
    checked before vkCreateImage."""
    what = f"image {image.name!r} ({image.width}x{image.height}, VkFormat {image.format})"
    try:
        props = vk.vkGetPhysicalDeviceImageFormatProperties(
            device.physical_device,
            image.format,
            vk.VK_IMAGE_TYPE_2D,
            vk.VK_IMAGE_TILING_OPTIMAL,
            usage,
            vk.VK_IMAGE_CREATE_CUBE_COMPATIBLE_BIT if cube else 0,
        )
    except vk.VkErrorFormatNotSupported:
        return  # the format checks of the caller (renderpass.check_formats) name the use
    extent = props.maxExtent
    if image.width > extent.width or image.height > extent.height:
        raise LimitError(
            f"{what} exceeds {device.info.name}'s largest image of this format and use, "
            f"{extent.width}x{extent.height}"
        )
    if not int(props.sampleCounts) & image.samples:
        raise LimitError(
            f"{what}: {device.info.name} cannot make it with {image.samples} samples per "
            "pixel for this format and use"
        )
    if image.layers > props.maxArrayLayers or image.mip_levels > props.maxMipLevels:
        raise LimitError(
            f"{what}: {image.layers} layers / {image.mip_levels} mip levels; the device allows "
            f"{props.maxArrayLayers} / {props.maxMipLevels}"
        )
    try:
        texel = format_info(image.format).texel_bytes
    except VkRenderError:
        return
    size = image.width * image.height * image.layers * image.samples * texel
    limit = min(int(props.maxResourceSize), device.heap_bytes, device.max_allocation_bytes)
    if size > limit:
        raise LimitError(
            f"{what} needs at least {size} bytes ({size / 2**20:.1f} MiB); "
            f"{device.info.name} allows {limit} bytes for one image"
        )


def _bind_failed(what: str, size: int, exc: Exception) -> AllocationError:
    return AllocationError(
        f"could not bind {size} bytes ({size / 2**20:.1f} MiB) of device memory to {what}: "
        f"{type(exc).__name__}"
    )


class Buffer(Owner):
    """A VkBuffer with its own host-visible, coherent memory, mapped for its whole life."""

    def __init__(self, device: Device, size: int, usage: int, name: str = "buffer") -> None:
        if size <= 0:
            raise ValueError(f"{name}: buffer size must be positive, got {size}")
        device.check_open()
        self.device = device
        self.name = name
        self.size = int(size)
        dev = device.device
        self.buffer = vk.vkCreateBuffer(
            dev,
            vk.VkBufferCreateInfo(
                size=self.size, usage=usage, sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE
            ),
            None,
        )
        self.defer(device.undo(vk.vkDestroyBuffer, self.buffer))
        req = vk.vkGetBufferMemoryRequirements(dev, self.buffer)
        self.memory = allocate(device, req, HOST_MEMORY, f"buffer {name!r}")
        self.defer(device.undo(vk.vkFreeMemory, self.memory))
        self._bind_and_map()

    def _bind_and_map(self) -> None:
        """Bind the memory to the buffer and map all of it as ``bytes`` (unmapped, and
        ``bytes`` dropped so no view outlives the mapping, first when it closes)."""
        dev, memory = self.device.device, self.memory
        try:
            vk.vkBindBufferMemory(dev, self.buffer, memory, 0)
            self._mapped: Any = vk.vkMapMemory(dev, memory, 0, self.size, 0)
        except vk.VkError as exc:
            raise _bind_failed(f"buffer {self.name!r}", self.size, exc) from None
        self.defer(self.device.while_open(lambda: vk.vkUnmapMemory(dev, memory)))
        self.bytes = np.frombuffer(self._mapped, dtype=np.uint8)
        self.defer(self._forget_mapping)

    def _forget_mapping(self) -> None:
        del self.bytes
        self._mapped = None

    @classmethod
    def from_array(
        cls, device: Device, array: np.ndarray, usage: int, name: str = "buffer"
    ) -> Buffer:
        """A buffer holding a copy of ``array``'s bytes."""
        data = np.ascontiguousarray(array)
        buf = cls(device, max(data.nbytes, 4), usage, name)
        buf.write(data)
        return buf

    def view(
        self, dtype: np.dtype | type, shape: tuple[int, ...] | None = None, offset: int = 0
    ) -> np.ndarray:
        """A numpy view of the mapped memory (no copy); valid until ``close()``."""
        self._check_open()
        dt = np.dtype(dtype)
        count = (self.size - offset) // dt.itemsize if shape is None else int(np.prod(shape))
        arr = np.frombuffer(self._mapped, dtype=dt, count=count, offset=offset)
        return arr if shape is None else arr.reshape(shape)

    def write(self, array: np.ndarray, offset: int = 0) -> None:
        """Copy ``array``'s bytes into the buffer at ``offset``."""
        self._check_open()
        data = np.ascontiguousarray(array).reshape(-1).view(np.uint8)
        if offset + data.nbytes > self.size:
            raise ValueError(
                f"write of {data.nbytes} bytes at {offset} overflows a {self.size}-byte buffer"
            )
        self.bytes[offset : offset + data.nbytes] = data

    def _check_open(self) -> None:
        if self.closed:
            raise ClosedError(f"buffer {self.name!r} is closed")


def buffer_image_copy(
    aspect: int, width: int, height: int, level: int = 0, layers: int = 1, offset: int = 0
) -> object:
    """The VkBufferImageCopy of mip ``level`` (``width`` × ``height``, its first ``layers``
    layers, ``aspect``) and tightly packed texels from byte ``offset`` of a buffer."""
    return vk.VkBufferImageCopy(
        bufferOffset=offset,
        imageSubresource=vk.VkImageSubresourceLayers(
            aspectMask=aspect, mipLevel=level, baseArrayLayer=0, layerCount=layers
        ),
        imageOffset=vk.VkOffset3D(x=0, y=0, z=0),
        imageExtent=vk.VkExtent3D(width=width, height=height, depth=1),
    )


def aspect_of(fmt: int) -> int:
    """The image aspect of a format: depth, depth+stencil, stencil or colour."""
    if fmt in (vk.VK_FORMAT_D32_SFLOAT, vk.VK_FORMAT_D16_UNORM, vk.VK_FORMAT_X8_D24_UNORM_PACK32):
        return vk.VK_IMAGE_ASPECT_DEPTH_BIT
    if fmt in (
        vk.VK_FORMAT_D24_UNORM_S8_UINT,
        vk.VK_FORMAT_D32_SFLOAT_S8_UINT,
        vk.VK_FORMAT_D16_UNORM_S8_UINT,
    ):
        return vk.VK_IMAGE_ASPECT_DEPTH_BIT | vk.VK_IMAGE_ASPECT_STENCIL_BIT
    if fmt == vk.VK_FORMAT_S8_UINT:
        return vk.VK_IMAGE_ASPECT_STENCIL_BIT
    return vk.VK_IMAGE_ASPECT_COLOR_BIT


class Image(Owner):
    """A 2-D (optionally layered, mipmapped) optimal-tiling image and a view of all of it."""

    def __init__(
        self,
        device: Device,
        width: int,
        height: int,
        fmt: int,
        usage: int,
        layers: int = 1,
        mip_levels: int = 1,
        cube: bool = False,
        name: str = "image",
        flags: int = 0,
        view_usage: int = 0,
        samples: int = 1,
    ) -> None:
        """``samples`` > 1: a multisampled image (one mip level, a render target that a
        resolve pass reads through ``sampler2DMS``)."""
        if width <= 0 or height <= 0:
            raise ValueError(f"{name}: image size must be positive, got {width}x{height}")
        device.check_open()
        self.device = device
        self.width, self.height, self.format = int(width), int(height), fmt
        self.layers, self.mip_levels, self.name = layers, mip_levels, name
        self.usage = usage
        self.samples = int(samples)
        # The layout between frames, for frames that take the image as an input (set by
        # `vkrender.gpu.graph.run_once`).
        self.layout = vk.VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL
        self.aspect = aspect_of(fmt)
        dev = device.device
        _check_image_limits(device, self, usage, cube)
        self.image = vk.vkCreateImage(
            dev,
            vk.VkImageCreateInfo(
                flags=flags | (vk.VK_IMAGE_CREATE_CUBE_COMPATIBLE_BIT if cube else 0),
                imageType=vk.VK_IMAGE_TYPE_2D,
                format=fmt,
                extent=vk.VkExtent3D(width=self.width, height=self.height, depth=1),
                mipLevels=mip_levels,
                arrayLayers=layers,
                samples=self.samples,  # VK_SAMPLE_COUNT_n_BIT == n
                tiling=vk.VK_IMAGE_TILING_OPTIMAL,
                usage=usage,
                sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE,
                initialLayout=vk.VK_IMAGE_LAYOUT_UNDEFINED,
            ),
            None,
        )
        self.defer(device.undo(vk.vkDestroyImage, self.image))
        req = vk.vkGetImageMemoryRequirements(dev, self.image)
        what = f"image {name!r} ({self.width}x{self.height})"
        self.memory = allocate(device, req, vk.VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, what)
        self.defer(device.undo(vk.vkFreeMemory, self.memory))
        try:
            vk.vkBindImageMemory(dev, self.image, self.memory, 0)
        except vk.VkError as exc:
            raise _bind_failed(what, int(req.size), exc) from None
        if cube:
            view_type = (
                vk.VK_IMAGE_VIEW_TYPE_CUBE if layers == 6 else vk.VK_IMAGE_VIEW_TYPE_CUBE_ARRAY
            )
        elif layers > 1:
            view_type = vk.VK_IMAGE_VIEW_TYPE_2D_ARRAY
        else:
            view_type = vk.VK_IMAGE_VIEW_TYPE_2D
        self.view = self.create_view(view_type, usage=view_usage or None)

    def subresource_range(
        self,
        base_mip: int = 0,
        mip_count: int | None = None,
        base_layer: int = 0,
        layer_count: int | None = None,
    ) -> object:
        return vk.VkImageSubresourceRange(
            aspectMask=self.aspect,
            baseMipLevel=base_mip,
            levelCount=self.mip_levels - base_mip if mip_count is None else mip_count,
            baseArrayLayer=base_layer,
            layerCount=self.layers - base_layer if layer_count is None else layer_count,
        )

    def create_view(
        self,
        view_type: int,
        base_mip: int = 0,
        mip_count: int | None = None,
        base_layer: int = 0,
        layer_count: int | None = None,
        fmt: int | None = None,
        usage: int | None = None,
    ) -> object:
        """An extra view (e.g. one mip level, or one layer; ``fmt``: another format of the
        same class, for an image made with MUTABLE_FORMAT; ``usage``: a subset of the image's
        usage for this view); destroyed with the image."""
        if self.closed:
            raise ClosedError(f"image {self.name!r} is closed")
        view_usage = None if usage is None else vk.VkImageViewUsageCreateInfo(usage=usage)
        view = vk.vkCreateImageView(
            self.device.device,
            vk.VkImageViewCreateInfo(
                pNext=view_usage,
                image=self.image,
                viewType=view_type,
                format=self.format if fmt is None else fmt,
                subresourceRange=self.subresource_range(
                    base_mip, mip_count, base_layer, layer_count
                ),
            ),
            None,
        )
        self.defer(self.device.undo(vk.vkDestroyImageView, view))
        return view


class ImageLevel(Image):
    """One mip level of an `Image` as a frame-graph resource of its own: the graph keeps a
    layout per resource, so passes that use the levels of one image differently (a blit
    reading level k - 1 and writing level k) name the levels, and each barrier covers its
    level only. The level belongs to its image (it owns nothing, ``close`` releases nothing)."""

    def __init__(self, image: Image, level: int) -> None:  # shares the image's handles
        if not 0 <= level < image.mip_levels:
            raise ValueError(f"{image.name}: no mip level {level} (it has {image.mip_levels})")
        self.parent, self.level = image, level
        self.device, self.image, self.memory = image.device, image.image, image.memory
        self.format, self.aspect, self.layers = image.format, image.aspect, image.layers
        self.width, self.height = max(1, image.width >> level), max(1, image.height >> level)
        self.mip_levels = 1
        self.samples = image.samples
        self.name = f"{image.name} level {level}"
        self.layout = image.layout

    def subresource_range(
        self,
        base_mip: int = 0,
        mip_count: int | None = None,
        base_layer: int = 0,
        layer_count: int | None = None,
    ) -> object:
        return self.parent.subresource_range(
            self.level + base_mip, 1 if mip_count is None else mip_count, base_layer, layer_count
        )


__all__ = ["Buffer", "Image", "ImageLevel", "aspect_of"]
