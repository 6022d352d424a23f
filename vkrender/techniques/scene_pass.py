"""A render pass that draws the whole scene: the forward pass and the G-buffer pass.

`ScenePass` is a frame-graph pass (`vkrender.gpu.graph.Pass`): it writes every attachment
of its framebuffer (cleared, so earlier contents are discarded), reads the scene's buffers
and one view's, and records one instanced draw per mesh with one pipeline.
`IndirectScenePass` draws a GPU-written list instead: one indirect draw per instance
(`vkrender.techniques.occlusion`); `TransparentPass` only the transparent instances (deferred).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..gpu._vk import vk
from ..gpu.graph import Resource, Use
from ..gpu.memory import Buffer
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline
from ..gpu.renderpass import ClearValue, Framebuffer
from ..gpu_scene.prepared import PreparedScene
from ..gpu_scene.view import ViewBuffer

# VkDrawIndexedIndirectCommand, one element of an indirect draw list.
DRAW_COMMAND_DTYPE = np.dtype(
    [
        ("index_count", "<u4"),
        ("instance_count", "<u4"),
        ("first_index", "<u4"),
        ("vertex_offset", "<i4"),
        ("first_instance", "<u4"),
    ]
)


def scene_resources(buffers: PreparedScene, view: ViewBuffer) -> dict[str, Use]:
    """The scene's and the view's resources that shaders bind, by GLSL binding name, with
    how they read them: what a pass writes into its descriptors and declares to the graph.
    ``shadow_maps`` is written by the frame's shadow pass (`PreparedScene.shadows`)."""
    return {
        "frame": Use(buffers.frame, "uniform"),
        "light_count": Use(buffers.light_count, "storage_read"),
        "instances": Use(buffers.instances, "storage_read"),
        "lights": Use(buffers.lights, "uniform"),
        "view": Use(view.buffer, "uniform"),
        "shadow_maps": buffers.shadows.use(),
        **buffers.environment.resources(),
    }


def bind_scene(descriptors: DescriptorSet, buffers: PreparedScene, view: ViewBuffer) -> None:
    """Write the scene's and the view's resources into ``descriptors`` by binding name."""
    environment = buffers.environment.resources()
    for name, use in scene_resources(buffers, view).items():
        if isinstance(use.resource, Buffer) and name not in environment:
            descriptors.write_buffer(name, use.resource)
    buffers.shadows.bind(descriptors)
    buffers.environment.bind(descriptors)


def scene_inputs(buffers: PreparedScene, view: ViewBuffer) -> list[Resource]:
    """What the host writes, inputs of every frame that draws the scene from the view:
    the bound buffers, the vertex and index buffers, the uploaded texture maps (and a
    shadow placeholder)."""
    maps = buffers.maps.images() if buffers.maps is not None else []
    return [
        buffers.frame,
        buffers.light_count,
        buffers.instances,
        buffers.lights,
        view.buffer,
        buffers.vertices,
        buffers.indices,
        *maps,
        *buffers.shadows.inputs(),
        *buffers.environment.inputs(),
    ]


