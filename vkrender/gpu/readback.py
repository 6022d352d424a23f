"""Reading images back: one GPU copy into a mapped buffer, then numpy views of it.

The copy is recorded into the frame's command buffer, so a pre-recorded frame reads itself
back with no extra submission; the host sees the bytes through zero-copy numpy views.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from ._vk import vk
from .device import Device
from .formats import format_info
from .memory import Buffer, Image


class Readback:
    """A host buffer laid out to hold a copy of each given image (mip 0, layer 0..n)."""

    def __init__(self, device: Device, images: Sequence[Image]) -> None:
        self.device = device
        self.images = list(images)
        self.offsets: dict[str, int] = {}
        offset = 0
        for img in self.images:
            info = format_info(img.format)
            self.offsets[img.name] = offset
            size = img.width * img.height * img.layers * info.texel_bytes
            offset += (size + 255) // 256 * 256
        self.buffer = Buffer(device, offset, vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT)

    def record(self, cmd: object) -> None:
        """Copy every image (already in TRANSFER_SRC_OPTIMAL layout) into the buffer."""
        for img in self.images:
            aspect = img.aspect & vk.VK_IMAGE_ASPECT_DEPTH_BIT or img.aspect
            region = vk.VkBufferImageCopy(
                bufferOffset=self.offsets[img.name],
                imageSubresource=vk.VkImageSubresourceLayers(
                    aspectMask=aspect, mipLevel=0, baseArrayLayer=0, layerCount=img.layers),
                imageOffset=vk.VkOffset3D(x=0, y=0, z=0),
                imageExtent=vk.VkExtent3D(width=img.width, height=img.height, depth=1))
            vk.vkCmdCopyImageToBuffer(cmd, img.image, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                                      self.buffer.buffer, 1, [region])
        barrier = vk.VkMemoryBarrier(srcAccessMask=vk.VK_ACCESS_TRANSFER_WRITE_BIT,
                                     dstAccessMask=vk.VK_ACCESS_HOST_READ_BIT)
        vk.vkCmdPipelineBarrier(cmd, vk.VK_PIPELINE_STAGE_TRANSFER_BIT,
                                vk.VK_PIPELINE_STAGE_HOST_BIT, 0, 1, [barrier], 0, None, 0, None)

    def view(self, name: str) -> np.ndarray:
        """Zero-copy numpy view (layers×)H×W×C of image ``name``; valid until the next frame."""
        img = next(i for i in self.images if i.name == name)
        info = format_info(img.format)
        shape: tuple[int, ...] = (img.height, img.width, info.channels)
        if img.layers > 1:
            shape = (img.layers,) + shape
        return self.buffer.view(info.dtype, shape, offset=self.offsets[name])

    def close(self) -> None:
        self.buffer.close()
