"""GPU occlusion culling of the forward pass with the depth pyramid, in two phases (as
niagara does, after Haar & Aaltonen, "GPU-Driven Rendering Pipelines", SIGGRAPH 2015).

Each frame: the *early* pass draws the instances that were visible last frame (a list the
GPU wrote, carried from the previous submission); the depth pyramid of that depth is built
(`vkrender.techniques.depth_pyramid`); ``hiz_cull.comp`` tests every instance's bounding sphere
against it from the current view and writes the *late* list (visible now, not drawn early)
and next frame's early list (visible now); the late pass draws its list into the same
attachments (loaded, not cleared). An instance neither list draws lies behind depth the
early pass wrote, so a moving camera cannot make it pop: the image is the unculled one.
Both lists hold one indirect draw per instance (0 or 1 instance of its mesh, at its own
index, so shaders see the same gl_InstanceIndex), drawn in the scene's order.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Pass, Resource, Use, layout_of
from ..gpu.memory import Buffer
from ..gpu.ownership import Owner
from ..gpu.passes import ComputePass, FillPass, LeavePass
from ..gpu.pipelines import ComputePipeline, DescriptorSet
from ..gpu.renderpass import Framebuffer, RenderPass
from ..gpu_scene.prepared import PreparedScene
from ..gpu_scene.scene_buffers import INSTANCE_DTYPE, VERTEX_DTYPE
from .depth_pyramid import DepthPyramidPass
from .forward import ForwardBinding, ForwardPass
from .scene_pass import DRAW_COMMAND_DTYPE, IndirectScenePass

CULL_GROUP = 64  # hiz_cull.comp's local_size_x


def draw_commands(buffers: PreparedScene) -> np.ndarray:
    """One indexed draw per instance, in the scene's draw order, each of 0 instances."""
    out = np.zeros(buffers.instance_count, DRAW_COMMAND_DTYPE)
    for d in buffers.draws:
        rows = out[d.first_instance : d.first_instance + d.instance_count]
        rows["index_count"], rows["first_index"] = d.index_count, d.first_index
        rows["vertex_offset"] = d.vertex_offset
        rows["first_instance"] = np.arange(d.first_instance, d.first_instance + d.instance_count)
    return out


def instance_spheres(buffers: PreparedScene) -> np.ndarray:
    """(n, 4) float32 world-space bounding spheres (centre, radius) of the instances, from
    the uploaded buffers themselves: each mesh's vertices and each instance's matrix."""
    positions = buffers.vertices.view(VERTEX_DTYPE)["position"].astype(np.float64)
    indices = buffers.indices.view(np.uint32)
    models = buffers.instances.view(INSTANCE_DTYPE)["model"][: buffers.instance_count]
    out = np.zeros((buffers.instance_count, 4), np.float64)
    for d in buffers.draws:
        used = indices[d.first_index : d.first_index + d.index_count].astype(np.int64)
        p = positions[used + d.vertex_offset]
        centre = (p.min(axis=0) + p.max(axis=0)) / 2
        radius = np.linalg.norm(p - centre, axis=1).max()
        for i in range(d.first_instance, d.first_instance + d.instance_count):
            m = models[i].astype(np.float64).reshape(4, 4).T  # GLSL column-major
            out[i, :3] = m[:3, :3] @ centre + m[:3, 3]
            out[i, 3] = radius * np.linalg.norm(m[:3, :3], 2)
    out[:, 3] = out[:, 3] * (1 + 1e-5) + 1e-6  # float32 rounding stays outside
    return out.astype(np.float32)


class OcclusionCulling(Owner):
    """The two-phase culled passes of one forward binding; close after the frame."""

    def __init__(self, device: Device, forward: ForwardPass, binding: ForwardBinding) -> None:
        self.device = device
        buffers, view = binding.buffers, binding.view
        self.count = buffers.instance_count
        indirect = vk.VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT | vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        storage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        cmds = draw_commands(buffers)
        self.early = self.own(Buffer.from_array(device, cmds, indirect, name="early_draws"))
        self.late = self.own(Buffer.from_array(device, cmds, indirect, name="late_draws"))
        self.spheres = self.own(
            Buffer.from_array(device, instance_spheres(buffers), storage, name="spheres")
        )
        self.counts = self.own(
            Buffer(device, 16, storage | vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT, name="counts")
        )
        rp = forward.render_pass
        keep = [None if a is None else replace(a, load="keep") for a in rp.colors]
        depth = replace(rp.depth, load="keep") if rp.depth is not None else None
        self.load_pass = self.own(RenderPass(device, keep, depth))
        fb = forward.framebuffer
        self.load_fb = self.own(Framebuffer(self.load_pass, fb.width, fb.height, borrow=fb.images))
        self.hiz = self.own(DepthPyramidPass(device, fb.images["depth"]))
        self.pipeline = self.own(ComputePipeline(device, "hiz_cull.comp"))
        ds = self.descriptors = self.own(DescriptorSet(self.pipeline.layout))
        pyramid = self.hiz.max_image
        ds.write_image(
            "pyramid", pyramid.view, layout_of("sampled", pyramid), self.hiz.sampler.handle
        )
        ds.write_buffer("Bounds", self.spheres)
        ds.write_buffer("EarlyDraws", self.early)
        ds.write_buffer("LateDraws", self.late)
        ds.write_buffer("Counts", self.counts)
        ds.write_buffer("view", view.buffer)
        clears = forward.display.clears(buffers.scene.background)
        draw = (binding.pipeline, binding.descriptors, buffers, view)
        transparent = binding.transparent.draws() if binding.transparent is not None else None
        self._passes: list[Pass] = [
            IndirectScenePass(
                "forward_early",
                fb,
                *draw,
                clears,
                indirect=self.early,
                draw_count=self.count,
                map_sets=binding.map_sets,
            ),
            *self.hiz.passes(),
            FillPass("cull_reset", self.counts, label="cull"),
            ComputePass(
                "cull",
                self.pipeline,
                ds,
                [
                    Use(pyramid, "sampled"),
                    Use(self.spheres, "storage_read"),
                    Use(self.early, "storage"),
                    Use(self.late, "storage_write"),
                    Use(self.counts, "storage"),
                    Use(view.buffer, "uniform"),
                ],
                groups=(-(-self.count // CULL_GROUP), 1, 1),
            ),
            IndirectScenePass(
                "forward_late",
                self.load_fb,
                *draw,
                indirect=self.late,
                draw_count=self.count,
                map_sets=binding.map_sets,
                transparent=transparent,
            ),
            LeavePass("cull_counts", [Use(self.counts, "host_read")], label="forward_late"),
        ]

    def passes(self) -> list[Pass]:
        """Early draw, pyramid, cull, late draw: in place of the binding's one draw."""
        return list(self._passes)

    def inputs(self) -> list[Resource]:
        """What the host wrote: the bounding spheres."""
        return [self.spheres]

    def carried(self) -> list[Resource]:
        """What the previous submission wrote for this one: the draw lists."""
        return [self.early, self.late]

    def stats(self) -> dict[str, int]:
        """Instances the last run drew early, late, or culled, and in all."""
        early, late, culled = (int(v) for v in self.counts.view(np.uint32)[:3])
        return {
            "instances": self.count,
            "drawn": early + late,
            "culled": culled,
            "early": early,
            "late": late,
        }
