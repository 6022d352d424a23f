"""Forward shading: one render pass, every light evaluated per fragment (or per vertex /
per triangle), writing the display colour, the linear radiance and depth (SPEC §4, §6).

Attachments, in fragment-output order: ``color`` (location 0, the chosen output format),
``linear`` (location 1, RGBA32F radiance before clamping), then ``depth`` (D32F). The pass
is independent of the scene's background: each bound scene clears to its own. With
``samples`` > 1 (MSAA) the pass renders ``linear`` and ``depth`` multisampled and
`vkrender.techniques.msaa.MsaaResolve` makes the three outputs from them. A one-sample
frame asking for normals or instance ids draws with `ForwardAovTargets`: the same images
and two more targets for them (`AOV_ATTACHMENTS`), written by the same draws.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..errors import FormatError, choose
from ..glsl_constants import checked_ids
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.formats import FormatInfo
from ..gpu.graph import Pass, Resource, Use, layout_of
from ..gpu.memory import Image
from ..gpu.ownership import Owner
from ..gpu.passes import FullscreenPass
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState, PipelineCache
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from ..gpu.samplers import Sampler
from ..gpu_scene.material_maps import NORMAL_MAP, textured_stages
from ..gpu_scene.prepared import PreparedScene
from ..gpu_scene.scene_buffers import VERTEX_LAYOUT, textured_vertex_layout
from ..gpu_scene.view import ViewBuffer
from ..options import SHADING_MODES as SHADING_NAMES
from ..options import RenderOptions
from .display import Display
from .msaa import Attachments, MsaaResolve, multisampled_attachments
from .scene_pass import ScenePass, bind_scene, scene_inputs

# The shading modes' ids, declared in lib/shading.glsl; their names are the options'.
SHADING_MODES = checked_ids(
    "lib/shading.glsl", "SHADING_", SHADING_NAMES, "shading modes (vkrender.options.Shading)"
)
LINEAR_FORMAT = vk.VK_FORMAT_R32G32B32A32_SFLOAT
DEPTH_FORMAT = vk.VK_FORMAT_D32_SFLOAT
AOV_ATTACHMENTS = (
    Attachment("aov_normal", vk.VK_FORMAT_R16G16_SNORM, then="sample"),
    Attachment("aov_instance", vk.VK_FORMAT_R16_UINT, then="sample"),
)
"""The targets a one-sample forward pass with AOVs writes at locations 2 and 3
(glsl/lib/aov_outputs.glsl): the octahedral normal and the instance record, as the G-buffer
holds them."""
AOV_STAGES = {
    "forward.frag": "forward_aov.frag",
    "forward_textured.frag": "forward_textured_aov.frag",
    "forward_normal_mapped.frag": "forward_normal_mapped_aov.frag",
}


def output_attachments(output: FormatInfo) -> Attachments:
    """The frame's images as one-sample attachments, in fragment-output order: the display
    colour (read back), the linear radiance and depth (also sampled: the linear radiance by
    the display encode of frames with transparency; both, at N samples, by the MSAA
    resolve, `multisampled_attachments`)."""
    colors: list[Attachment | None] = [
        Attachment("color", output.vk_format, then="copy"),
        Attachment("linear", LINEAR_FORMAT, then="sample"),
    ]
    return colors, Attachment("depth", DEPTH_FORMAT, clear=1.0, then="sample")


def shading_mode(name: str) -> int:
    return choose(SHADING_MODES, name, "shading mode")


def forward_pipeline(
    device: Device,
    render_pass: RenderPass,
    key: tuple,
    display: Display,
    clip: tuple[float, ...] | None = None,
    aovs: bool = False,
) -> GraphicsPipeline:
    """The forward pipeline of ``key`` (shading mode, the scene's features) for a render
    pass with the forward pass's attachments (colour, linear, depth): the forward pass's
    own, and with shading ``"transparent"`` the transparent draws, which deferred shading
    also draws after its lighting (`TransparentDraws`). ``clip``: the plane (n, d) of a
    mirror's reflected view (`vkrender.techniques.mirror`), Phong shading only: clipped
    to n·x + d >= 0, front faces clockwise. ``aovs``: the fragment stage that also writes
    `AOV_ATTACHMENTS` (a render pass of `ForwardAovTargets`)."""
    shading, features = key[0], dict(key[1])
    stages = ["forward.vert", "forward.frag"]
    if clip is not None:
        stages[0] = "forward_clipped.vert"
        names = ("CLIP_PLANE_X", "CLIP_PLANE_Y", "CLIP_PLANE_Z", "CLIP_PLANE_W")
        features.update(zip(names, clip, strict=True))
    if shading == "flat":
        stages.insert(1, "forward_flat.geom")
    textured = "MATERIAL_MAPS" in features  # a scene with texture maps (Phong only)
    if textured:
        stages = textured_stages("forward", int(features["MATERIAL_MAPS"]))
    tangents = textured and int(features["MATERIAL_MAPS"]) & NORMAL_MAP
    if shading == "transparent":  # transparent draws: blended into `linear`, over
        features["TRANSPARENT"] = 1
    if aovs:
        stages[-1] = AOV_STAGES[stages[-1]]
    state = GraphicsState(
        blend=(1,) if shading == "transparent" else (),
        masked=(0,) if shading == "transparent" else (),
        depth_write=shading != "transparent",
        front_face_cw=clip is not None,
        vertex=textured_vertex_layout(bool(tangents), "VERTEX_COLORS" in features)
        if textured
        else VERTEX_LAYOUT,
        color_count=2 + len(AOV_ATTACHMENTS) if aovs else 2,
        samples=render_pass.samples,
        spec={
            **({} if textured else {"SHADING": shading_mode(shading)}),  # textured: Phong
            **display.spec(),
            **features,
        },
    )
    return GraphicsPipeline(device, stages, render_pass.handle, state)


class DisplayEncode(Owner):
    """The display encode of frames with transparent materials (forward_encode.frag): a
    render pass over a technique's ``color`` image that writes the display colour from its
    blended linear radiance, once, at the end."""

    def __init__(self, device: Device, color: Image, display: Display) -> None:
        self.render_pass = self.own(RenderPass(device, colors=[Attachment("color", color.format)]))
        self.framebuffer = self.own(
            Framebuffer(self.render_pass, color.width, color.height, borrow={"color": color})
        )
        self.pipeline = self.own(
            GraphicsPipeline(
                device,
                ["fullscreen.vert", "forward_encode.frag"],
                self.render_pass.handle,
                GraphicsState(
                    cull_back=False,
                    depth_test=False,
                    depth_write=False,
                    spec=display.spec(),
                ),
            )
        )
        self.sampler = self.own(Sampler(device, "nearest"))

    def bind(self, linear: Image, label: str) -> tuple[FullscreenPass, DescriptorSet]:
        """The encode pass reading ``linear``, and its descriptor set (the caller closes it)."""
        encode_set = DescriptorSet(self.pipeline.layout)
        encode_set.write_image(
            "linear_radiance", linear.view, layout_of("sampled", linear), self.sampler.handle
        )
        encode = FullscreenPass(
            "display_encode",
            self.framebuffer,
            self.pipeline,
            encode_set,
            [Use(linear, "sampled")],
            label=label,
        )
        return encode, encode_set


class TransparentDraws(Owner):
    """A scene's transparent instances as a technique draws them (``buffers.transparent``):
    the transparent pipeline (`forward_pipeline`, shading ``"transparent"``) from
    ``pipelines``, its scene and map descriptor sets, and the display encode of ``linear``
    after them. The technique places the draws: forward after its opaque ones, deferred in
    a pass of their own after the lighting."""

    def __init__(
        self,
        device: Device,
        pipelines: PipelineCache[GraphicsPipeline],
        buffers: PreparedScene,
        view: ViewBuffer,
        encode: DisplayEncode | None,
        linear: Image,
        label: str,
    ) -> None:
        """``encode`` None: a multisampled frame, whose resolve encodes (no encode pass)."""
        assert buffers.maps is not None
        if not device.features["independentBlend"]:
            raise FormatError(
                f"transparent materials need the feature independentBlend (blend the linear "
                f"target, leave the display colour), which {device.info.name} lacks"
            )
        self.pipeline = pipelines.borrow(self, PipelineCache.key("transparent", buffers.features))
        self.scene_set = self.own(DescriptorSet(self.pipeline.layout))
        bind_scene(self.scene_set, buffers, view)
        self.map_sets = [self.own(ds) for ds in buffers.maps.descriptor_sets(self.pipeline.layout)]
        self.encode: FullscreenPass | None = None
        if encode is not None:
            self.encode, encode_set = encode.bind(linear, label)
            self.own(encode_set)

    def draws(self) -> tuple[GraphicsPipeline, DescriptorSet, list[DescriptorSet]]:
        """What `ScenePass` takes as its ``transparent`` draws."""
        return self.pipeline, self.scene_set, self.map_sets


def writes_aovs(aovs: Sequence[str], samples: int, transparent: bool, culled: bool) -> bool:
    """Whether a forward frame asking for ``aovs`` draws them in its own pass
    (`ForwardAovTargets`): one sample a pixel, normals or instance ids asked; not with
    transparent instances or occlusion culling, whose passes draw with the colour-only
    pipelines. The others draw the G-buffer pass after theirs (`techniques.aovs`): with
    MSAA a pixel's samples may hold several fragments, none of them at its centre."""
    wanted = "normals" in aovs or "instance_ids" in aovs
    return wanted and samples == 1 and not transparent and not culled


class ForwardAovTargets(Owner):
    """The forward pass with `AOV_ATTACHMENTS` besides its own: a render pass and
    framebuffer that borrow the forward pass's images (so what reads those, the resolve,
    the sky, a depth pyramid, sees the same frame) and own the AOV targets, and the
    pipelines whose fragment stages write them. Made on a frame's first use of AOVs."""

    def __init__(self, forward: ForwardPass) -> None:
        self.forward = forward
        rp, fb = forward.render_pass, forward.framebuffer
        colors = [*rp.colors, *AOV_ATTACHMENTS]
        self.render_pass = self.own(RenderPass(forward.device, colors, rp.depth))
        self.framebuffer = self.own(
            Framebuffer(self.render_pass, fb.width, fb.height, borrow=fb.images)
        )
        self.pipelines: PipelineCache[GraphicsPipeline] = self.own(PipelineCache(self._build))

    def _build(self, key: tuple) -> GraphicsPipeline:
        f = self.forward
        return forward_pipeline(f.device, self.render_pass, key, f.display, aovs=True)

    def images(self) -> dict[str, Image]:
        """The targets glsl/aov_surfaces.comp reads, by the G-buffer's names: normal,
        instance, depth."""
        imgs = self.framebuffer.images
        return {
            "normal": imgs["aov_normal"],
            "instance": imgs["aov_instance"],
            "depth": imgs["depth"],
        }


class ForwardPass(Owner):
    """Render pass, framebuffer and one pipeline per shading mode, at one size and format;
    with ``samples`` > 1 multisampled, and the resolve that makes its outputs."""

    technique = "forward"

    def __init__(
        self,
        device: Device,
        width: int,
        height: int,
        output: FormatInfo,
        display: Display | None = None,
        samples: int = 1,
    ) -> None:
        self.device = device
        self.output = output
        self.display = display or Display.of(output)
        self.samples = samples
        self.resolve: MsaaResolve | None = None
        outputs = output_attachments(output)
        colors, depth = multisampled_attachments(outputs, samples) if samples > 1 else outputs
        self.render_pass = self.own(RenderPass(device, colors=colors, depth=depth))
        self.framebuffer = self.own(Framebuffer(self.render_pass, width, height))
        if samples > 1:
            self.resolve = self.own(
                MsaaResolve(device, self.framebuffer.images, outputs, self.display)
            )
        self.pipelines: PipelineCache[GraphicsPipeline] = self.own(PipelineCache(self._build))
        self._encode: DisplayEncode | None = None
        self._aovs: ForwardAovTargets | None = None

    def aov_targets(self) -> ForwardAovTargets:
        """This pass with the AOV targets (made on first use)."""
        if self._aovs is None:
            self._aovs = self.own(ForwardAovTargets(self))
        return self._aovs

    def encode_pass(self) -> DisplayEncode:
        """What frames with transparent materials add (made on first use): a render pass
        over this pass's ``color`` image that writes the display colour from ``linear``."""
        if self._encode is None:
            self._encode = self.own(
                DisplayEncode(self.device, self.framebuffer.images["color"], self.display)
            )
        return self._encode

    def _build(self, key: tuple) -> GraphicsPipeline:
        return forward_pipeline(self.device, self.render_pass, key, self.display)

    def bind(
        self,
        buffers: PreparedScene,
        view: ViewBuffer,
        shading: str = "phong",
        options: RenderOptions | None = None,
    ) -> ForwardBinding:
        """``buffers`` seen through ``view``, shaded in mode ``shading``; ``options``: the
        frame's, whose AOVs are drawn in this pass where `writes_aovs` says so."""
        written = options is not None and writes_aovs(
            options.aovs, self.samples, bool(buffers.transparent), options.occlusion_culling
        )
        return ForwardBinding(self, buffers, view, shading, written)

    def outputs(self) -> list[Image]:
        """The frame's images: color, linear, depth (resolved, with MSAA)."""
        if self.resolve is not None:
            return self.resolve.outputs()
        imgs = self.framebuffer.images
        return [imgs["color"], imgs["linear"], imgs["depth"]]

    def backdrop_targets(self) -> dict[str, Image]:
        """What a pass drawing behind the surfaces (the sky) draws into, by name: the
        outputs, or with MSAA the multisampled ``linear`` and ``depth``, before the
        resolve."""
        if self.resolve is not None:
            return dict(self.framebuffer.images)
        return {image.name: image for image in self.outputs()}


class ForwardBinding(Owner):
    """One scene seen from one view in the forward pass, for one shading mode: its
    descriptor set and the frame-graph pass that draws it."""

    def __init__(
        self,
        pass_: ForwardPass,
        buffers: PreparedScene,
        view: ViewBuffer,
        shading: str,
        aovs: bool = False,
    ) -> None:
        """``aovs``: draw into `ForwardPass.aov_targets` too (`writes_aovs`)."""
        if buffers.maps is not None and shading != "phong":
            raise ValueError(
                f"materials with texture maps are shaded per fragment; shading={shading!r} "
                "is for untextured scenes (use 'phong')"
            )
        self.buffers = buffers
        self.view = view
        self.shading = shading
        self.map_sets: list[DescriptorSet] = []
        targets = pass_.aov_targets() if aovs else None
        self.aov_images = targets.images() if targets is not None else None
        pipelines = targets.pipelines if targets is not None else pass_.pipelines
        self.pipeline = pipelines.borrow(self, PipelineCache.key(shading, buffers.features))
        self.descriptors = self.own(DescriptorSet(self.pipeline.layout))
        bind_scene(self.descriptors, buffers, view)
        if buffers.maps is not None:
            self.map_sets = [
                self.own(ds) for ds in buffers.maps.descriptor_sets(self.pipeline.layout)
            ]
        self.transparent: TransparentDraws | None = None
        self.encode: FullscreenPass | None = None
        self.resolve = pass_.resolve.pass_ if pass_.resolve is not None else None
        if buffers.transparent:
            self.transparent = self.own(
                TransparentDraws(
                    pass_.device,
                    pass_.pipelines,
                    buffers,
                    view,
                    pass_.encode_pass() if pass_.resolve is None else None,
                    pass_.framebuffer.images["linear"],
                    label="forward",
                )
            )
            self.encode = self.transparent.encode
        self.draw = ScenePass(
            "forward",
            targets.framebuffer if targets is not None else pass_.framebuffer,
            self.pipeline,
            self.descriptors,
            buffers,
            view,
            pass_.display.clears(buffers.scene.background),
            map_sets=self.map_sets,
            transparent=self.transparent.draws() if self.transparent is not None else None,
        )

    def passes(self, backdrop: Sequence[Pass] = ()) -> list[Pass]:
        """The frame-graph passes of this technique, in order: the draws, the ``backdrop``
        passes (the sky, into `ForwardPass.backdrop_targets`), then with MSAA the resolve,
        or with transparency the display colour encoded once, from the blended linear
        radiance."""
        finish = self.resolve or self.encode
        return [self.draw, *backdrop, *([finish] if finish is not None else [])]

    def inputs(self) -> list[Resource]:
        """What the host writes for these passes: the scene's and the view's buffers."""
        return scene_inputs(self.buffers, self.view)
