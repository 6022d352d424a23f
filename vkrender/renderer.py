"""`Renderer`: the user-facing entry point that turns a scene and a camera into a `Frame`.

A render is prepared once (scene upload, command buffer recorded) and may be submitted any
number of times: `Renderer.prepare` returns a `PreparedFrame` for that, and
`Renderer.render` is prepare + run + read back for one-off use. A prepared frame is a list of
frame-graph passes (the technique's, then the readback's) recorded with the barriers the
graph derives (`vkrender.gpu.graph`).

Two techniques: ``"forward"`` (one pass, shading ``flat``/``gouraud``/``phong``) and
``"deferred"`` (G-buffer + a full-screen lighting pass, or with ranged lights a compute pass
that culls them per tile: light culling ``tiled``/``none``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal, TypeVar, overload

import numpy as np

from . import limits
from .errors import ClosedError, InputTypeError, VkRenderError
from .frame import Frame
from .gbuffer_views import MATERIAL_TARGETS, decode_gbuffer
from .gpu.commands import CommandBuffer
from .gpu.device import Device
from .gpu.formats import format_info
from .gpu.graph import FrameGraph, Pass, PassTimer, Resource
from .gpu.memory import Image
from .gpu.readback import Readback
from .passes.cubemap import CubemapPass, cube_method
from .passes.deferred import DeferredBinding, DeferredPass, culling_mode
from .passes.display import Display
from .passes.forward import ForwardBinding, ForwardPass, shading_mode
from .passes.hiz_pass import DEFAULT_METHOD, DepthPyramidPass, PyramidReadback
from .passes.msaa import check_samples, check_technique
from .passes.occlusion import OcclusionCulling
from .passes.path_tracing import PathOptions, PreparedPath
from .passes.scene_buffers import SceneBuffers
from .passes.sky import SkyPass
from .passes.view import ViewBuffer
from .scene.camera import Camera
from .scene.scene import Scene

TECHNIQUES = ("forward", "deferred", "path")
Technique = ForwardPass | DeferredPass


def _check_inputs(scene: object, camera: object) -> None:
    """InputTypeError unless ``scene`` is a Scene and ``camera`` a Camera."""
    for what, value, cls in (("scene", scene, Scene), ("camera", camera, Camera)):
        if not isinstance(value, cls):
            raise InputTypeError(
                f"{what} must be a vkrender {cls.__name__}, got {type(value).__name__}"
            )


def _check_perspective(camera: Camera) -> None:
    """ValueError for an orthographic camera where tiled light culling will run: its tile
    frusta are built for a perspective projection (they would cull lights wrongly)."""
    if camera.ortho_height is not None:
        raise ValueError(
            "an orthographic camera needs culling='none' for deferred shading of ranged "
            "lights (tiled light culling builds perspective tile frusta)"
        )


_P = TypeVar("_P", bound="_Prepared")


class _Prepared:
    """What prepared frames share: closing their parts newest first, once, and leaving the
    renderer's list of open ones; a ``with`` block."""

    _PARTS: tuple[str, ...] = ()  # attribute names, in the order close() frees them
    renderer: Renderer
    _closed: bool

    def close(self) -> None:
        """Free the frame's commands and buffers (reverse order of creation). Safe to call
        again, and after `Renderer.close`, which closes its prepared frames first."""
        if self._closed:
            return
        self._closed = True
        self.renderer._prepared.pop(id(self), None)
        for name in self._PARTS:
            part = getattr(self, name, None)
            if part is not None:
                part.close()

    def __enter__(self: _P) -> _P:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class PreparedFrame(_Prepared):
    """A scene uploaded and a frame's commands recorded once; ``run`` resubmits them."""

    _PARTS = (
        "commands",
        "timer",
        "sky",
        "hiz_readback",
        "hiz",
        "readback",
        "culling",
        "binding",
        "view",
        "buffers",
    )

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
        depth_pyramid: bool | str = False,
        occlusion_culling: bool = False,
    ) -> None:
        renderer._check_open()
        Renderer._check_technique(technique)
        if occlusion_culling and technique != "forward":
            raise ValueError(
                f"occlusion_culling draws the forward pass in two phases; technique "
                f"{technique!r} has no culled variant (use technique='forward')"
            )
        check_technique(technique, renderer.msaa)
        if occlusion_culling and renderer.msaa > 1:
            raise ValueError(
                f"occlusion_culling draws a single-sample forward pass; this Renderer has "
                f"msaa={renderer.msaa} (use a Renderer with msaa=1)"
            )
        _check_inputs(scene, camera)
        shading_mode(shading)
        culling_mode(culling)
        if technique == "deferred" and shading != "phong":
            raise ValueError(
                f"deferred shading lights every pixel; shading={shading!r} "
                "exists only with technique='forward'"
            )
        if technique == "deferred" and culling == "tiled":
            if any(getattr(light, "range", None) for light in scene.lights):
                _check_perspective(camera)
        self.renderer = renderer
        self.technique = technique
        device = renderer.device
        if readback not in (True, False, "color"):
            raise ValueError(f"readback must be True, False or 'color', got {readback!r}")
        full = readback is True  # linear radiance, depth and G-buffer too
        self._closed = False
        self.hiz: DepthPyramidPass | None = None
        self.culling: OcclusionCulling | None = None
        self.hiz_readback: PyramidReadback | None = None
        self.sky: SkyPass | None = None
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
            if full and isinstance(self.binding, DeferredBinding):
                outputs += self.binding.material_outputs()
            self.readback = Readback(device, outputs) if readback else None
            self.timer = PassTimer(device)
            carried: list[Resource] = []
            if occlusion_culling:
                assert isinstance(self.pass_, ForwardPass) and isinstance(
                    self.binding, ForwardBinding
                )
                self.culling = OcclusionCulling(device, self.pass_, self.binding)
                inputs = [*inputs, *self.culling.inputs()]
                carried = self.culling.carried()
            environment = scene.environment
            if environment is not None and environment.background and not self.buffers.transparent:
                self.sky = SkyPass(
                    device,
                    self.pass_.backdrop_targets(),
                    renderer.output,
                    self.buffers.environment,
                    self.view,
                    renderer.display,
                )
            backdrop = [self.sky] if self.sky is not None else []
            technique_passes = (
                [*self.culling.passes(), *backdrop]
                if self.culling is not None
                else self.binding.passes(backdrop)
            )
            shadows = self.buffers.shadows.passes()
            passes: list[Pass] = [*before, *shadows, *technique_passes]
            if depth_pyramid is not False:
                passes += self._depth_pyramid(depth_pyramid, readback is True)
            passes += after
            if self.readback is not None:
                passes += self.readback.passes()
            self.graph = FrameGraph(
                device,
                passes,
                inputs=[*self.binding.inputs(), *inputs],
                timer=self.timer,
                carried=carried,
            )
            self.graph.record(self.commands.begin())
            self.commands.end()
        except BaseException:
            self.close()  # what was made so far, nothing leaks
            raise
        renderer._prepared[id(self)] = self

    def _depth_pyramid(self, method: bool | str, read: bool) -> list[Pass]:
        """The passes building the depth pyramid of the technique's depth (and reading it
        back with a full readback), after the technique's in the same frame."""
        depth = self.renderer.targets(self.technique)["depth"]
        self.hiz = DepthPyramidPass(
            self.renderer.device, depth, DEFAULT_METHOD if method is True else str(method)
        )
        passes = self.hiz.passes()
        if read:
            self.hiz_readback = PyramidReadback(
                self.renderer.device, self.hiz.image, self.hiz.shapes
            )
            passes += self.hiz_readback.passes()
        return passes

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
        if getattr(self.binding, "cull", False):
            _check_perspective(camera)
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
            names = ("albedo", "normal", "instance", "light_count", *MATERIAL_TARGETS)
            raw = {n: rb.view(n) for n in names if rb.has(n)}
            assert into.depth is not None  # read back with the G-buffer above
            into.gbuffer = dict(decode_gbuffer(raw), depth=into.depth)
        if self.hiz_readback is not None:
            into.depth_pyramid = self.hiz_readback.pyramid()
        if self.culling is not None:
            into.culling = self.culling.stats()
        into.gpu_ms = self.gpu_ms()
        return into


