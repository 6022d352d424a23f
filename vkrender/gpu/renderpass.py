"""Render passes with several attachments: the Vulkan form of the lecture's FBOs.

`Attachment` declares one target (format, load/store, what it is used for afterwards);
`RenderPass` orders the colour attachments as the fragment shader's ``layout(location=i)``
outputs (the lecture's ``glNamedFramebufferDrawBuffers`` list) and checks, before any Vulkan
object is created, that the device supports every format for its use (the lecture's
``glCheckNamedFramebufferStatus``). `Framebuffer` owns the images it renders into.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ..errors import FormatError
from ._vk import FORMAT_FEATURE_TRANSFER_SRC_BIT, vk
from .device import Device
from .formats import format_name
from .graph import Use
from .memory import Image, aspect_of

ClearValue = Sequence[float] | float
"""An attachment's clear value: RGBA for a colour attachment, depth (or (depth, ...))."""


@dataclass(frozen=True)
class Attachment:
    """One render target of a pass.

    ``then`` says what happens to it after the pass, which decides its image usage and
    the format features checked: ``"copy"`` (read back to the host), ``"sample"`` (read by
    a later pass through a sampler), ``"storage"`` (read or written by a compute pass), or
    ``"none"`` (discarded, e.g. a depth buffer nobody reads). ``clear`` is the default
    clear value; a frame may pass its own.
    """

    name: str
    format: int
    clear: tuple[float, float, float, float] | float = (0.0, 0.0, 0.0, 0.0)
    then: str = "copy"

    @property
    def is_depth(self) -> bool:
        return aspect_of(self.format) != vk.VK_IMAGE_ASPECT_COLOR_BIT

    def usage(self) -> int:
        u = (
            vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT
            if self.is_depth
            else vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT
        )
        u |= {
            "copy": vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
            "sample": vk.VK_IMAGE_USAGE_SAMPLED_BIT | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
            "storage": vk.VK_IMAGE_USAGE_STORAGE_BIT | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
            "none": 0,
        }[self.then]
        return u

    def layout(self) -> int:
        """The attachment layout, which the render pass keeps from start to end."""
        return (
            vk.VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL
            if self.is_depth
            else vk.VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL
        )

    def required_features(self) -> list[tuple[int, str]]:
        need = [
            (vk.VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT, "depth/stencil attachment")
            if self.is_depth
            else (vk.VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT, "colour attachment")
        ]
        if self.then in ("copy", "sample", "storage"):
            need.append((FORMAT_FEATURE_TRANSFER_SRC_BIT, "transfer source (readback)"))
        if self.then == "sample":
            need.append((vk.VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT, "sampled image"))
        if self.then == "storage":
            need.append((vk.VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT, "storage image"))
        return need


def check_formats(device: Device, attachments: Sequence[Attachment]) -> None:
    """Raise FormatError naming the first attachment whose format the device cannot serve."""
    for a in attachments:
        have = device.format_features(a.format)
        for bit, what in a.required_features():
            if not have & bit:
                raise FormatError(
                    f"attachment '{a.name}': format {format_name(a.format)} cannot be used as "
                    f"a {what} on {device.info.name}"
                )


def _clear_value(a: Attachment, value: ClearValue) -> object:
    if a.is_depth:
        depth = value if isinstance(value, (int, float)) else value[0]
        return vk.VkClearValue(
            depthStencil=vk.VkClearDepthStencilValue(depth=float(depth), stencil=0)
        )
    if isinstance(value, (int, float)):
        raise TypeError(f"attachment '{a.name}': a colour clear value is RGBA, got {value!r}")
    return vk.VkClearValue(color=vk.VkClearColorValue(float32=list(value)))


