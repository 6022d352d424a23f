"""A planar mirror through the stencil (the lecture's stencil use), after the forward pass:

1. ``reflection``: the scene drawn from the camera reflected about the mirror's plane
   (view V R, `vkrender.scene.mirror`; triangles wound the other way, so front faces are
   clockwise), clipped to the mirror's front by ``gl_ClipDistance`` (forward_clipped.vert),
   into targets of its own (a second `ForwardPass`);
2. ``mirror_stencil``: the forward pass's depth copied into a depth-stencil attachment, then
   the mirror drawn against it without colour: its visible fragments set the stencil to 1;
3. ``mirror_composite``: a full-screen pass over the frame's colour and linear radiance with
   the stencil test EQUAL 1: there, the reflection's linear radiance times the mirror's tint
   (encoded for display as every technique does); elsewhere the frame stays as drawn.

One mirror and one level (no mirror in the mirror: the reflected view draws the mirror's
own mesh on its plane, where the clip plane removes it). Forward shading only, single
sample, untextured, opaque scenes without an environment background: `check_mirror_frame`
refuses the others before any GPU work.
"""

from __future__ import annotations

import numpy as np

from ..errors import FormatError
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.formats import depth_stencil_format
from ..gpu.graph import Resource, Use, layout_of
from ..gpu.memory import Buffer, Image
from ..gpu.ownership import Owner
from ..gpu.passes import FullscreenPass
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState, StencilState
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from ..gpu.samplers import Sampler
from ..gpu_scene.prepared import PreparedScene
from ..gpu_scene.scene_buffers import VERTEX_LAYOUT
from ..gpu_scene.view import ViewBuffer
from ..scene.camera import Camera
from ..scene.mirror import MirrorPlane
from ..scene.scene import Scene
from .display import Display
from .forward import ForwardPass, forward_pipeline
from .scene_pass import scene_resources

LABEL = "mirror"
"""The timer's name of the three passes together (`Frame.gpu_ms`)."""
MARKED = 1
"""The stencil value of the mirror's visible pixels."""
CLIP_EPSILON = 1e-5
"""How far in front of its plane the reflected view starts (the mirror's own mesh is cut)."""


def check_mirror_frame(
    device: Device,
    scene: Scene,
    technique: str,
    samples: int,
    culling: bool,
    what: str = "planar mirrors",
) -> None:
    """ValueError for a frame ``what`` (a mirror, water: a reflected view) cannot be drawn
    in, naming what to change; FormatError for a device without clip distances (or, for a
    mirror, a depth-stencil format)."""
    if not device.features["shaderClipDistance"]:
        raise FormatError(f"{what} need shaderClipDistance, which {device.info.name} lacks")
    if what == "planar mirrors":
        _stencil_format(device)
    if technique != "forward":
        raise ValueError(f"{what} are drawn by the forward technique, not {technique!r}")
    if samples > 1:
        raise ValueError(f"{what} are drawn single-sample; this Renderer has msaa={samples}")
    if culling:
        raise ValueError(f"{what} and occlusion_culling do not combine: turn one off")
    if scene.environment is not None and scene.environment.background:
        raise ValueError(
            f"a scene with {what} keeps its flat background: use an Environment with "
            "background=False"
        )
    for inst in scene.instances:
        if inst.material.textured or inst.material.opacity < 1.0:
            raise ValueError(
                f"material {inst.material.name!r}: a scene with {what} is untextured and "
                "opaque (texture maps and transparency are not drawn in a reflected view)"
            )


def over_forward(
    owner: Owner, device: Device, forward: ForwardPass, depth: Attachment, depth_image: Image
) -> tuple[RenderPass, Framebuffer]:
    """A render pass and framebuffer, owned by ``owner``, that draw over forward's finished
    colour (kept, then copied out) and linear radiance (kept, then sampled), tested against
    ``depth`` (``depth_image`` borrowed): the mirror's composite and the water's surface."""
    images = forward.framebuffer.images
    kept = [
        Attachment("color", images["color"].format, then="copy", load="keep"),
        Attachment("linear", images["linear"].format, then="sample", load="keep"),
    ]
    rp = owner.own(RenderPass(device, kept, depth=depth))
    linear = images["linear"]
    borrow = {"color": images["color"], "linear": linear, depth.name: depth_image}
    fb = owner.own(Framebuffer(rp, linear.width, linear.height, borrow=borrow))
    return rp, fb


