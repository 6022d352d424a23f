"""Forward shading: one render pass, every light evaluated per fragment (or per vertex /
per triangle), writing the display colour, the linear radiance and depth (SPEC §4, §6).

Attachments, in fragment-output order: ``color`` (location 0, the chosen output format),
``linear`` (location 1, RGBA32F radiance before clamping), then ``depth`` (D32F). The pass
is independent of the scene's background: each bound scene clears to its own.
"""

from __future__ import annotations

from ..errors import choose
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.formats import FormatInfo
from ..gpu.graph import Pass, Resource
from ..gpu.memory import Image
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState, PipelineCache
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from .display import background_clears, encodes_srgb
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
                Attachment("linear", LINEAR_FORMAT, then="copy"),
            ],
            depth=Attachment("depth", DEPTH_FORMAT, clear=1.0, then="sample"),
        )
        try:
            self.framebuffer = Framebuffer(self.render_pass, width, height)
        except BaseException:
            self.render_pass.close()
            raise
        self.pipelines: PipelineCache[GraphicsPipeline] = PipelineCache(self._build)

    def _build(self, key: tuple) -> GraphicsPipeline:
        shading, features = key[0], dict(key[1])
        stages = ["forward.vert", "forward.frag"]
        if shading == "flat":
            stages.insert(1, "forward_flat.geom")
        textured = "MATERIAL_MAPS" in features  # a scene with texture maps (Phong only)
        if textured:
            stages = ["forward_textured.vert", "forward_textured.frag"]
        state = GraphicsState(
            vertex=VERTEX_LAYOUT_TEXTURED if textured else VERTEX_LAYOUT,
            color_count=2,
            spec={
                **({} if textured else {"SHADING": shading_mode(shading)}),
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
        self.draw = ScenePass(
            "forward",
            pass_.framebuffer,
            self.pipeline,
            self.descriptors,
            buffers,
            view,
            background_clears(buffers.scene.background, pass_.output),
            self.map_sets,
        )

    def passes(self) -> list[Pass]:
        """The frame-graph passes of this technique, in order."""
        return [self.draw]

    def inputs(self) -> list[Resource]:
        """What the host writes for these passes: the scene's and the view's buffers."""
        return scene_inputs(self.buffers, self.view)

    def close(self) -> None:
        for ds in reversed(self.map_sets):
            ds.close()
        self.descriptors.close()
        self._pipelines.release(self._key)
