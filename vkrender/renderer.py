"""`Renderer`: the user-facing entry point that turns a scene and a camera into a `Frame`.

A render is prepared once (scene upload, command buffer recorded) and may be submitted any
number of times: `Renderer.prepare` returns a `PreparedFrame` for that, and
`Renderer.render` is prepare + run + read back for one-off use. A prepared frame is a list of
frame-graph passes (the technique's, then the readback's) recorded with the barriers the
graph derives (`vkrender.gpu.graph`).

Two techniques: ``"forward"`` (one pass, shading ``flat``/``gouraud``/``phong``) and
``"deferred"`` (G-buffer + compute lighting, per-pixel shading, light culling
``tiled``/``none``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from . import limits
from .errors import ClosedError, InputTypeError, VkRenderError
from .frame import Frame
from .gbuffer_views import decode_gbuffer
from .gpu.commands import CommandBuffer
from .gpu.device import Device
from .gpu.formats import format_info
from .gpu.graph import FrameGraph, Pass, PassTimer, Resource
from .gpu.memory import Image
from .gpu.readback import Readback
from .passes.deferred import DeferredPass, culling_mode
from .passes.forward import ForwardPass, shading_mode
from .passes.scene_buffers import SceneBuffers
from .passes.view import ViewBuffer
from .scene.camera import Camera
from .scene.scene import Scene

TECHNIQUES = ("forward", "deferred")
Technique = ForwardPass | DeferredPass


def _check_inputs(scene: object, camera: object) -> None:
    """InputTypeError unless ``scene`` is a Scene and ``camera`` a Camera."""
    for what, value, cls in (("scene", scene, Scene), ("camera", camera, Camera)):
        if not isinstance(value, cls):
            raise InputTypeError(
                f"{what} must be a vkrender {cls.__name__}, got {type(value).__name__}"
            )


class PreparedFrame:
    """A scene uploaded and a frame's commands recorded once; ``run`` resubmits them."""

    def __init__(
        self,
        renderer: Renderer,
        scene: Scene,
        camera: Camera,
        technique: str,
        shading: str,
        culling: str,
        readback: bool | str,
        bake_lights: bool = True,
        before: Sequence[Pass] = (),
        after: Sequence[Pass] = (),
        inputs: Sequence[Resource] = (),
    ) -> None:
        renderer._check_open()
        Renderer._check_technique(technique)
        _check_inputs(scene, camera)
        shading_mode(shading)
        culling_mode(culling)
        if technique == "deferred" and shading != "phong":
            raise ValueError(
                f"deferred shading lights every pixel; shading={shading!r} "
                "exists only with technique='forward'"
            )
        self.renderer = renderer
        self.technique = technique
        device = renderer.device
        if readback not in (True, False, "color"):
            raise ValueError(f"readback must be True, False or 'color', got {readback!r}")
        full = readback is True  # linear radiance, depth and G-buffer too
        self._closed = False
        self._ran = False
        self.pass_ = renderer._pass(technique)
        try:
            self.buffers = SceneBuffers(device, scene, bake_lights)
            self.view = ViewBuffer(device, renderer.width, renderer.height)
            self.binding = (
                self.pass_.bind(self.buffers, self.view, shading)
                if isinstance(self.pass_, ForwardPass)
                else self.pass_.bind(self.buffers, self.view, culling, extras=full)
            )
            self.commands = CommandBuffer(device)
            self.set_camera(camera)
            outputs = self.pass_.outputs() if full else self.pass_.outputs()[:1]
            self.readback = Readback(device, outputs) if readback else None
            self.timer = PassTimer(device)
            passes: list[Pass] = [*before, *self.binding.passes(), *after]
            if self.readback is not None:
                passes += self.readback.passes()
            self.graph = FrameGraph(
                device, passes, inputs=[*self.binding.inputs(), *inputs], timer=self.timer
            )
            self.graph.record(self.commands.begin())
            self.commands.end()
        except BaseException:
            self.close()  # what was made so far, nothing leaks
            raise
        renderer._prepared[id(self)] = self

    def _check_open(self) -> None:
        if self._closed or self.renderer.device.closed:
            raise ClosedError(
                "this prepared frame is closed (or its Renderer is); prepare the scene again"
            )

    def _check_ran(self, what: str) -> None:
        self._check_open()
        if not self._ran:
            raise VkRenderError(f"{what} reads the results of a run: call run() first")

    def set_camera(self, camera: Camera) -> None:
        """Move the camera without re-recording (the constants live in mapped buffers)."""
        self._check_open()
        self.commands.wait()
        self.view.set_camera(camera)

    def run(self) -> None:
        """Submit the recorded frame and wait for it."""
        self._check_open()
        self.commands.run()
        self._ran = True

    def gpu_ms(self) -> dict[str, float]:
        """GPU time of each pass of the last run, from timestamp queries."""
        self._check_ran("gpu_ms()")
        return self.timer.read_ms()

    def frame(self, into: Frame | None = None) -> Frame:
        """The read-back images as a Frame: one copy out of mapped memory per image.

        With ``into`` (a Frame from an earlier call) the bytes are copied into its arrays,
        so a loop of frames allocates nothing.
        """
        self._check_ran("frame()")
        if self.readback is None:
            raise RuntimeError("this frame was prepared with readback=False")
        rb = self.readback
        views = {"color": rb.view("color")}
        if views["color"].shape[2] == 1:
            views["color"] = views["color"][:, :, 0]
        if len(rb.images) > 1:  # readback=True: linear radiance and depth too
            views["linear"], views["depth"] = rb.view("linear"), rb.view("depth")[:, :, 0]
        if into is None:
            into = Frame(**{name: view.copy() for name, view in views.items()})
        else:
            for name, view in views.items():
                np.copyto(getattr(into, name), view)
        if self.technique == "deferred" and len(rb.images) > 1:
            raw = {n: rb.view(n) for n in ("albedo", "normal", "instance", "light_count")}
            assert into.depth is not None  # read back with the G-buffer above
            into.gbuffer = dict(decode_gbuffer(raw), depth=into.depth)
        into.gpu_ms = self.gpu_ms()
        return into

    def close(self) -> None:
        """Free the frame's commands and buffers (reverse order of creation). Safe to call
        again, and after `Renderer.close`, which closes its prepared frames first."""
        if self._closed:
            return
        self._closed = True
        self.renderer._prepared.pop(id(self), None)
        for name in ("commands", "timer", "readback", "binding", "view", "buffers"):
            part = getattr(self, name, None)
            if part is not None:
                part.close()

    def __enter__(self) -> PreparedFrame:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Renderer:
    """Owns the Vulkan device and the passes for one output size and format.

    ``output_format`` is one of ``rgba8`` (default: sRGB encoded exactly in the shader),
    ``rgba8_srgb`` (encoded by the hardware), ``rgba16``, ``rgb565``, ``rgba16f``,
    ``rgba32f``. ``device`` selects the Vulkan device (see `vkrender.gpu.device`).
    A size beyond the device's image limits, or whose images and readback would not fit
    its heap or the host, is refused with `LimitError` before anything is allocated
    (`vkrender.limits`); after `close` every method raises `ClosedError`.
    """

    OUTPUT_FORMATS = ("rgba8", "rgba8_srgb", "rgba16", "rgb565", "rgba16f", "rgba32f")

    def __init__(
        self,
        width: int,
        height: int,
        output_format: str = "rgba8",
        device: str | int | None = None,
        validation: bool | None = None,
    ) -> None:
        if not (
            isinstance(width, (int, np.integer))
            and isinstance(height, (int, np.integer))
            and 0 < width <= 16384
            and 0 < height <= 16384
        ):
            raise ValueError(
                f"render size must be two integers in 1..16384, got {width!r}x{height!r}"
            )
        if output_format not in self.OUTPUT_FORMATS:
            raise ValueError(
                f"unsupported output format {output_format!r}; choose one of "
                f"{', '.join(self.OUTPUT_FORMATS)}"
            )
        self.width, self.height = int(width), int(height)
        self.output = format_info(output_format)
        self._closed = False
        self._passes: dict[str, Technique] = {}
        self._prepared: dict[int, PreparedFrame] = {}  # open prepared frames, oldest first
        self.device = Device(device, validation)
        try:
            limits.check_size(self.device, self.width, self.height)
            limits.check_memory(self.device, self.width, self.height, self.output, "forward")
        except BaseException:
            self.device.close()
            raise

    def _check_open(self) -> None:
        if self._closed or self.device.closed:
            raise ClosedError("this Renderer is closed; create a new one")

    def _pass(self, technique: str) -> Technique:
        """The technique's pass at this size and format, made on first use and kept (its
        framebuffer does not depend on the scene: each frame clears to its background)."""
        self._check_open()
        if technique not in self._passes:
            held = sum(
                limits.attachment_bytes(self.width, self.height, self.output, name)
                for name in self._passes
            )
            limits.check_memory(self.device, self.width, self.height, self.output, technique, held)
            cls = ForwardPass if technique == "forward" else DeferredPass
            self._passes[technique] = cls(self.device, self.width, self.height, self.output)
        return self._passes[technique]

    def targets(self, technique: str = "forward") -> dict[str, Image]:
        """The images a technique renders into, by name (``color``, ``linear``, ``depth``;
        deferred also ``albedo``, ``normal``, ``instance``, ``light_count``): what a pass
        given to `prepare` as ``after`` may read. They belong to the renderer."""
        self._check_open()
        self._check_technique(technique)
        return {image.name: image for image in self._pass(technique).outputs()}

    @staticmethod
    def _check_technique(technique: str) -> None:
        if technique not in TECHNIQUES:
            raise ValueError(
                f"unknown technique {technique!r}; choose one of {', '.join(TECHNIQUES)}"
            )

    def prepare(
        self,
        scene: Scene,
        camera: Camera,
        shading: str = "phong",
        technique: str = "forward",
        culling: str = "tiled",
        readback: bool | str = True,
        bake_lights: bool = True,
        before: Sequence[Pass] = (),
        after: Sequence[Pass] = (),
        inputs: Sequence[Resource] = (),
    ) -> PreparedFrame:
        """Upload ``scene`` and record its frame once; the caller closes the result.

        ``readback``: True copies every output (colour, linear, depth, G-buffer) to the
        host each run, ``"color"`` only the display colour, False nothing.
        ``bake_lights``: compile the scene's lights (up to 32) into the pipelines as
        specialisation constants: much faster shading on lavapipe, one pipeline compile
        (~0.1–0.3 s) per distinct light set; False reads them from the light buffer.
        ``before`` / ``after``: frame-graph passes (`vkrender.gpu.graph.Pass`) recorded
        before and after the technique's (a shadow map, a depth pyramid over
        ``targets(technique)["depth"]``), ahead of the readback; ``inputs``: what the host
        wrote for them. The graph derives their barriers like the technique's; they stay
        the caller's to close, after the prepared frame.
        """
        return PreparedFrame(
            self,
            scene,
            camera,
            technique,
            shading,
            culling,
            readback,
            bake_lights,
            before,
            after,
            inputs,
        )

    def render(
        self,
        scene: Scene,
        camera: Camera,
        shading: str = "phong",
        technique: str = "forward",
        culling: str = "tiled",
        bake_lights: bool = True,
    ) -> Frame:
        """Render one frame.

        ``shading``: ``"flat"``, ``"gouraud"`` or ``"phong"`` (forward only; deferred is
        per-pixel). ``technique``: ``"forward"`` or ``"deferred"``. ``culling`` (deferred):
        ``"tiled"`` or ``"none"``. ``bake_lights``: see `prepare`.
        """
        self._check_open()
        _check_inputs(scene, camera)
        prepared = self.prepare(scene, camera, shading, technique, culling, bake_lights=bake_lights)
        try:
            prepared.run()
            return prepared.frame()
        finally:
            prepared.close()

    def close(self) -> None:
        """Close open prepared frames, the passes, then the device. Safe to call again;
        any other call after it raises ClosedError."""
        if self._closed:
            return
        self._closed = True
        if self.device.closed:  # closed under us: its objects went with it
            for prepared in list(self._prepared.values()):
                prepared._closed = True
            self._prepared.clear()
            self._passes.clear()
            return
        self.device.wait_idle()
        for prepared in reversed(list(self._prepared.values())):
            prepared.close()
        for p in reversed(list(self._passes.values())):
            p.close()
        self._passes.clear()
        self.device.close()

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