class RenderPass:
    """A single-subpass render pass: colour attachments in shader-location order + depth.

    Attachments stay in their attachment layout throughout (initial = subpass = final
    layout) and the pass declares no subpass dependencies: the frame graph records the
    transitions and barriers around it (`vkrender.gpu.graph`).
    """

    def __init__(
        self, device: Device, colors: Sequence[Attachment], depth: Attachment | None = None
    ) -> None:
        all_attachments = list(colors) + ([depth] if depth else [])
        check_formats(device, all_attachments)
        self.device = device
        self.colors, self.depth = list(colors), depth
        self.attachments = all_attachments
        descs = []
        for a in all_attachments:
            store = (
                vk.VK_ATTACHMENT_STORE_OP_DONT_CARE
                if a.then == "none"
                else vk.VK_ATTACHMENT_STORE_OP_STORE
            )
            descs.append(
                vk.VkAttachmentDescription(
                    format=a.format,
                    samples=vk.VK_SAMPLE_COUNT_1_BIT,
                    loadOp=vk.VK_ATTACHMENT_LOAD_OP_CLEAR,
                    storeOp=store,
                    stencilLoadOp=vk.VK_ATTACHMENT_LOAD_OP_CLEAR,
                    stencilStoreOp=store
                    if aspect_of(a.format) & vk.VK_IMAGE_ASPECT_STENCIL_BIT
                    else vk.VK_ATTACHMENT_STORE_OP_DONT_CARE,
                    initialLayout=a.layout(),
                    finalLayout=a.layout(),
                )
            )
        color_refs = [
            vk.VkAttachmentReference(attachment=i, layout=a.layout()) for i, a in enumerate(colors)
        ]
        depth_ref = (
            vk.VkAttachmentReference(attachment=len(colors), layout=depth.layout())
            if depth
            else None
        )
        subpass = vk.VkSubpassDescription(
            pipelineBindPoint=vk.VK_PIPELINE_BIND_POINT_GRAPHICS,
            colorAttachmentCount=len(color_refs),
            pColorAttachments=color_refs or None,
            pDepthStencilAttachment=depth_ref,
        )
        self.handle = vk.vkCreateRenderPass(
            device.device,
            vk.VkRenderPassCreateInfo(
                attachmentCount=len(descs), pAttachments=descs, subpassCount=1, pSubpasses=[subpass]
            ),
            None,
        )

    def clear_values(self, values: Mapping[str, ClearValue] | None = None) -> list[object]:
        """VkClearValues in attachment order: ``values[name]`` where given, else the
        attachment's default. A frame passes its own (the scene's background)."""
        values = values or {}
        return [_clear_value(a, values.get(a.name, a.clear)) for a in self.attachments]

    def close(self) -> None:
        if self.handle is not None:
            vk.vkDestroyRenderPass(self.device.device, self.handle, None)
            self.handle = None


class Framebuffer:
    """The images of a render pass at one size, and the VkFramebuffer that binds them."""

    def __init__(
        self,
        render_pass: RenderPass,
        width: int,
        height: int,
        shared: Mapping[str, Image] | None = None,
    ) -> None:
        """``shared``: attachments that are another framebuffer's images (by name), drawn
        into again by this pass; they stay their owner's to close."""
        self.device = render_pass.device
        self.render_pass = render_pass
        self.width, self.height = width, height
        self.images: dict[str, Image] = {}
        self._shared = dict(shared or {})
        try:
            for a in render_pass.attachments:
                self.images[a.name] = self._shared.get(a.name) or Image(
                    self.device, width, height, a.format, a.usage(), name=a.name
                )
            views = [self.images[a.name].view for a in render_pass.attachments]
            self.handle = vk.vkCreateFramebuffer(
                self.device.device,
                vk.VkFramebufferCreateInfo(
                    renderPass=render_pass.handle,
                    attachmentCount=len(views),
                    pAttachments=views,
                    width=width,
                    height=height,
                    layers=1,
                ),
                None,
            )
        except BaseException:
            for name, img in reversed(list(self.images.items())):
                if name not in self._shared:
                    img.close()
            raise

    def uses(self) -> list[Use]:
        """A pass over the whole framebuffer writes every attachment, cleared first (so
        nothing earlier is kept), in the format the render pass declares."""
        return [
            Use(
                self.images[a.name],
                "depth" if a.is_depth else "color",
                format=a.format,
                discard=True,
            )
            for a in self.render_pass.attachments
        ]

    def begin(self, cmd: object, clear_values: Sequence[object]) -> None:
        """vkCmdBeginRenderPass over the whole framebuffer, with viewport and scissor set;
        ``clear_values`` from `RenderPass.clear_values`."""
        area = vk.VkRect2D(
            offset=vk.VkOffset2D(x=0, y=0),
            extent=vk.VkExtent2D(width=self.width, height=self.height),
        )
        rp = self.render_pass
        vk.vkCmdBeginRenderPass(
            cmd,
            vk.VkRenderPassBeginInfo(
                renderPass=rp.handle,
                framebuffer=self.handle,
                renderArea=area,
                clearValueCount=len(clear_values),
                pClearValues=list(clear_values),
            ),
            vk.VK_SUBPASS_CONTENTS_INLINE,
        )
        vk.vkCmdSetViewport(
            cmd,
            0,
            1,
            [
                vk.VkViewport(
                    x=0.0,
                    y=0.0,
                    width=float(self.width),
                    height=float(self.height),
                    minDepth=0.0,
                    maxDepth=1.0,
                )
            ],
        )
        vk.vkCmdSetScissor(cmd, 0, 1, [area])

    def close(self) -> None:
        if getattr(self, "handle", None) is None:
            return
        vk.vkDestroyFramebuffer(self.device.device, self.handle, None)
        for name, img in reversed(list(self.images.items())):
            if name not in self._shared:
                img.close()
        self.handle = None
