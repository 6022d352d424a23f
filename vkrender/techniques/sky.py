"""The environment as the background: where a frame shows no surface, the camera sees the
scene's environment (`vkrender.scene.environment`) instead of the flat background colour.

`SkyPass` is a frame-graph pass after the technique's: one full-screen triangle
(glsl/sky.frag) over the technique's ``color`` and ``linear`` images, kept, and tested
LESS_OR_EQUAL against its depth, read-only: only the pixels still at the cleared depth
1.0 run, and show level 0 of the prefiltered cube (the environment) along their camera
ray, display-encoded as the technique encodes. Frames with transparent materials keep the
flat background: their transparent surfaces write no depth, so the sky would cover them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.formats import FormatInfo
from ..gpu.graph import Use
from ..gpu.memory import Image
from ..gpu.ownership import Owner
from ..gpu.passes import FullscreenPass
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState
from ..gpu_scene.environment import EnvironmentMaps
from ..gpu_scene.view import ViewBuffer
from .backdrop import backdrop_framebuffer
from .display import Display


class SkyPass(Owner):
    """Draws ``environment`` where ``targets`` (the technique's ``color``, ``linear`` and
    ``depth`` images, display format ``output``) show no surface, seen through ``view``.
    Multisampled targets (MSAA, before the resolve) have no ``color``: the sky is drawn
    into their ``linear`` radiance, at their sample count."""

    queue = "graphics"
    name = label = "sky"

    def __init__(
        self,
        device: Device,
        targets: Mapping[str, Image],
        output: FormatInfo,
        environment: EnvironmentMaps,
        view: ViewBuffer,
        display: Display | None = None,
    ) -> None:
        display = display or Display.of(output)
        self.framebuffer = backdrop_framebuffer(self, device, targets, output)
        self.render_pass = self.framebuffer.render_pass
        n = targets["linear"].samples
        self.pipeline = self.own(
            GraphicsPipeline(
                device,
                ["fullscreen.vert", "sky.frag"],
                self.render_pass.handle,
                GraphicsState(
                    cull_back=False,
                    depth_write=False,
                    depth_compare=vk.VK_COMPARE_OP_LESS_OR_EQUAL,
                    color_count=2,
                    samples=n,
                    spec={**display.spec(), **environment.features()},
                ),
            )
        )
        self.descriptors = self.own(DescriptorSet(self.pipeline.layout))
        self.descriptors.write_buffer("view", view.buffer)
        environment.bind(self.descriptors)
        self._pass = FullscreenPass(
            "sky",
            self.framebuffer,
            self.pipeline,
            self.descriptors,
            use_list=[
                Use(view.buffer, "uniform"),
                environment.resources()["ibl_specular"],
            ],
        )

    def uses(self) -> Sequence[Use]:
        return self._pass.uses()

    def record(self, cmd: object) -> None:
        self._pass.record(cmd)
