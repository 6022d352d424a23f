"""Forward shading: one render pass, every light evaluated per fragment (or per vertex /
per triangle), writing the display colour, the linear radiance and depth (SPEC §4, §6).

Attachments, in fragment-output order: ``color`` (location 0, the chosen output format),
``linear`` (location 1, RGBA32F radiance before clamping), then ``depth`` (D32F).
"""
from __future__ import annotations

from ..errors import choose
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.formats import FormatInfo
from ..gpu.memory import Image
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState, PipelineCache
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from ..color import linear_to_srgb
from ..scene.camera import Camera
from .scene_buffers import VERTEX_LAYOUT, SceneBuffers
from .timing import PassTimer

SHADING_MODES = {"flat": 0, "gouraud": 1, "phong": 2}
LINEAR_FORMAT = vk.VK_FORMAT_R32G32B32A32_SFLOAT
DEPTH_FORMAT = vk.VK_FORMAT_D32_SFLOAT


def shading_mode(name: str) -> int:
    return choose(SHADING_MODES, name, "shading mode")


class ForwardPass:
    """Render pass, framebuffer and one pipeline per shading mode, at one size and format."""

    technique = "forward"

    def __init__(self, device: Device, width: int, height: int, output: FormatInfo,
                 background: tuple[float, float, float]) -> None:
        self.device = device
        self.output = output
        self.encode_srgb = not output.srgb and output.dtype.kind == "u"
        bg = tuple(float(c) for c in background)
        shown = tuple(float(c) for c in linear_to_srgb([min(max(c, 0.0), 1.0) for c in bg])) \
            if self.encode_srgb else bg
        self.render_pass = RenderPass(device, colors=[
            Attachment("color", output.vk_format, clear=(*shown, 1.0), then="copy"),
            Attachment("linear", LINEAR_FORMAT, clear=(*bg, 1.0), then="copy"),
        ], depth=Attachment("depth", DEPTH_FORMAT, clear=1.0, then="copy"))
        self.framebuffer = Framebuffer(self.render_pass, width, height)
        self.pipelines: PipelineCache[GraphicsPipeline] = PipelineCache(self._build)

    def _build(self, key: tuple) -> GraphicsPipeline:
        shading, features = key[0], dict(key[1])
        stages = ["forward.vert", "forward.frag"]
        if shading == "flat":
            stages.insert(1, "forward_flat.geom")
        state = GraphicsState(vertex=VERTEX_LAYOUT, color_count=2,
                              spec={"SHADING": shading_mode(shading),
                                    "ENCODE_SRGB": int(self.encode_srgb), **features})
        return GraphicsPipeline(self.device, stages, self.render_pass.handle, state)

    def bind(self, buffers: SceneBuffers, shading: str = "phong") -> "ForwardBinding":
        return ForwardBinding(self, buffers, shading)

    def outputs(self) -> list[Image]:
        imgs = self.framebuffer.images
        return [imgs["color"], imgs["linear"], imgs["depth"]]

    def record(self, cmd: object, binding: "ForwardBinding", timer: PassTimer,
               readback: bool) -> None:
        """The render pass; its final layouts already suit the readback copies."""
        binding.buffers.record_pass(cmd, self.framebuffer, binding.pipeline,
                                    binding.descriptors)
        timer.mark(cmd, "forward")

    def close(self) -> None:
        self.pipelines.close()
        self.framebuffer.close()
        self.render_pass.close()


class ForwardBinding:
    """The descriptor set of one scene in the forward pass, for one shading mode."""

    def __init__(self, pass_: ForwardPass, buffers: SceneBuffers, shading: str) -> None:
        self.buffers = buffers
        self.shading = shading
        self._pipelines = pass_.pipelines
        self._key = PipelineCache.key(shading, buffers.features)
        self.pipeline = self._pipelines.acquire(self._key)
        self.descriptors = DescriptorSet(self.pipeline.layout)
        self.descriptors.write_buffer(0, buffers.frame)
        self.descriptors.write_buffer(1, buffers.instances)
        self.descriptors.write_buffer(2, buffers.lights)

    def set_camera(self, camera: Camera, aspect: float) -> None:
        """Nothing beyond the scene's frame constants depends on the camera here."""

    def close(self) -> None:
        self.descriptors.close()
        self._pipelines.release(self._key)
