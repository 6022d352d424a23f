"""Forward shading: one render pass, every light evaluated per fragment (or per vertex /
per triangle), writing the display colour, the linear radiance and depth (SPEC §4, §6).

Attachments, in fragment-output order: ``color`` (location 0, the chosen output format),
``linear`` (location 1, RGBA32F radiance before clamping), then ``depth`` (D32F). The pass
is independent of the scene's background: each bound scene clears to its own.
"""

from __future__ import annotations

from ..errors import FormatError, choose
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.formats import FormatInfo
from ..gpu.graph import Pass, Resource, Use, layout_of
from ..gpu.memory import Image
from ..gpu.passes import FullscreenPass
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState, PipelineCache
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from ..gpu.samplers import Sampler
from .display import background_clears, encodes_srgb
from .material_maps import NORMAL_MAP, textured_stages
from .scene_buffers import VERTEX_LAYOUT, VERTEX_LAYOUT_TEXTURED, SceneBuffers
from .scene_pass import ScenePass, bind_scene, scene_inputs
from .view import ViewBuffer

SHADING_MODES = {"flat": 0, "gouraud": 1, "phong": 2}
LINEAR_FORMAT = vk.VK_FORMAT_R32G32B32A32_SFLOAT
DEPTH_FORMAT = vk.VK_FORMAT_D32_SFLOAT


def shading_mode(name: str) -> int:
    return choose(SHADING_MODES, name, "shading mode")


class ForwardPass:
    """Render pass, framebuffer and one pipeline per shading mode, at one size and format."""

    technique = "forward"

    def __init__(self, device: Device, width: int, height: int, output: FormatInfo) -> None:
        self.device = device
        self.output = output
        self.encode_srgb = encodes_srgb(output)
        self.render_pass = RenderPass(
            device,
            colors=[
                Attachment("color", output.vk_format, then="copy"),
                # "sample": read by the display encode of frames with transparency too.
                Attachment("linear", LINEAR_FORMAT, then="sample"),
            ],
            depth=Attachment("depth", DEPTH_FORMAT, clear=1.0, then="sample"),
        )
        try:
            self.framebuffer = Framebuffer(self.render_pass, width, height)
        except BaseException:
            self.render_pass.close()
            raise
        self.pipelines: PipelineCache[GraphicsPipeline] = PipelineCache(self._build)
        self._encode: tuple[RenderPass, Framebuffer, GraphicsPipeline, Sampler] | None = None

    def encode_pass(self) -> tuple[Framebuffer, GraphicsPipeline, Sampler]:
        """What frames with transparent materials add (made on first use): a render pass
        over this pass's ``color`` image that writes the display colour from ``linear``."""
        if self._encode is None:
            rp = RenderPass(self.device, colors=[Attachment("color", self.output.vk_format)])
            made: list = [rp]
            try:
                images = self.framebuffer.images
                made.append(
                    Framebuffer(
                        rp,
                        images["color"].width,
                        images["color"].height,
                        borrow={"color": images["color"]},
                    )
                )
                made.append(
                    GraphicsPipeline(
                        self.device,
                        ["fullscreen.vert", "forward_encode.frag"],
                        rp.handle,
                        GraphicsState(
                            cull_back=False,
                            depth_test=False,
                            depth_write=False,
                            spec={"ENCODE_SRGB": int(self.encode_srgb)},
                        ),
                    )
                )
                made.append(Sampler(self.device, "nearest"))
            except BaseException:
                for obj in reversed(made):
                    obj.close()
                raise
            self._encode = (made[0], made[1], made[2], made[3])
        return self._encode[1:]

    def _build(self, key: tuple) -> GraphicsPipeline:
        shading, features = key[0], dict(key[1])
        stages = ["forward.vert", "forward.frag"]
        if shading == "flat":
            stages.insert(1, "forward_flat.geom")
        textured = "MATERIAL_MAPS" in features  # a scene with texture maps (Phong only)
        if textured:
            stages = textured_stages("forward", int(features["MATERIAL_MAPS"]))
        tangents = textured and int(features["MATERIAL_MAPS"]) & NORMAL_MAP
        if shading == "transparent":  # transparent draws: blended into `linear`, over
            features["TRANSPARENT"] = 1
        state = GraphicsState(
            blend=(1,) if shading == "transparent" else (),
            masked=(0,) if shading == "transparent" else (),
            depth_write=shading != "transparent",
            vertex=VERTEX_LAYOUT_TEXTURED if tangents else VERTEX_LAYOUT,
            color_count=2,
            spec={
                **({} if textured else {"SHADING": shading_mode(shading)}),  # textured: Phong
                "ENCODE_SRGB": int(self.encode_srgb),
                **features,
            },
        )
        return GraphicsPipeline(self.device, stages, self.render_pass.handle, state)

    def bind(
        self, buffers: SceneBuffers, view: ViewBuffer, shading: str = "phong"
    ) -> ForwardBinding:
        """``buffers`` seen through ``view``, shaded in mode ``shading``."""
        return ForwardBinding(self, buffers, view, shading)

    def outputs(self) -> list[Image]:
        imgs = self.framebuffer.images
        return [imgs["color"], imgs["linear"], imgs["depth"]]

    def close(self) -> None:
        if self._encode is not None:
            for obj in reversed(self._encode):
                obj.close()
            self._encode = None
        self.pipelines.close()
        self.framebuffer.close()
        self.render_pass.close()


