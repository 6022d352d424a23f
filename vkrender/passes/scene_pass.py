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


def scene_resources(buffers: SceneBuffers, view: ViewBuffer) -> dict[str, Use]:
    """The scene's and the view's buffers that shaders bind, by GLSL binding name, with how
    they read them: what a pass writes into its descriptors and declares to the graph."""
    return {
        "frame": Use(buffers.frame, "storage_read"),
        "instances": Use(buffers.instances, "storage_read"),
        "lights": Use(buffers.lights, "uniform"),
        "view": Use(view.buffer, "uniform"),
    }


def bind_scene(descriptors: DescriptorSet, buffers: SceneBuffers, view: ViewBuffer) -> None:
    """Write the scene's and the view's buffers into ``descriptors`` by binding name."""
    for name, use in scene_resources(buffers, view).items():
        assert isinstance(use.resource, Buffer)
        descriptors.write_buffer(name, use.resource)


def scene_inputs(buffers: SceneBuffers, view: ViewBuffer) -> list[Buffer]:
    """The buffers the host writes, inputs of every frame that draws the scene from the
    view: the bound ones, and the vertex and index buffers."""
    return [
        buffers.frame,
        buffers.instances,
        buffers.lights,
        view.buffer,
        buffers.vertices,
        buffers.indices,
    ]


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
        b = self.buffers
        return [
            *self.framebuffer.uses(),
            *scene_resources(b, self.view).values(),
            Use(b.instances, "vertex"),
            Use(b.vertices, "vertex"),
            Use(b.indices, "vertex"),
        ]

    def record(self, cmd: object) -> None:
        self.framebuffer.begin(cmd, self.clear_values)
        self.pipeline.bind(cmd, self.descriptors)
        self.buffers.record_draws(cmd)
        vk.vkCmdEndRenderPass(cmd)
