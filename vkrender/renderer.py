"""`Renderer`: the user-facing entry point that turns a scene and a camera into a `Frame`.

A render is prepared once (scene upload, command buffer recorded) and may be submitted any
number of times: `Renderer.prepare` returns a `PreparedFrame` for that, and
`Renderer.render` is prepare + run + read back for one-off use.
"""
from __future__ import annotations

import numpy as np

from .frame import Frame
from .gpu._vk import vk
from .gpu.commands import CommandBuffer, TimestampQueries
from .gpu.device import Device
from .gpu.formats import format_info
from .gpu.readback import Readback
from .passes.forward import ForwardPass, shading_mode
from .passes.scene_buffers import SceneBuffers
from .scene.camera import Camera
from .scene.scene import Scene

_TOP = vk.VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT
_BOTTOM = vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT


class PreparedFrame:
    """A scene uploaded and a frame's commands recorded once; ``run`` resubmits them."""

    def __init__(self, renderer: "Renderer", scene: Scene, camera: Camera, shading: str,
                 readback: bool) -> None:
        shading_mode(shading)
        self.renderer = renderer
        device = renderer.device
        self.readback_enabled = readback
        self.pass_ = renderer._forward_pass(scene.background, keep=readback)
        self.buffers = SceneBuffers(device, scene)
        self.buffers.set_camera(camera, renderer.width / renderer.height)
        self.descriptors = self.pass_.descriptors(shading, self.buffers)
        images = self.pass_.framebuffer.images
        self.readback = (Readback(device, [images["color"], images["linear"], images["depth"]])
                         if readback else None)
        self.timestamps = TimestampQueries(device, 3)
        self.commands = CommandBuffer(device)
        cmd = self.commands.begin()
        self.timestamps.reset(cmd)
        self.timestamps.write(cmd, 0, _TOP)
        self.pass_.record(cmd, shading, self.buffers, self.descriptors)
        self.timestamps.write(cmd, 1, _BOTTOM)
        if self.readback is not None:
            self.readback.record(cmd)
        self.timestamps.write(cmd, 2, _BOTTOM)
        self.commands.end()

    def set_camera(self, camera: Camera) -> None:
        """Move the camera without re-recording (the constants live in a mapped buffer)."""
        self.commands.wait()
        self.buffers.set_camera(camera, self.renderer.width / self.renderer.height)

    def run(self) -> None:
        """Submit the recorded frame and wait for it."""
        self.commands.run()

    def gpu_ms(self) -> dict[str, float]:
        t = self.timestamps.read_ms()
        out = {"forward": t[1] - t[0]}
        if self.readback is not None:
            out["readback"] = t[2] - t[1]
        return out

    def frame(self) -> Frame:
        """Copy the read-back images out of mapped memory into a Frame (one copy each)."""
        if self.readback is None:
            raise RuntimeError("this frame was prepared with readback=False")
        rb = self.readback
        color = rb.view("color")
        if color.shape[2] == 1:
            color = color[:, :, 0]
        return Frame(color=color.copy(), linear=rb.view("linear").copy(),
                     depth=rb.view("depth")[:, :, 0].copy(), gpu_ms=self.gpu_ms())

    def close(self) -> None:
        self.commands.close()
        self.timestamps.close()
        if self.readback is not None:
            self.readback.close()
        self.descriptors.close()
        self.buffers.close()


class Renderer:
    """Owns the Vulkan device and the passes for one output size and format.

    ``output_format`` is one of ``rgba8`` (default: sRGB encoded exactly in the shader),
    ``rgba8_srgb`` (encoded by the hardware), ``rgba16``, ``rgb565``, ``rgba16f``,
    ``rgba32f``. ``device`` selects the Vulkan device (see `vkrender.gpu.device`).
    """

    OUTPUT_FORMATS = ("rgba8", "rgba8_srgb", "rgba16", "rgb565", "rgba16f", "rgba32f")

    def __init__(self, width: int, height: int, output_format: str = "rgba8",
                 device: str | int | None = None, validation: bool | None = None) -> None:
        if not (isinstance(width, (int, np.integer)) and isinstance(height, (int, np.integer))
                and 0 < width <= 16384 and 0 < height <= 16384):
            raise ValueError(f"render size must be two integers in 1..16384, got "
                             f"{width!r}x{height!r}")
        if output_format not in self.OUTPUT_FORMATS:
            raise ValueError(f"unsupported output format {output_format!r}; choose one of "
                             f"{', '.join(self.OUTPUT_FORMATS)}")
        self.width, self.height = int(width), int(height)
        self.output = format_info(output_format)
        self.device = Device(device, validation)
        self._passes: dict[tuple, ForwardPass] = {}

    def _forward_pass(self, background: tuple[float, float, float], keep: bool) -> ForwardPass:
        key = (tuple(background), keep)
        if key not in self._passes:
            self._passes[key] = ForwardPass(self.device, self.width, self.height, self.output,
                                            background, keep)
        return self._passes[key]

    def prepare(self, scene: Scene, camera: Camera, shading: str = "phong",
                readback: bool = True) -> PreparedFrame:
        """Upload ``scene`` and record its frame once; the caller closes the result."""
        return PreparedFrame(self, scene, camera, shading, readback)

    def render(self, scene: Scene, camera: Camera, shading: str = "phong") -> Frame:
        """Render one frame: ``shading`` is ``"flat"``, ``"gouraud"`` or ``"phong"``."""
        prepared = self.prepare(scene, camera, shading)
        try:
            prepared.run()
            return prepared.frame()
        finally:
            prepared.close()

    def close(self) -> None:
        self.device.wait_idle()
        for p in reversed(list(self._passes.values())):
            p.close()
        self._passes.clear()
        self.device.close()

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
