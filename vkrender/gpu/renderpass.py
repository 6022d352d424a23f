"""Render passes with several attachments: the Vulkan form of the lecture's FBOs.

`Attachment` declares one target (format, load/store, what it is used for afterwards);
`RenderPass` orders the colour attachments as the fragment shader's ``layout(location=i)``
outputs (the lecture's ``glNamedFramebufferDrawBuffers`` list) and checks, before any Vulkan
object is created, that the device supports every format for its use (the lecture's
``glCheckNamedFramebufferStatus``). `Framebuffer` owns the images it renders into, or
borrows those of an earlier pass (a lighting pass over the G-buffer's depth).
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
from .ownership import Owner

ClearValue = Sequence[float] | float
"""An attachment's clear value: RGBA for a colour attachment, depth (or (depth, ...))."""


@dataclass(frozen=True)
class Attachment:
    """One render target of a pass.

    ``then`` says what happens to it after the pass, which decides its image usage and
    the format features checked: ``"copy"`` (read back to the host), ``"sample"`` (read by
    a later pass through a sampler), ``"storage"`` (read or written by a compute pass), or
    ``"none"`` (discarded, e.g. a depth buffer nobody reads). ``clear`` is the default
    clear value; a frame may pass its own. ``load``: ``"clear"`` (default) or ``"keep"``
    (what an earlier pass wrote). ``read_only`` (depth only): the pass tests against the
    depth but never writes it, so shaders may sample the same image meanwhile. ``samples``:
    samples per pixel (MSAA); every attachment of a render pass has the same count.
    """

    name: str
    format: int
    clear: tuple[float, float, float, float] | float = (0.0, 0.0, 0.0, 0.0)
    then: str = "copy"
    load: str = "clear"
    read_only: bool = False
    samples: int = 1

    def __post_init__(self) -> None:
        if self.load not in ("clear", "keep"):
            raise ValueError(f"attachment '{self.name}': load must be 'clear' or 'keep'")
        if self.read_only and (not self.is_depth or self.load != "keep"):
            raise ValueError(
                f"attachment '{self.name}': only a kept depth attachment can be read-only"
            )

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

    @property
    def how(self) -> str:
        """The frame-graph use of this attachment (`vkrender.gpu.graph.USAGES`)."""
        if not self.is_depth:
            return "color"
        return "depth_read" if self.read_only else "depth"

    def layout(self) -> int:
        """The attachment layout, which the render pass keeps from start to end."""
        return {
            "color": vk.VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
            "depth": vk.VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
            "depth_read": vk.VK_IMAGE_LAYOUT_DEPTH_STENCIL_READ_ONLY_OPTIMAL,
        }[self.how]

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


def _description(a: Attachment) -> object:
    """The VkAttachmentDescription of ``a``: loaded or cleared, stored unless nothing
    reads it after, in its one layout before, during and after the pass."""
    # A read-only attachment stores nothing (STORE_OP_NONE, Vulkan 1.3): DONT_CARE
    # would leave its contents undefined, STORE would count as a write.
    store = (
        vk.VK_ATTACHMENT_STORE_OP_NONE
        if a.read_only
        else vk.VK_ATTACHMENT_STORE_OP_DONT_CARE
        if a.then == "none"
        else vk.VK_ATTACHMENT_STORE_OP_STORE
    )
    load = vk.VK_ATTACHMENT_LOAD_OP_CLEAR if a.load == "clear" else vk.VK_ATTACHMENT_LOAD_OP_LOAD
    return vk.VkAttachmentDescription(
        format=a.format,
        samples=a.samples,  # VK_SAMPLE_COUNT_n_BIT == n
        loadOp=load,
        storeOp=store,
        stencilLoadOp=load,
        stencilStoreOp=store
        if aspect_of(a.format) & vk.VK_IMAGE_ASPECT_STENCIL_BIT
        else vk.VK_ATTACHMENT_STORE_OP_DONT_CARE,
        initialLayout=a.layout(),
        finalLayout=a.layout(),
    )