class ReflectionPass(ForwardPass):
    """A `ForwardPass` whose pipelines draw the reflected view: clipped to the mirror's
    front, front faces clockwise (the view's determinant is -1)."""

    def __init__(self, *args: object, plane: tuple[float, ...], **kwargs: object) -> None:
        self.plane = plane
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]

    def _build(self, key: tuple) -> GraphicsPipeline:
        return forward_pipeline(self.device, self.render_pass, key, self.display, clip=self.plane)


def _stencil_format(device: Device) -> int:
    def offered(fmt: int) -> bool:
        usage = device.format_features(fmt)
        return bool(usage & vk.VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT)

    return depth_stencil_format(offered, device.info.name)


class MirrorPasses(Owner):
    """The passes that put one planar mirror into a forward frame (the module docstring):
    its reflected view, its stencil and the composite, over ``forward``'s targets."""

    def __init__(
        self,
        device: Device,
        forward: ForwardPass,
        buffers: PreparedScene,
        view: ViewBuffer,
        mirror: MirrorPlane,
    ) -> None:
        if not device.features["shaderClipDistance"]:
            raise FormatError(
                f"planar mirrors need shaderClipDistance, which {device.info.name} lacks"
            )
        self.mirror = mirror
        self.buffers = buffers
        self.view = view
        w, h = view.width, view.height
        n, d = mirror.normal, mirror.offset - CLIP_EPSILON
        self.reflected_view = self.own(ViewBuffer(device, w, h))
        self.reflection = self.own(
            ReflectionPass(device, w, h, forward.output, forward.display, plane=(*n, d))
        )
        self.reflected = self.own(self.reflection.bind(buffers, self.reflected_view, "phong"))
        self.reflected.draw.label = LABEL  # timed as one: the mirror's cost
        self.sampler = self.own(Sampler(device, "nearest"))
        self.stencil_pass = self.own(
            _StencilPass(device, forward, buffers, view, mirror, self.sampler)
        )
        self.stencil = self.stencil_pass.image
        self.composite = self._composite(device, forward, forward.display)

    def _composite(self, device: Device, forward: ForwardPass, display: Display) -> FullscreenPass:
        depth = Attachment(
            "mirror_stencil", self.stencil.format, then="copy", load="keep", read_only=True
        )
        rp, fb = over_forward(self, device, forward, depth, self.stencil)
        tint = dict(
            zip(("MIRROR_TINT_R", "MIRROR_TINT_G", "MIRROR_TINT_B"), self.mirror.tint, strict=True)
        )
        pipeline = self.own(
            GraphicsPipeline(
                device,
                ["fullscreen.vert", "mirror_composite.frag"],
                rp.handle,
                GraphicsState(
                    cull_back=False,
                    depth_test=False,
                    depth_write=False,
                    color_count=2,
                    stencil=StencilState(
                        compare=vk.VK_COMPARE_OP_EQUAL, reference=MARKED, write_mask=0
                    ),
                    spec={**display.spec(), **tint},
                ),
            )
        )
        descriptors = self.own(DescriptorSet(pipeline.layout))
        reflected = self.reflection.framebuffer.images["linear"]
        descriptors.write_image(
            "reflection", reflected.view, layout_of("sampled", reflected), self.sampler.handle
        )
        return FullscreenPass(
            "mirror_composite", fb, pipeline, descriptors, [Use(reflected, "sampled")], label=LABEL
        )

    def set_camera(self, camera: Camera) -> None:
        """The reflected view of ``camera``: view V R from the reflected eye."""
        w, h = self.view.width, self.view.height
        r = self.mirror.reflection()
        eye = (r @ np.append(np.asarray(camera.eye, dtype=np.float64), 1.0))[:3]
        self.reflected_view.set_matrices(
            camera.view() @ r, camera.projection(w / h), eye, camera.near, camera.far
        )

    def passes(self) -> list:
        """After the forward pass (and before any readback): reflection, stencil, composite."""
        return [*self.reflected.passes(), self.stencil_pass, self.composite]

    def inputs(self) -> list[Resource]:
        return [self.reflected_view.buffer]


