"""Generic frame-graph passes: a compute dispatch, a buffer fill, an image clear, an upload,
an image copy, and a hand-off to what follows the frame. Each states its uses and records
one kind of command, never a barrier."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from ._vk import ffi, vk
from .graph import Use, layout_of
from .memory import Buffer, Image, ImageLevel, buffer_image_copy
from .pipelines import ComputePipeline, DescriptorSet, GraphicsPipeline
from .renderpass import ClearValue, Framebuffer


def workgroups(width: int, height: int, size: int, layers: int = 1) -> tuple[int, int, int]:
    """The dispatch of ``size`` × ``size`` workgroups that covers ``width`` × ``height``
    invocations (× ``layers``: a cube's faces, an array's layers)."""
    return -(-width // size), -(-height // size), layers


@dataclass
class ComputePass:
    """Bind ``pipeline`` with ``descriptors`` and dispatch ``groups`` workgroups, or as
    many as ``indirect`` (a buffer whose first 12 bytes are the group counts) says;
    ``push``: push-constant bytes."""

    name: str
    pipeline: ComputePipeline
    descriptors: DescriptorSet
    use_list: Sequence[Use]
    groups: tuple[int, int, int] = (1, 1, 1)
    indirect: Buffer | None = None
    label: str = ""
    queue: str = "compute"
    push: bytes = b""

    def __post_init__(self) -> None:
        self.label = self.label or self.name

    def uses(self) -> Sequence[Use]:
        extra = [Use(self.indirect, "indirect")] if self.indirect is not None else []
        return [*self.use_list, *extra]

    def record(self, cmd: object) -> None:
        self.pipeline.bind(cmd, self.descriptors)
        if self.push:
            layout = self.pipeline.layout
            vk.vkCmdPushConstants(
                cmd,
                layout.handle,
                layout.push_stages,
                0,
                len(self.push),
                ffi.from_buffer(self.push),
            )
        if self.indirect is not None:
            vk.vkCmdDispatchIndirect(cmd, self.indirect.buffer, 0)
        else:
            vk.vkCmdDispatch(cmd, *self.groups)


@dataclass
class FullscreenPass:
    """One render pass over ``framebuffer`` drawing a single full-screen triangle (three
    vertices, no vertex buffer) with ``pipeline``; each attachment is cleared, or kept and
    tested against (its `Attachment`). ``push``: push-constant bytes, ``clears``:
    attachment name → clear value."""

    name: str
    framebuffer: Framebuffer
    pipeline: GraphicsPipeline
    descriptors: DescriptorSet | None = None
    use_list: Sequence[Use] = ()
    push: bytes = b""
    clears: dict[str, ClearValue] = field(default_factory=dict)
    label: str = ""
    queue: str = "graphics"

    def __post_init__(self) -> None:
        self.label = self.label or self.name
        self._clear_values = self.framebuffer.render_pass.clear_values(self.clears)

    def uses(self) -> Sequence[Use]:
        return [*self.framebuffer.uses(), *self.use_list]

    def record(self, cmd: object) -> None:
        layout = self.pipeline.layout
        self.framebuffer.begin(cmd, self._clear_values)
        self.pipeline.bind(cmd, self.descriptors)
        if self.push:
            vk.vkCmdPushConstants(
                cmd,
                layout.handle,
                layout.push_stages,
                0,
                len(self.push),
                ffi.from_buffer(self.push),
            )
        vk.vkCmdDraw(cmd, 3, 1, 0, 0)
        vk.vkCmdEndRenderPass(cmd)


@dataclass
class FillPass:
    """Fill ``size`` bytes of ``buffer`` from ``offset`` (default: to its end) with the
    32-bit word ``value``."""

    name: str
    buffer: Buffer
    offset: int = 0
    size: int | None = None
    value: int = 0
    label: str = ""
    queue: str = "compute"

    def __post_init__(self) -> None:
        self.label = self.label or self.name

    def uses(self) -> Sequence[Use]:
        return [Use(self.buffer, "transfer_dst")]

    def record(self, cmd: object) -> None:
        size = self.buffer.size - self.offset if self.size is None else self.size
        vk.vkCmdFillBuffer(cmd, self.buffer.buffer, self.offset, size, self.value)


@dataclass
class ClearPass:
    """Clear whole colour images, each to its value (a VkClearColorValue)."""

    name: str
    clears: Sequence[tuple[Image, object]]
    label: str = ""
    queue: str = "compute"

    def __post_init__(self) -> None:
        self.label = self.label or self.name

    def uses(self) -> Sequence[Use]:
        return [Use(img, "transfer_dst", discard=True) for img, _ in self.clears]

    def record(self, cmd: object) -> None:
        for img, value in self.clears:
            vk.vkCmdClearColorImage(
                cmd, img.image, layout_of("transfer_dst", img), value, 1, [img.subresource_range()]
            )


@dataclass
class UploadPass:
    """Copy a host buffer of tightly packed texels (from byte ``offset``, a multiple of the
    texel size) into mip 0 of every layer of an image."""

    name: str
    staging: Buffer
    image: Image
    label: str = ""
    queue: str = "compute"
    offset: int = 0

    def __post_init__(self) -> None:
        self.label = self.label or self.name

    def uses(self) -> Sequence[Use]:
        return [Use(self.staging, "transfer_src"), Use(self.image, "transfer_dst", discard=True)]

    def record(self, cmd: object) -> None:
        img = self.image
        region = buffer_image_copy(
            img.aspect, img.width, img.height, layers=img.layers, offset=self.offset
        )
        vk.vkCmdCopyBufferToImage(
            cmd, self.staging.buffer, img.image, layout_of("transfer_dst", img), 1, [region]
        )


@dataclass
class CopyImagePass:
    """Copy mip 0 of every layer of ``src`` into ``dst`` (same size and format)."""

    name: str
    src: Image
    dst: Image
    label: str = ""
    queue: str = "compute"

    def __post_init__(self) -> None:
        self.label = self.label or self.name

    def uses(self) -> Sequence[Use]:
        return [
            Use(self.src, "transfer_src", format=self.src.format),
            Use(self.dst, "transfer_dst", format=self.src.format, discard=True),
        ]

    def record(self, cmd: object) -> None:
        src, dst = self.src, self.dst
        layers = vk.VkImageSubresourceLayers(
            aspectMask=src.aspect, mipLevel=0, baseArrayLayer=0, layerCount=src.layers
        )
        region = vk.VkImageCopy(
            srcSubresource=layers,
            srcOffset=vk.VkOffset3D(x=0, y=0, z=0),
            dstSubresource=layers,
            dstOffset=vk.VkOffset3D(x=0, y=0, z=0),
            extent=vk.VkExtent3D(width=src.width, height=src.height, depth=1),
        )
        vk.vkCmdCopyImage(
            cmd,
            src.image,
            layout_of("transfer_src", src),
            dst.image,
            layout_of("transfer_dst", dst),
            1,
            [region],
        )


@dataclass
class MipBlitPass:
    """Blit the whole of mip level ``src`` into level ``dst`` of the same image (two
    `ImageLevel` resources, so each is in its own transfer layout) with a linear filter;
    for sRGB formats the blit filters in linear space."""

    name: str
    src: ImageLevel
    dst: ImageLevel
    label: str = ""
    queue: str = "compute"

    def __post_init__(self) -> None:
        self.label = self.label or self.name

    def uses(self) -> Sequence[Use]:
        return [Use(self.src, "transfer_src"), Use(self.dst, "transfer_dst", discard=True)]

    def record(self, cmd: object) -> None:
        def layers(level: ImageLevel) -> object:
            return vk.VkImageSubresourceLayers(
                aspectMask=level.aspect,
                mipLevel=level.level,
                baseArrayLayer=0,
                layerCount=level.layers,
            )

        origin = vk.VkOffset3D(x=0, y=0, z=0)
        region = vk.VkImageBlit(
            srcSubresource=layers(self.src),
            srcOffsets=[origin, vk.VkOffset3D(x=self.src.width, y=self.src.height, z=1)],
            dstSubresource=layers(self.dst),
            dstOffsets=[origin, vk.VkOffset3D(x=self.dst.width, y=self.dst.height, z=1)],
        )
        vk.vkCmdBlitImage(
            cmd,
            self.src.image,
            layout_of("transfer_src", self.src),
            self.dst.image,
            layout_of("transfer_dst", self.dst),
            1,
            [region],
            vk.VK_FILTER_LINEAR,
        )


@dataclass
class LeavePass:
    """No commands: leaves resources as what follows the frame needs them, e.g.
    ``Use(buffer, "host_read")`` for the host, ``Use(image, "sampled")`` for later frames."""

    name: str
    use_list: Sequence[Use] = field(default_factory=list)
    label: str = ""
    queue: str = "compute"

    def __post_init__(self) -> None:
        self.label = self.label or self.name

    def uses(self) -> Sequence[Use]:
        return list(self.use_list)

    def record(self, cmd: object) -> None:
        """Nothing to record: the graph's barriers before it are the point."""
