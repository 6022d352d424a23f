"""Water as the classic framebuffer technique, after the forward pass (formulas in
vkrender/scene/water.py):

1. ``reflection``: the scene from the camera reflected about the plane y = height, clipped
   below it (`ReflectionPass`, as a mirror's), into targets of its own;
2. ``water_refraction``: a copy of the frame's linear radiance, the scene without the
   surface (the surface pass writes the frame, so it cannot sample it);
3. ``water_surface``: the square drawn over the frame (depth tested against the forward
   depth, read-only, which it also samples for the path length under the surface): the
   Fresnel mix of the two.

With ``expose`` (a full readback) the reflection is also copied into an image of its own,
so the frame can hand both textures back (`Frame.water`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Pass, Resource, Use, layout_of
from ..gpu.memory import Image
from ..gpu.ownership import Owner
from ..gpu.passes import CopyImagePass, FullscreenPass
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState
from ..gpu.renderpass import Attachment
from ..gpu.samplers import Sampler
from ..gpu_scene.prepared import PreparedScene
from ..gpu_scene.view import ViewBuffer
from ..scene.camera import Camera
from ..scene.mirror import reflection_matrix
from ..scene.water import Water
from .forward import ForwardPass
from .mirror import CLIP_EPSILON, ReflectionPass, over_forward

LABEL = "water"
"""The timer's name of the water's passes together (`Frame.gpu_ms`)."""
READ_BACK = ("water_reflection", "water_refraction")
"""The images a full readback returns as ``Frame.water``."""


def water_constants(water: Water) -> dict[str, int | float]:
    """The specialisation constants of water.vert and water.frag."""
    out: dict[str, int | float] = {
        "WATER_HEIGHT": water.height,
        "WATER_SIZE": water.size,
        "WATER_CENTRE_X": water.centre[0],
        "WATER_CENTRE_Z": water.centre[1],
        "WATER_IOR": water.ior,
        "WATER_SCHLICK": int(water.fresnel == "schlick"),
    }
    for k, axis in enumerate("RGB"):
        out[f"WATER_SIGMA_{axis}"] = water.absorption[k]
        out[f"WATER_SCATTER_{axis}"] = water.scattering[k]
    return out


@dataclass
class _SurfacePass(FullscreenPass):
    """The surface's two triangles (six vertices from water.vert, no vertex buffer)."""

    def record(self, cmd: object) -> None:
        self.framebuffer.begin(cmd, self._clear_values)
        self.pipeline.bind(cmd, self.descriptors)
        vk.vkCmdDraw(cmd, 6, 1, 0, 0)
        vk.vkCmdEndRenderPass(cmd)


class WaterPasses(Owner):
    """The passes that put ``water`` into a forward frame (the module docstring)."""

    def __init__(
        self,
        device: Device,
        forward: ForwardPass,
        buffers: PreparedScene,
        view: ViewBuffer,
        water: Water,
        expose: bool,
    ) -> None:
        self.water, self.view = water, view
        w, h = view.width, view.height
        plane = (0.0, 1.0, 0.0, -water.height - CLIP_EPSILON)
        self.reflected_view = self.own(ViewBuffer(device, w, h))
        self.reflection = self.own(
            ReflectionPass(device, w, h, forward.output, forward.display, plane=plane)
        )
        self.reflected = self.own(self.reflection.bind(buffers, self.reflected_view, "phong"))
        self.reflected.draw.label = LABEL
        images = forward.framebuffer.images
        linear = images["linear"]
        usage = (
            vk.VK_IMAGE_USAGE_SAMPLED_BIT
            | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
            | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
        )
        self.refraction = self.own(Image(device, w, h, linear.format, usage, name=READ_BACK[1]))
        self.copies: list[Pass] = [
            CopyImagePass(READ_BACK[1], linear, self.refraction, label=LABEL)
        ]
        reflected = self.reflection.framebuffer.images["linear"]
        self.exposed: list[Image] = [self.refraction]
        if expose:
            shown = self.own(Image(device, w, h, linear.format, usage, name=READ_BACK[0]))
            self.copies.append(CopyImagePass(READ_BACK[0], reflected, shown, label=LABEL))
            self.exposed.insert(0, shown)
        self.sampler = self.own(Sampler(device, "nearest"))
        self.surface = self._surface(device, forward, reflected)

    def _surface(self, device: Device, forward: ForwardPass, reflected: Image) -> _SurfacePass:
        depth_image = forward.framebuffer.images["depth"]
        depth = Attachment("depth", depth_image.format, then="sample", load="keep", read_only=True)
        rp, fb = over_forward(self, device, forward, depth, depth_image)
        pipeline = self.own(
            GraphicsPipeline(
                device,
                ["water.vert", "water.frag"],
                rp.handle,
                GraphicsState(
                    cull_back=False,
                    depth_write=False,
                    color_count=2,
                    spec={**forward.display.spec(), **water_constants(self.water)},
                ),
            )
        )
        ds = self.own(DescriptorSet(pipeline.layout))
        sampled = {"reflection": reflected, "refraction": self.refraction}
        sampled["scene_depth"] = depth_image
        for name, image in sampled.items():
            ds.write_image(name, image.view, layout_of("sampled", image), self.sampler.handle)
        ds.write_buffer("view", self.view.buffer)
        uses = [Use(image, "sampled") for image in sampled.values()]
        uses.append(Use(self.view.buffer, "uniform"))
        return _SurfacePass("water_surface", fb, pipeline, ds, uses, label=LABEL)

    def set_camera(self, camera: Camera) -> None:
        """The reflected view of ``camera`` about the water's plane."""
        w, h = self.view.width, self.view.height
        r = reflection_matrix(np.array([0.0, 1.0, 0.0]), -self.water.height)
        eye = (r @ np.append(np.asarray(camera.eye, dtype=np.float64), 1.0))[:3]
        self.reflected_view.set_matrices(
            camera.view() @ r, camera.projection(w / h), eye, camera.near, camera.far
        )

    def passes(self) -> Sequence[Pass]:
        return [*self.reflected.passes(), *self.copies, self.surface]

    def inputs(self) -> list[Resource]:
        return [self.reflected_view.buffer]