class ScenePass:
    """Draw ``buffers`` into ``framebuffer`` with ``pipeline``, clearing to ``clears``
    (attachment name → clear value; the others take their attachment's default).
    ``keep_others``: the framebuffer is one layer of its images, whose other layers an
    earlier pass wrote (a cube face); ``extra``: further uses of its shaders (a buffer of
    view matrices). A scene with texture maps draws each group of maps with its set of
    ``pipeline``'s layout: the binding makes them (`MaterialMaps.descriptor_sets`) and
    closes them."""

    queue = "graphics"

    def __init__(
        self,
        name: str,
        framebuffer: Framebuffer,
        pipeline: GraphicsPipeline,
        descriptors: DescriptorSet,
        buffers: PreparedScene,
        view: ViewBuffer,
        clears: Mapping[str, ClearValue] | None = None,
        keep_others: bool = False,
        extra: Sequence[Use] = (),
        label: str | None = None,
        map_sets: Sequence[DescriptorSet] = (),
        transparent: tuple[GraphicsPipeline, DescriptorSet, Sequence[DescriptorSet]] | None = None,
    ) -> None:
        """``transparent``: the pipeline, scene descriptors and map sets that draw the
        transparent instances after the opaque ones, back to front from the view's eye as
        it is when the pass is recorded (`PreparedFrame.set_camera` does not re-sort)."""
        self.name = name
        self.label = label or name
        self.keep_others = keep_others
        self.extra = list(extra)
        self.map_sets = list(map_sets)
        self.transparent = transparent
        self.framebuffer = framebuffer
        self.pipeline = pipeline
        self.descriptors = descriptors
        self.buffers = buffers
        self.view = view
        self.clear_values = framebuffer.render_pass.clear_values(clears)

    def uses(self) -> Sequence[Use]:
        b = self.buffers
        return [
            *self.framebuffer.uses(self.keep_others),
            *scene_resources(b, self.view).values(),
            *self.extra,
            Use(b.instances, "vertex"),
            Use(b.vertices, "vertex"),
            Use(b.indices, "vertex"),
            *(b.maps.uses() if b.maps is not None else []),
        ]

    def record(self, cmd: object) -> None:
        self.framebuffer.begin(cmd, self.clear_values)
        self.pipeline.bind(cmd, self.descriptors)
        self.record_draws(cmd)
        vk.vkCmdEndRenderPass(cmd)

    def record_draws(self, cmd: object) -> None:
        """The draws inside the render pass: one instanced draw per mesh (per group of
        texture maps), each mesh's instances nearest the view's eye first
        (`vkrender.gpu_scene.draw_order`), then the transparent instances back to front."""
        eye = self.view.eye()
        self.buffers.record_draws(cmd, self.pipeline.layout, self.map_sets, eye=eye)
        if self.transparent is not None:
            pipeline, descriptors, map_sets = self.transparent
            pipeline.bind(cmd, descriptors)
            self.buffers.record_draws(cmd, pipeline.layout, map_sets, transparent=True, eye=eye)


class TransparentPass(ScenePass):
    """A `ScenePass` drawing only the scene's transparent instances, back to front from the
    view's eye as it is when recorded, into a framebuffer that earlier passes filled (its
    attachments kept, the depth tested read-only): deferred shading's forward pass after
    the lighting. ``pipeline``, ``descriptors`` and ``map_sets`` are the transparent draws'."""

    def record_draws(self, cmd: object) -> None:
        self.buffers.record_draws(
            cmd, self.pipeline.layout, self.map_sets, transparent=True, eye=self.view.eye()
        )


class IndirectScenePass(ScenePass):
    """A `ScenePass` whose draws are ``draw_count`` VkDrawIndexedIndirectCommands
    (`DRAW_COMMAND_DTYPE`) that an earlier pass wrote into ``indirect``, one per instance
    record at its own slot. An untextured scene's list is one indirect call; a textured
    scene's is one call per draw group, its maps bound first (the slots of a group are
    consecutive: `SceneBuffers` records instances in draw order). Transparent instances
    are never in the culled calls: the ``transparent`` draws, if given, follow them."""

    def __init__(self, *args: Any, indirect: Buffer, draw_count: int, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.indirect, self.draw_count = indirect, draw_count

    def uses(self) -> Sequence[Use]:
        return [*super().uses(), Use(self.indirect, "indirect")]

    def record_draws(self, cmd: object) -> None:
        b = self.buffers
        vk.vkCmdBindVertexBuffers(cmd, 0, 2, [b.vertices.buffer, b.instances.buffer], [0, 0])
        vk.vkCmdBindIndexBuffer(cmd, b.indices.buffer, 0, vk.VK_INDEX_TYPE_UINT32)
        stride = DRAW_COMMAND_DTYPE.itemsize
        if b.maps is None:
            vk.vkCmdDrawIndexedIndirect(cmd, self.indirect.buffer, 0, self.draw_count, stride)
        else:
            layout = self.pipeline.layout
            for d in b.draws:
                if d.transparent:
                    continue
                b.bind_maps(cmd, d, layout, self.map_sets)
                offset = d.first_instance * stride
                vk.vkCmdDrawIndexedIndirect(
                    cmd, self.indirect.buffer, offset, d.instance_count, stride
                )
        if self.transparent is not None:
            pipeline, descriptors, map_sets = self.transparent
            pipeline.bind(cmd, descriptors)
            eye = self.view.eye()
            b.record_draws(cmd, pipeline.layout, map_sets, transparent=True, eye=eye)
