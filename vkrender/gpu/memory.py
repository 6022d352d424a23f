"""Buffers and images with their own device memory.

lavapipe exposes one memory type that is device-local and host-visible, so every buffer here
is persistently mapped and visible to numpy without a copy (``Buffer.view``). Images use
optimal tiling and are read back by a GPU copy into a mapped buffer.
"""

from __future__ import annotations

import numpy as np

from ._vk import vk
from .device import Device

HOST_MEMORY = vk.VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | vk.VK_MEMORY_PROPERTY_HOST_COHERENT_BIT


class Buffer:
    """A VkBuffer with its own host-visible, coherent memory, mapped for its whole life."""

    def __init__(self, device: Device, size: int, usage: int, name: str = "buffer") -> None:
        if size <= 0:
            raise ValueError(f"{name}: buffer size must be positive, got {size}")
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
        req = vk.vkGetBufferMemoryRequirements(dev, self.buffer)
        self.memory = vk.vkAllocateMemory(
            dev,
            vk.VkMemoryAllocateInfo(
                allocationSize=req.size,
                memoryTypeIndex=device.memory_type(req.memoryTypeBits, HOST_MEMORY),
            ),
            None,
        )
        vk.vkBindBufferMemory(dev, self.buffer, self.memory, 0)
        self._mapped = vk.vkMapMemory(dev, self.memory, 0, self.size, 0)
        self.bytes = np.frombuffer(self._mapped, dtype=np.uint8)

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
        dt = np.dtype(dtype)
        count = (self.size - offset) // dt.itemsize if shape is None else int(np.prod(shape))
        arr = np.frombuffer(self._mapped, dtype=dt, count=count, offset=offset)
        return arr if shape is None else arr.reshape(shape)

    def write(self, array: np.ndarray, offset: int = 0) -> None:
        """Copy ``array``'s bytes into the buffer at ``offset``."""
        data = np.ascontiguousarray(array).reshape(-1).view(np.uint8)
        if offset + data.nbytes > self.size:
            raise ValueError(
                f"write of {data.nbytes} bytes at {offset} overflows a {self.size}-byte buffer"
            )
        self.bytes[offset : offset + data.nbytes] = data

    def close(self) -> None:
        if self.buffer is None:
            return
        dev = self.device.device
        del self.bytes
        vk.vkUnmapMemory(dev, self.memory)
        self._mapped = None
        vk.vkDestroyBuffer(dev, self.buffer, None)
        vk.vkFreeMemory(dev, self.memory, None)
        self.buffer = None

    def __enter__(self) -> Buffer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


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


class Image:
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
    ) -> None:
        if width <= 0 or height <= 0:
            raise ValueError(f"{name}: image size must be positive, got {width}x{height}")
        self.device = device
        self.width, self.height, self.format = int(width), int(height), fmt
        self.layers, self.mip_levels, self.name = layers, mip_levels, name
        self.usage = usage
        # The layout between frames, for frames that take the image as an input (set by
        # `vkrender.gpu.graph.run_once`).
        self.layout = vk.VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL
        self.aspect = aspect_of(fmt)
        dev = device.device
        self.image = vk.vkCreateImage(
            dev,
            vk.VkImageCreateInfo(
                flags=flags | (vk.VK_IMAGE_CREATE_CUBE_COMPATIBLE_BIT if cube else 0),
                imageType=vk.VK_IMAGE_TYPE_2D,
                format=fmt,
                extent=vk.VkExtent3D(width=self.width, height=self.height, depth=1),
                mipLevels=mip_levels,
                arrayLayers=layers,
                samples=vk.VK_SAMPLE_COUNT_1_BIT,
                tiling=vk.VK_IMAGE_TILING_OPTIMAL,
                usage=usage,
                sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE,
                initialLayout=vk.VK_IMAGE_LAYOUT_UNDEFINED,
            ),
            None,
        )
        req = vk.vkGetImageMemoryRequirements(dev, self.image)
        self.memory = vk.vkAllocateMemory(
            dev,
            vk.VkMemoryAllocateInfo(
                allocationSize=req.size,
                memoryTypeIndex=device.memory_type(
                    req.memoryTypeBits, vk.VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT
                ),
            ),
            None,
        )
        vk.vkBindImageMemory(dev, self.image, self.memory, 0)
        if cube:
            view_type = (
                vk.VK_IMAGE_VIEW_TYPE_CUBE if layers == 6 else vk.VK_IMAGE_VIEW_TYPE_CUBE_ARRAY
            )
        elif layers > 1:
            view_type = vk.VK_IMAGE_VIEW_TYPE_2D_ARRAY
        else:
            view_type = vk.VK_IMAGE_VIEW_TYPE_2D
        self._views: list[object] = []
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
        self._views.append(view)
        return view

    def close(self) -> None:
        if self.image is None:
            return
        dev = self.device.device
        for view in reversed(self._views):
            vk.vkDestroyImageView(dev, view, None)
        self._views.clear()
        vk.vkDestroyImage(dev, self.image, None)
        vk.vkFreeMemory(dev, self.memory, None)
        self.image = None

    def __enter__(self) -> Image:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class ImageLevel(Image):
    """One mip level of an `Image` as a frame-graph resource of its own: the graph keeps a
    layout per resource, so passes that use the levels of one image differently (a blit
    reading level k - 1 and writing level k) name the levels, and each barrier covers its
    level only. The level belongs to its image (``close`` does nothing)."""

    def __init__(self, image: Image, level: int) -> None:  # shares the image's handles
        if not 0 <= level < image.mip_levels:
            raise ValueError(f"{image.name}: no mip level {level} (it has {image.mip_levels})")
        self.parent, self.level = image, level
        self.device, self.image, self.memory = image.device, image.image, image.memory
        self.format, self.aspect, self.layers = image.format, image.aspect, image.layers
        self.width, self.height = max(1, image.width >> level), max(1, image.height >> level)
        self.mip_levels = 1
        self.name = f"{image.name} level {level}"
        self.layout = image.layout
        self._views = []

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

    def close(self) -> None:
        """Nothing: the image owns the level."""


__all__ = ["Buffer", "Image", "ImageLevel", "aspect_of"]