class PreparedCubemap(_Prepared):
    """A scene uploaded and a cube map's frame (six faces from one point) recorded once."""

    _PARTS = ("commands", "timer", "readback", "binding", "buffers")

    def __init__(
        self,
        renderer: Renderer,
        scene: Scene,
        position: Sequence[float] | np.ndarray,
        size: int,
        method: str,
        near: float,
        far: float,
        bake_lights: bool,
    ) -> None:
        self.renderer = renderer
        device = renderer.device
        self._closed = False
        try:
            self.pass_ = renderer._cube_pass(size, method)
            self.buffers = SceneBuffers(device, scene, bake_lights)
            self.binding = self.pass_.bind(self.buffers, position, near, far)
            self.readback = Readback(device, self.pass_.outputs()[:2])
            self.timer = PassTimer(device)
            self.commands = CommandBuffer(device)
            passes = [
                *self.buffers.shadows.passes(),
                *self.binding.passes(),
                *self.readback.passes(),
            ]
            self.graph = FrameGraph(device, passes, inputs=self.binding.inputs(), timer=self.timer)
            self.graph.record(self.commands.begin())
            self.commands.end()
        except BaseException:
            self.close()
            raise
        renderer._prepared[id(self)] = self

    def run(self) -> None:
        """Submit the recorded cube map frame and wait for it."""
        if self._closed or self.renderer.device.closed:
            raise ClosedError(
                "this prepared cube map is closed (or its Renderer is); prepare it again"
            )
        self.commands.run()

    def faces(self) -> np.ndarray:
        """(6, size, size, 4): the display colour of the faces +X, −X, +Y, −Y, +Z, −Z."""
        return self.readback.view("color").copy()

    def linear(self) -> np.ndarray:
        """(6, size, size, 4) float32: the faces' linear radiance."""
        return self.readback.view("linear").copy()

    def gpu_ms(self) -> dict[str, float]:
        return self.timer.read_ms()