class ForwardBinding:
    """One scene seen from one view in the forward pass, for one shading mode: its
    descriptor set and the frame-graph pass that draws it."""

    def __init__(
        self, pass_: ForwardPass, buffers: SceneBuffers, view: ViewBuffer, shading: str
    ) -> None:
        if buffers.maps is not None and shading != "phong":
            raise ValueError(
                f"materials with texture maps are shaded per fragment; shading={shading!r} "
                "is for untextured scenes (use 'phong')"
            )
        self.buffers = buffers
        self.view = view
        self.shading = shading
        self.map_sets: list[DescriptorSet] = []
        self._sets: list[DescriptorSet] = []  # the transparent draws' and the encode's
        self._transparent_key: tuple | None = None
        self._pipelines = pass_.pipelines
        self._key = PipelineCache.key(shading, buffers.features)
        self.pipeline = self._pipelines.acquire(self._key)
        try:
            self.descriptors = DescriptorSet(self.pipeline.layout)
            bind_scene(self.descriptors, buffers, view)
            if buffers.maps is not None:
                self.map_sets = buffers.maps.descriptor_sets(self.pipeline.layout)
        except BaseException:
            self._pipelines.release(self._key)
            raise
        transparent = None
        self.encode: FullscreenPass | None = None
        if buffers.transparent:
            try:
                transparent = self._transparent(pass_)
            except BaseException:
                self.close()
                raise
        self.draw = ScenePass(
            "forward",
            pass_.framebuffer,
            self.pipeline,
            self.descriptors,
            buffers,
            view,
            background_clears(buffers.scene.background, pass_.output),
            map_sets=self.map_sets,
            transparent=transparent,
        )

    def _transparent(
        self, pass_: ForwardPass
    ) -> tuple[GraphicsPipeline, DescriptorSet, list[DescriptorSet]]:
        """The transparent draws' pipeline and sets, and the display encode after them."""
        assert self.buffers.maps is not None
        if not pass_.device.features["independentBlend"]:
            raise FormatError(
                f"transparent materials need the feature independentBlend (blend the linear "
                f"target, leave the display colour), which {pass_.device.info.name} lacks"
            )
        self._transparent_key = PipelineCache.key("transparent", self.buffers.features)
        pipeline = self._pipelines.acquire(self._transparent_key)
        scene_set = DescriptorSet(pipeline.layout)
        self._sets.append(scene_set)
        bind_scene(scene_set, self.buffers, self.view)
        map_sets = self.buffers.maps.descriptor_sets(pipeline.layout)
        self._sets += map_sets
        framebuffer, encode, sampler = pass_.encode_pass()
        encode_set = DescriptorSet(encode.layout)
        self._sets.append(encode_set)
        linear = pass_.framebuffer.images["linear"]
        encode_set.write_image(
            "linear_radiance", linear.view, layout_of("sampled", linear), sampler.handle
        )
        self.encode = FullscreenPass(
            "display_encode",
            framebuffer,
            encode,
            encode_set,
            [Use(linear, "sampled")],
            label="forward",
        )
        return pipeline, scene_set, map_sets

    def passes(self) -> list[Pass]:
        """The frame-graph passes of this technique, in order (with transparency: the
        display colour encoded once, from the blended linear radiance, at the end)."""
        return [self.draw] if self.encode is None else [self.draw, self.encode]

    def inputs(self) -> list[Resource]:
        """What the host writes for these passes: the scene's and the view's buffers."""
        return scene_inputs(self.buffers, self.view)

    def close(self) -> None:
        for ds in reversed(self._sets):
            ds.close()
        self._sets.clear()
        if self._transparent_key is not None:
            self._pipelines.release(self._transparent_key)
            self._transparent_key = None
        for ds in reversed(self.map_sets):
            ds.close()
        self.map_sets = []
        self.descriptors.close()
        self._pipelines.release(self._key)