class RenderPass(Owner):
    """A single-subpass render pass: colour attachments in shader-location order + depth.

    Attachments stay in their attachment layout throughout (initial = subpass = final
    layout) and the pass declares no subpass dependencies: the frame graph records the
    transitions and barriers around it (`vkrender.gpu.graph`).
    """

    def __init__(
        self,
        device: Device,
        colors: Sequence[Attachment | None],
        depth: Attachment | None = None,
        view_mask: int = 0,
    ) -> None:
        """``colors``: one entry per fragment-shader output location; ``None`` leaves that
        location without an attachment (VK_ATTACHMENT_UNUSED: its writes are discarded).
        ``view_mask``: multiview (VK_KHR_multiview, core 1.1): each draw is broadcast to
        the attachment layers whose bits are set, ``gl_ViewIndex`` telling them apart."""
        if view_mask and not device.features["multiview"]:
            raise FormatError(f"{device.info.name} lacks the 'multiview' feature")
        self.view_mask = view_mask
        used = [a for a in colors if a is not None]
        all_attachments = used + ([depth] if depth else [])
        counts = {a.samples for a in all_attachments}
        if len(counts) > 1:
            raise ValueError(
                "a render pass's attachments must have one sample count, got "
                + ", ".join(f"{a.name}: {a.samples}" for a in all_attachments)
            )
        self.samples = counts.pop() if counts else 1
        check_formats(device, all_attachments)
        self.device = device
        self.colors, self.depth = list(colors), depth
        self.attachments = all_attachments
        descs = [_description(a) for a in all_attachments]
        color_refs = []
        for slot in colors:
            index = vk.VK_ATTACHMENT_UNUSED if slot is None else used.index(slot)
            layout = vk.VK_IMAGE_LAYOUT_UNDEFINED if slot is None else slot.layout()
            color_refs.append(vk.VkAttachmentReference(attachment=index, layout=layout))
        depth_ref = (
            vk.VkAttachmentReference(attachment=len(used), layout=depth.layout()) if depth else None
        )
        subpass = vk.VkSubpassDescription(
            pipelineBindPoint=vk.VK_PIPELINE_BIND_POINT_GRAPHICS,
            colorAttachmentCount=len(color_refs),
            pColorAttachments=color_refs or None,
            pDepthStencilAttachment=depth_ref,
        )
        multiview = (
            vk.VkRenderPassMultiviewCreateInfo(subpassCount=1, pViewMasks=[view_mask])
            if view_mask
            else None
        )
        self.handle = vk.vkCreateRenderPass(
            device.device,
            vk.VkRenderPassCreateInfo(
                pNext=multiview,
                attachmentCount=len(descs),
                pAttachments=descs,
                subpassCount=1,
                pSubpasses=[subpass],
            ),
            None,
        )
        self.defer(device.undo(vk.vkDestroyRenderPass, self.handle))

    def clear_values(self, values: Mapping[str, ClearValue] | None = None) -> list[object]:
        """VkClearValues in attachment order: ``values[name]`` where given, else the
        attachment's default. A frame passes its own (the scene's background)."""
        values = values or {}
        return [_clear_value(a, values.get(a.name, a.clear)) for a in self.attachments]


class Framebuffer(Owner):
    """The images of a render pass at one size, and the VkFramebuffer that binds them.

    ``borrow``: attachment name → an image some other object owns (the G-buffer's depth, a
    storage output), bound as that attachment and never closed here; the rest are made and
    owned by the framebuffer. ``layers``: the images made have that many layers (a multiple
    of 6: cube compatible) and all are bound, for layered rendering (``gl_Layer``) or, with a
    multiview render pass, one view each; ``layer``: bind only that layer of each image.
    """

    def __init__(
        self,
        render_pass: RenderPass,
        width: int,
        height: int,
        borrow: Mapping[str, Image] | None = None,
        layers: int = 1,
        layer: int | None = None,
    ) -> None:
        self.device = render_pass.device
        self.render_pass = render_pass
        self.width, self.height = width, height
        self.layers = layers
        self.images: dict[str, Image] = {}
        borrow = dict(borrow or {})
        unknown = set(borrow) - {a.name for a in render_pass.attachments}
        if unknown:
            raise ValueError(f"the render pass has no attachment {sorted(unknown)[0]!r}")
        for a in render_pass.attachments:
            if a.name in borrow:
                self.images[a.name] = _check_borrowed(a, borrow[a.name], width, height)
                continue
            self.images[a.name] = self.own(
                Image(
                    self.device,
                    width,
                    height,
                    a.format,
                    a.usage(),
                    layers=layers,
                    cube=layers % 6 == 0 and not a.is_depth,
                    name=a.name if a.samples == 1 else f"{a.name} ({a.samples} samples)",
                    samples=a.samples,
                )
            )
        views = [self._view(self.images[a.name], layer) for a in render_pass.attachments]
        # Layered rendering binds every layer; multiview and a single layer bind one.
        fb_layers = 1 if render_pass.view_mask or layer is not None else layers
        self.handle = vk.vkCreateFramebuffer(
            self.device.device,
            vk.VkFramebufferCreateInfo(
                renderPass=render_pass.handle,
                attachmentCount=len(views),
                pAttachments=views,
                width=width,
                height=height,
                layers=fb_layers,
            ),
            None,
        )
        self.defer(self.device.undo(vk.vkDestroyFramebuffer, self.handle))

    @staticmethod
    def _view(image: Image, layer: int | None) -> object:
        if layer is not None:
            return image.create_view(vk.VK_IMAGE_VIEW_TYPE_2D, base_layer=layer, layer_count=1)
        if image.layers == 1:
            return image.view
        return image.create_view(vk.VK_IMAGE_VIEW_TYPE_2D_ARRAY)

    def uses(self, keep_others: bool = False) -> list[Use]:
        """A pass over the whole framebuffer uses every attachment as the render pass
        declares it, in its format; a cleared one keeps nothing earlier (``discard``),
        unless ``keep_others``: a pass over one layer keeps the image's other layers."""
        return [
            Use(
                self.images[a.name],
                a.how,
                format=a.format,
                discard=a.load == "clear" and not keep_others,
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


def _check_borrowed(a: Attachment, image: Image, width: int, height: int) -> Image:
    """``image`` if it can be attachment ``a`` at this size, else a ValueError naming both."""
    need = (
        vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT
        if a.is_depth
        else vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT
    )
    problem = (
        f"it is {format_name(image.format)}, the attachment {format_name(a.format)}"
        if image.format != a.format
        else f"it is {image.width}x{image.height}, the framebuffer {width}x{height}"
        if (image.width, image.height) != (width, height)
        else f"it has {image.samples} samples per pixel, the attachment {a.samples}"
        if image.samples != a.samples
        else "it was not made with attachment usage"
        if not image.usage & need
        else ""
    )
    if problem:
        raise ValueError(f"image '{image.name}' cannot be attachment '{a.name}': {problem}")
    return image