class Renderer:
    """Owns the Vulkan device and the passes for one output size and format.

    ``output_format`` is one of ``rgba8`` (default: sRGB encoded exactly in the shader),
    ``rgba8_srgb`` (encoded by the hardware), ``rgba16``, ``rgb565``, ``rgba16f``,
    ``rgba32f``. ``tonemap`` (``clamp``, the default, ``reinhard`` or ``aces``) and
    ``exposure`` (EV: radiance × 2^EV) map radiance to the display colour
    (`vkrender.tonemap`); the frame's ``linear`` image keeps the radiance as shaded. Cube
    maps keep the default clamp. ``msaa``: samples per pixel of the forward technique
    (1, the default, or a count the device offers: `vkrender.passes.msaa`), resolved in
    linear space before the display encode; deferred frames and cube maps are not
    multisampled (a deferred frame with ``msaa`` > 1 is refused). ``device`` selects the
    Vulkan device (see `vkrender.gpu.device`).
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
        tonemap: str = "clamp",
        exposure: float = 0.0,
        msaa: int = 1,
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
        self.display = Display.of(self.output, tonemap, exposure)
        self._closed = False
        self._passes: dict[str, Technique] = {}
        self._cube_passes: dict[tuple[int, str], CubemapPass] = {}
        # open prepared frames and cube maps, oldest first
        self._prepared: dict[int, PreparedFrame | PreparedCubemap | PreparedPath] = {}
        self.device = Device(device, validation)
        try:
            self.msaa = check_samples(self.device, msaa)
            limits.check_size(self.device, self.width, self.height)
            limits.check_memory(
                self.device, self.width, self.height, self.output, "forward", samples=self.msaa
            )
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
            held = self._held_bytes()
            limits.check_memory(
                self.device,
                self.width,
                self.height,
                self.output,
                technique,
                held,
                samples=self.msaa,
            )
            if technique == "forward":
                self._passes[technique] = ForwardPass(
                    self.device, self.width, self.height, self.output, self.display, self.msaa
                )
            else:
                self._passes[technique] = DeferredPass(
                    self.device, self.width, self.height, self.output, self.display
                )
        return self._passes[technique]

    def _held_bytes(self) -> int:
        """Device memory of the passes made so far (technique passes and cube maps)."""
        techniques = sum(
            limits.attachment_bytes(self.width, self.height, self.output, name, self.msaa)
            for name in self._passes
        )
        cubes = sum(
            limits.attachment_bytes(s, 6 * s, self.output, "forward") for s, _ in self._cube_passes
        )
        return techniques + cubes

    def _cube_pass(self, size: int, method: str) -> CubemapPass:
        """The cube map pass of one face size and method, made on first use and kept."""
        self._check_open()
        cube_method(method)
        if not (isinstance(size, (int, np.integer)) and 0 < size <= 8192):
            raise ValueError(f"cube map face size must be an integer in 1..8192, got {size!r}")
        key = (int(size), method)
        if key not in self._cube_passes:
            # Six layers of forward's colour, linear and depth images, checked as one forward
            # render six faces tall (its estimate also counts a depth readback: conservative).
            limits.check_size(self.device, int(size), int(size))
            held = self._held_bytes()
            what = f"cube map of 6 faces of {size}x{size} {self.output.name}"
            limits.check_memory(
                self.device, int(size), 6 * int(size), self.output, "forward", held, what
            )
            self._cube_passes[key] = CubemapPass(self.device, int(size), self.output, method)
        return self._cube_passes[key]

    def targets(self, technique: str = "forward") -> dict[str, Image]:
        """The images a technique renders into, by name (``color``, ``linear``, ``depth``;
        deferred also ``albedo``, ``normal``, ``instance``, ``light_count``): what a pass
        given to `prepare` as ``after`` may read. They belong to the renderer."""
        self._check_open()
        self._check_technique(technique)
        if technique == "path":
            raise ValueError("technique 'path' accumulates in a buffer: it has no target images")
        return {image.name: image for image in self._pass(technique).outputs()}

    @staticmethod
    def _check_technique(technique: str) -> None:
        if technique not in TECHNIQUES:
            raise ValueError(
                f"unknown technique {technique!r}; choose one of {', '.join(TECHNIQUES)}"
            )

    @overload
    def prepare(  # type: ignore[overload-overlap]
        self,
        scene: Scene,
        camera: Camera,
        shading: str = ...,
        *,
        technique: Literal["path"],
        samples: int = ...,
        bounces: int = ...,
        seed: int = ...,
    ) -> PreparedPath: ...

    @overload
    def prepare(
        self,
        scene: Scene,
        camera: Camera,
        shading: str = ...,
        technique: str = ...,
        culling: str = ...,
        readback: bool | str = ...,
        bake_lights: bool = ...,
        before: Sequence[Pass] = ...,
        after: Sequence[Pass] = ...,
        inputs: Sequence[Resource] = ...,
        depth_pyramid: bool | str = ...,
        occlusion_culling: bool = ...,
        samples: int = ...,
        bounces: int = ...,
        seed: int = ...,
    ) -> PreparedFrame: ...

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
        depth_pyramid: bool | str = False,
        occlusion_culling: bool = False,
        samples: int = 16,
        bounces: int = 8,
        seed: int = 0,
    ) -> PreparedFrame | PreparedPath:
        """Upload ``scene`` and record its frame once; the caller closes the result.

        ``technique="path"`` path-traces the scene (`vkrender.passes.path_tracing`):
        each run adds ``samples`` samples a pixel with paths of up to ``bounces``
        bounces (1: direct light only) from random streams keyed by ``seed``.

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
        ``depth_pyramid``: build the hierarchical depth buffer of the frame's depth on the
        GPU after the technique's passes (before ``after``), by method ``"levels"`` or
        ``"single"`` (True: the default, `vkrender.passes.hiz_pass`); with a full
        readback, `Frame.depth_pyramid` holds its levels.
        ``occlusion_culling`` (forward): draw in two phases, culling the instances hidden
        behind what last frame's visible ones draw (`vkrender.passes.occlusion`); the
        image is the unculled one, `Frame.culling` counts drawn and culled instances.
        """
        if technique == "path":
            self._check_open()
            _check_inputs(scene, camera)
            return PreparedPath(self, scene, camera, PathOptions(samples, bounces, seed))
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
            depth_pyramid,
            occlusion_culling,
        )

    def render(
        self,
        scene: Scene,
        camera: Camera,
        shading: str = "phong",
        technique: str = "forward",
        culling: str = "tiled",
        bake_lights: bool = True,
        depth_pyramid: bool | str = False,
        samples: int = 16,
        bounces: int = 8,
        seed: int = 0,
    ) -> Frame:
        """Render one frame.

        ``shading``: ``"flat"``, ``"gouraud"`` or ``"phong"`` (forward only; deferred is
        per-pixel). ``technique``: ``"forward"``, ``"deferred"`` or ``"path"`` (``samples``,
        ``bounces``, ``seed``: see `prepare`). ``culling`` (deferred):
        ``"tiled"`` or ``"none"``. ``bake_lights``, ``depth_pyramid``: see `prepare`.
        """
        self._check_open()
        _check_inputs(scene, camera)
        prepared: PreparedFrame | PreparedPath = self.prepare(
            scene,
            camera,
            shading,
            technique,
            culling,
            bake_lights=bake_lights,
            depth_pyramid=depth_pyramid,
            samples=samples,
            bounces=bounces,
            seed=seed,
        )
        try:
            prepared.run()
            return prepared.frame()
        finally:
            prepared.close()

    def prepare_cubemap(
        self,
        scene: Scene,
        position: Sequence[float] | np.ndarray,
        size: int = 256,
        method: str = "vertex",
        near: float = 0.05,
        far: float = 100.0,
        bake_lights: bool = True,
    ) -> PreparedCubemap:
        """Upload ``scene`` and record the six faces of a cube map seen from ``position``
        (Phong shading, the renderer's output format); the caller closes the result.
        ``method``: ``"vertex"`` (default), ``"geometry"``, ``"multiview"`` or ``"six_passes"``
        (`vkrender.passes.cubemap`)."""
        return PreparedCubemap(self, scene, position, size, method, near, far, bake_lights)

    def render_cubemap(
        self,
        scene: Scene,
        position: Sequence[float] | np.ndarray,
        size: int = 256,
        method: str = "vertex",
        near: float = 0.05,
        far: float = 100.0,
        bake_lights: bool = True,
    ) -> np.ndarray:
        """(6, size, size, 4): the display colour of the cube map's faces +X, −X, +Y, −Y,
        +Z, −Z seen from ``position``, in Vulkan's face convention
        (`vkrender.scene.cubemap`); see `prepare_cubemap`."""
        with self.prepare_cubemap(scene, position, size, method, near, far, bake_lights) as p:
            p.run()
            return p.faces()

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
            self._cube_passes.clear()
            return
        self.device.wait_idle()
        for prepared in reversed(list(self._prepared.values())):
            prepared.close()
        for p in reversed(list(self._passes.values())):
            p.close()
        self._passes.clear()
        for c in reversed(list(self._cube_passes.values())):
            c.close()
        self._cube_passes.clear()
        self.device.close()

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
