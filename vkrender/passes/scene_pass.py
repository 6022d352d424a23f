"""A render pass that draws the whole scene: the forward pass and the G-buffer pass.

`ScenePass` is a frame-graph pass (`vkrender.gpu.graph.Pass`): it writes every attachment
of its framebuffer (cleared, so earlier contents are discarded), reads the scene's buffers
and one view's, and records one instanced draw per mesh with one pipeline.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ..gpu._vk import vk
from ..gpu.graph import Use
from ..gpu.memory import Buffer
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline
from ..gpu.renderpass import ClearValue, Framebuffer
from .scene_buffers import SceneBuffers
from .view import ViewBuffer


def scene_inputs(buffers: SceneBuffers) -> list[Buffer]:
    """The scene's buffers, which the host writes: inputs of every frame that draws it."""
    return [buffers.frame, buffers.lights, buffers.instances, buffers.vertices, buffers.indices]


class ScenePass:
    """Draw ``buffers`` into ``framebuffer`` with ``pipeline``, clearing to ``clears``
    (attachment name → clear value; the others take their attachment's default)."""

    queue = "graphics"

    def __init__(
        self,
        name: str,
        framebuffer: Framebuffer,
        pipeline: GraphicsPipeline,
        descriptors: DescriptorSet,
        buffers: SceneBuffers,
        view: ViewBuffer,
        clears: Mapping[str, ClearValue] | None = None,
    ) -> None:
        self.name = self.label = name
        self.framebuffer = framebuffer
        self.pipeline = pipeline
        self.descriptors = descriptors
        self.buffers = buffers
        self.view = view
        self.clear_values = framebuffer.render_pass.clear_values(clears)

    def uses(self) -> Sequence[Use]:
        images = self.framebuffer.images
        out = [
            Use(images[a.name], "depth" if a.is_depth else "color", format=a.format, discard=True)
            for a in self.framebuffer.render_pass.attachments
        ]
        b = self.buffers
        out += [
            Use(b.frame, "uniform"),
            Use(b.lights, "uniform"),
            Use(b.instances, "storage_read"),
            Use(b.vertices, "vertex"),
            Use(b.indices, "vertex"),
            Use(self.view.buffer, "uniform"),
        ]
        return out

    def record(self, cmd: object) -> None:
        self.framebuffer.begin(cmd, self.clear_values)
        vk.vkCmdBindPipeline(cmd, vk.VK_PIPELINE_BIND_POINT_GRAPHICS, self.pipeline.handle)
        vk.vkCmdBindDescriptorSets(
            cmd,
            vk.VK_PIPELINE_BIND_POINT_GRAPHICS,
            self.pipeline.layout.handle,
            0,
            1,
            [self.descriptors.handle],
            0,
            None,
        )
        self.buffers.record_draws(cmd)
        vk.vkCmdEndRenderPass(cmd)