class _StencilPass(Owner):
    """The mirror's stencil: forward's depth copied in, then the mirror drawn against it
    (depth LESS_OR_EQUAL, no writes but the stencil's REPLACE where it passes)."""

    queue = "graphics"

    def __init__(
        self,
        device: Device,
        forward: ForwardPass,
        buffers: PreparedScene,
        view: ViewBuffer,
        mirror: MirrorPlane,
        sampler: Sampler,
    ) -> None:
        self.name, self.label = "mirror_stencil", LABEL
        self.buffers, self.view = buffers, view
        self.depth = forward.framebuffer.images["depth"]
        fmt = _stencil_format(device)
        self.render_pass = self.own(
            RenderPass(device, [], depth=Attachment("mirror_stencil", fmt, 1.0, "copy"))
        )
        self.framebuffer = self.own(Framebuffer(self.render_pass, view.width, view.height))
        self.image: Image = self.framebuffer.images["mirror_stencil"]
        self.copy = self.own(
            GraphicsPipeline(
                device,
                ["fullscreen.vert", "mirror_depth.frag"],
                self.render_pass.handle,
                GraphicsState(
                    cull_back=False, depth_compare=vk.VK_COMPARE_OP_ALWAYS, color_count=0
                ),
            )
        )
        self.copy_set = self.own(DescriptorSet(self.copy.layout))
        self.copy_set.write_image(
            "scene_depth", self.depth.view, layout_of("sampled", self.depth), sampler.handle
        )
        self.mark = self.own(
            GraphicsPipeline(
                device,
                ["mirror_mark.vert", "mirror_mark.frag"],
                self.render_pass.handle,
                GraphicsState(
                    vertex=VERTEX_LAYOUT,
                    depth_compare=vk.VK_COMPARE_OP_LESS_OR_EQUAL,
                    depth_write=False,
                    color_count=0,
                    stencil=StencilState(pass_op=vk.VK_STENCIL_OP_REPLACE, reference=MARKED),
                ),
            )
        )
        self.mark_set = self.own(DescriptorSet(self.mark.layout))
        names = self.mark.layout.binding_names()
        for name, use in scene_resources(buffers, view).items():
            if name in names and isinstance(use.resource, Buffer):
                self.mark_set.write_buffer(name, use.resource)
        self.draw = buffers.instance_draw(mirror.instance)
        self.clear_values = self.render_pass.clear_values(None)

    def uses(self) -> list[Use]:
        b = self.buffers
        return [
            *self.framebuffer.uses(),
            Use(self.depth, "sampled"),
            *scene_resources(b, self.view).values(),
            Use(b.instances, "vertex"),
            Use(b.vertices, "vertex"),
            Use(b.indices, "vertex"),
        ]

    def record(self, cmd: object) -> None:
        b, d = self.buffers, self.draw
        self.framebuffer.begin(cmd, self.clear_values)
        self.copy.bind(cmd, self.copy_set)
        vk.vkCmdDraw(cmd, 3, 1, 0, 0)
        self.mark.bind(cmd, self.mark_set)
        vk.vkCmdBindVertexBuffers(cmd, 0, 2, [b.vertices.buffer, b.instances.buffer], [0, 0])
        vk.vkCmdBindIndexBuffer(cmd, b.indices.buffer, 0, vk.VK_INDEX_TYPE_UINT32)
        vk.vkCmdDrawIndexed(cmd, d.index_count, 1, d.first_index, d.vertex_offset, d.first_instance)
        vk.vkCmdEndRenderPass(cmd)
