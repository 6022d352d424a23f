"""Forward shading: one render pass, every light evaluated per fragment (or per vertex /
per triangle), writing the display colour, the linear radiance and depth (SPEC §4, §6).

Attachments, in fragment-output order: ``color`` (location 0, the chosen output format),
``linear`` (location 1, RGBA32F radiance before clamping), then ``depth`` (D32F).
"""
from __future__ import annotations

from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.formats import FormatInfo
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from ..color import linear_to_srgb
from .scene_buffers import VERTEX_LAYOUT, SceneBuffers

SHADING_MODES = {"flat": 0, "gouraud": 1, "phong": 2}
LINEAR_FORMAT = vk.VK_FORMAT_R32G32B32A32_SFLOAT
DEPTH_FORMAT = vk.VK_FORMAT_D32_SFLOAT


def shading_mode(name: str) -> int:
    try:
        return SHADING_MODES[name]
    except KeyError:
        raise ValueError(f"unknown shading mode {name!r}; choose one of "
                         f"{', '.join(SHADING_MODES)}") from None


class ForwardPass:
    """Render pass, framebuffer and one pipeline per shading mode, at one size and format."""

    def __init__(self, device: Device, width: int, height: int, output: FormatInfo,
                 background: tuple[float, float, float], keep: bool = True) -> None:
        self.device = device
        self.output = output
        self.encode_srgb = not output.srgb and output.dtype.kind == "u"
        bg = tuple(float(c) for c in background)
        shown = tuple(float(c) for c in linear_to_srgb([min(max(c, 0.0), 1.0) for c in bg])) \
            if self.encode_srgb else bg
        then = "copy" if keep else "none"
        self.render_pass = RenderPass(device, colors=[
            Attachment("color", output.vk_format, clear=(*shown, 1.0), then="copy"),
            Attachment("linear", LINEAR_FORMAT, clear=(*bg, 1.0), then=then),
        ], depth=Attachment("depth", DEPTH_FORMAT, clear=1.0, then=then))
        self.framebuffer = Framebuffer(self.render_pass, width, height)
        self._pipelines: dict[str, GraphicsPipeline] = {}

    def pipeline(self, shading: str) -> GraphicsPipeline:
        """The pipeline for a shading mode, created on first use."""
        mode = shading_mode(shading)
        if shading not in self._pipelines:
            stages = ["forward.vert", "forward.frag"]
            if shading == "flat":
                stages.insert(1, "forward_flat.geom")
            state = GraphicsState(vertex=VERTEX_LAYOUT, color_count=2,
                                  spec={"SHADING": mode, "ENCODE_SRGB": int(self.encode_srgb)})
            self._pipelines[shading] = GraphicsPipeline(
                self.device, stages, self.render_pass.handle, state)
        return self._pipelines[shading]

    def descriptors(self, shading: str, buffers: SceneBuffers) -> DescriptorSet:
        """A descriptor set binding the scene's buffers for the mode's pipeline."""
        ds = DescriptorSet(self.pipeline(shading).layout)
        ds.write_buffer(0, buffers.frame)
        ds.write_buffer(1, buffers.instances)
        ds.write_buffer(2, buffers.lights)
        return ds

    def record(self, cmd: object, shading: str, buffers: SceneBuffers,
               descriptors: DescriptorSet) -> None:
        pipe = self.pipeline(shading)
        self.framebuffer.begin(cmd)
        vk.vkCmdBindPipeline(cmd, vk.VK_PIPELINE_BIND_POINT_GRAPHICS, pipe.handle)
        vk.vkCmdBindDescriptorSets(cmd, vk.VK_PIPELINE_BIND_POINT_GRAPHICS, pipe.layout.handle,
                                   0, 1, [descriptors.handle], 0, None)
        buffers.record_draws(cmd)
        vk.vkCmdEndRenderPass(cmd)

    def close(self) -> None:
        for p in reversed(list(self._pipelines.values())):
            p.close()
        self._pipelines.clear()
        self.framebuffer.close()
        self.render_pass.close()
