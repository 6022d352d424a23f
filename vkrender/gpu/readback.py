"""Reading images back: one GPU copy into a mapped buffer, then numpy views of it.

The copy is a pass of the frame (`Readback.passes`: the copies, then the host read the
frame graph makes them visible to), so a pre-recorded frame reads itself back with no extra
submission; the host sees the bytes through zero-copy numpy views.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._vk import vk
from .device import Device
from .formats import STENCIL_TEXEL, format_info, has_stencil
from .graph import Pass, Use, layout_of
from .memory import Buffer, Image, buffer_image_copy
from .ownership import Owner
from .passes import LeavePass


class Readback(Owner):
    """A host buffer laid out to hold a copy of each given image (mip 0, layer 0..n), and
    the pass that copies them into it."""

    name = label = "readback"
    queue = "compute"

    def __init__(
        self, device: Device, images: Sequence[Image], stencil: Sequence[Image] = ()
    ) -> None:
        """``images``: colour images, and the depth aspect of depth images; ``stencil``:
        depth-stencil images whose stencil aspect is copied too, one byte a texel, viewed
        as ``stencil_of(name)``."""
        self.device = device
        self.images = list(images)
        self.stencil = list(stencil)
        for img in self.stencil:
            if not has_stencil(img.format):
                raise ValueError(f"image '{img.name}' has no stencil aspect to read back")
        self.offsets: dict[str, int] = {}
        offset = 0
        for img in self.images:
            info = format_info(img.format)
            self.offsets[img.name] = offset
            size = img.width * img.height * img.layers * info.texel_bytes
            offset += (size + 255) // 256 * 256
        for img in self.stencil:
            self.offsets[_stencil_key(img.name)] = offset
            size = img.width * img.height * img.layers * STENCIL_TEXEL.itemsize
            offset += (size + 255) // 256 * 256
        self.buffer = self.own(
            Buffer(device, offset, vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT, name="readback")
        )

    def passes(self) -> list[Pass]:
        """The copies, then the host's read of the buffer."""
        return [self, LeavePass("readback_host", [Use(self.buffer, "host_read")], label=self.label)]

    def uses(self) -> list[Use]:
        return [
            *(Use(img, "transfer_src") for img in self.images),
            *(Use(img, "transfer_src") for img in self.stencil if img not in self.images),
            Use(self.buffer, "transfer_dst"),
        ]

    def record(self, cmd: object) -> None:
        """Copy every image into the buffer."""
        copies = [(img, img.name, img.aspect & vk.VK_IMAGE_ASPECT_DEPTH_BIT) for img in self.images]
        copies += [
            (img, _stencil_key(img.name), vk.VK_IMAGE_ASPECT_STENCIL_BIT) for img in self.stencil
        ]
        for img, key, depth_or_stencil in copies:
            aspect = depth_or_stencil or img.aspect
            region = buffer_image_copy(
                aspect, img.width, img.height, layers=img.layers, offset=self.offsets[key]
            )
            vk.vkCmdCopyImageToBuffer(
                cmd, img.image, layout_of("transfer_src", img), self.buffer.buffer, 1, [region]
            )

    def has(self, name: str) -> bool:
        """Whether image ``name`` is among those read back."""
        return any(i.name == name for i in self.images)

    def view(self, name: str) -> np.ndarray:
        """Zero-copy numpy view (layers×)H×W×C of image ``name``; valid until the next frame."""
        img = next(i for i in self.images if i.name == name)
        info = format_info(img.format)
        shape: tuple[int, ...] = (img.height, img.width, info.channels)
        if img.layers > 1:
            shape = (img.layers,) + shape
        return self.buffer.view(info.dtype, shape, offset=self.offsets[name])

    def stencil_of(self, name: str) -> np.ndarray:
        """Zero-copy uint8 view H×W of the stencil of depth-stencil image ``name``."""
        img = next(i for i in self.stencil if i.name == name)
        shape = (img.height, img.width) if img.layers == 1 else (img.layers, img.height, img.width)
        return self.buffer.view(STENCIL_TEXEL, shape, offset=self.offsets[_stencil_key(name)])


def _stencil_key(name: str) -> str:
    return f"{name} (stencil)"
