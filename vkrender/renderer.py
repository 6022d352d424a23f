"""`Renderer`: the user-facing entry point that turns a scene and a camera into a `Frame`.

A render is prepared once (scene upload, command buffer recorded) and may be submitted any
number of times: `Renderer.prepare` returns a `PreparedFrame` for that, and
`Renderer.render` is prepare + run + read back for one-off use. A prepared frame is a list of
frame-graph passes (the technique's, then the readback's) recorded with the barriers the
graph derives (`vkrender.gpu.graph`).

Three techniques: ``"forward"`` (one pass, shading ``flat``/``gouraud``/``phong``),
``"deferred"`` (G-buffer + a full-screen lighting pass, or with ranged lights a compute pass
that culls them per tile: light culling ``tiled``/``none``) and ``"path"`` (Monte Carlo path
tracing in a compute shader, refined by each run: `vkrender.prepared.PreparedPath`).
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from typing import Any, Literal, overload

import numpy as np

from . import lifetime, limits
from .ao import AO, check_options
from .errors import ClosedError
from .frame import Frame
from .gpu.device import Device
from .gpu.formats import format_info
from .gpu.graph import Pass, Resource
from .gpu.memory import Image
from .gpu.ownership import Owner
from .options import (
    BACKGROUNDS,
    OUTPUT_FORMATS,
    Background,
    CubeMethod,
    OutputFormat,
    RenderOptions,
    SampleCount,
    Technique,
    Tonemap,
    check_choice,
)
from .options import TECHNIQUES as OPTION_TECHNIQUES
from .prepared import PreparedCubemap, PreparedFrame, PreparedPath, check_frame, check_inputs
from .scene.camera import Camera
from .scene.scene import Scene
from .techniques.ambient_occlusion import AmbientOcclusionPass
from .techniques.cubemap import CubemapPass, cube_method
from .techniques.deferred import DeferredPass
from .techniques.display import Display
from .techniques.forward import ForwardPass
from .techniques.msaa import check_samples

TechniquePass = ForwardPass | DeferredPass


class SceneState:
    """What `Renderer.render` compares to tell a scene unchanged since its last call: the
    scene object, its instances' mesh and material objects and transforms, its points and
    lines (`PointSet`, `LineSet`: immutable, so by identity), its lights,
    ambient, background and environment (objects by identity, held so that no new object
    takes a freed one's id)."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.objects: list[tuple[object, object]] = [(i.mesh, i.material) for i in scene.instances]
        self.objects += [(s, None) for s in (*scene.points, *scene.lines)]  # strokes too
        self.transforms = [np.asarray(i.transform).tobytes() for i in scene.instances]
        self.values = (repr(scene.lights), repr(scene.ambient), repr(scene.background))
        self.environment = scene.environment

    def same(self, other: SceneState) -> bool:
        return (
            self.scene is other.scene
            and self.environment is other.environment
            and self.values == other.values
            and self.transforms == other.transforms
            and len(self.objects) == len(other.objects)
            and all(
                a is c and b is d
                for (a, b), (c, d) in zip(self.objects, other.objects, strict=True)
            )
        )


class Renderer(Owner):
    """Owns the Vulkan device and the passes for one output size and format.

    ``output_format`` is one of ``rgba8`` (default: sRGB encoded exactly in the shader),
    ``rgba8_srgb`` (encoded by the hardware), ``rgba16``, ``rgb565``, ``rgba16f``,
    ``rgba32f``. ``tonemap`` (``clamp``, the default, ``reinhard`` or ``aces``) and
    ``exposure`` (EV: radiance × 2^EV) map radiance to the display colour
    (`vkrender.tonemap`); the frame's ``linear`` image keeps the radiance as shaded. Cube
    maps keep the default clamp. ``msaa``: samples per pixel of the forward technique
    (1, the default, or a count the device offers: `vkrender.techniques.msaa`), resolved in
    linear space before the display encode; deferred frames and cube maps are not
    multisampled (a deferred frame with ``msaa`` > 1 is refused). ``device`` selects the
    Vulkan device (see `vkrender.gpu.device`). ``ambient_occlusion``: an `AO` (screen-space
    ambient occlusion of the indirect light, deferred frames; `vkrender.ao`) or None (off).
    ``background``: ``"scene"`` (its colour or
    sky) or ``"transparent"``: alpha 0 where no surface is, straight alpha (the coverage
    on multisampled edges), and no sky drawn.
    A size beyond the device's image limits, or whose images and readback would not fit
    its heap or the host, is refused with `LimitError` before anything is allocated
    (`vkrender.limits`); after `close` every method raises `ClosedError`.
    """

    OUTPUT_FORMATS = OUTPUT_FORMATS

    def __init__(
        self,
        width: int,
        height: int,
        output_format: OutputFormat = "rgba8",
        device: str | int | None = None,
        validation: bool | None = None,
        tonemap: Tonemap = "clamp",
        exposure: float = 0.0,
        msaa: SampleCount | int = 1,
        ambient_occlusion: AO | None = None,
        background: Background = "scene",
    ) -> None:
        self._lock = lifetime.new_lock()  # first: close(), run if this raises, takes it
        self.ambient_occlusion = check_options(ambient_occlusion)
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
        check_choice(background, BACKGROUNDS, "background")
        if background == "transparent" and output_format == "rgb565":
            raise ValueError("background='transparent' needs an alpha channel; rgb565 has none")
        self.width, self.height = int(width), int(height)
        self.output = format_info(output_format)
        self.background = background
        self.display = Display.of(self.output, tonemap, exposure, background == "transparent")
        self._passes: dict[Technique, TechniquePass] = {}
        self._ao: AmbientOcclusionPass | None = None
        self._cube_passes: dict[tuple[int, str], CubemapPass] = {}
        # the finalizers of open prepared frames and cube maps, oldest first
        self._prepared: dict[int, weakref.finalize] = {}
        # what render() kept for the next call: its options, the scene's state, the frame
        self._kept: tuple[RenderOptions, SceneState, PreparedFrame] | None = None
        self.device = self.own(Device(device, validation))
        self.msaa = check_samples(self.device, msaa)
        limits.check_size(self.device, self.width, self.height)
        limits.check_memory(
            self.device, self.width, self.height, self.output, "forward", samples=self.msaa
        )
        self._finalizer = lifetime.track(self, "Renderer")

    def _check_open(self) -> None:
        if self._closed or self.device.closed:
            raise ClosedError("this Renderer is closed; create a new one")

    def _pass(self, technique: Technique) -> TechniquePass:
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
                self._passes[technique] = self.own(
                    ForwardPass(
                        self.device, self.width, self.height, self.output, self.display, self.msaa
                    )
                )
            else:
                self._passes[technique] = self.own(
                    DeferredPass(self.device, self.width, self.height, self.output, self.display)
                )
        return self._passes[technique]

    def _ao_pass(self) -> AmbientOcclusionPass | None:
        """The AO pass at this size (made on first use), or None without AO."""
        if self.ambient_occlusion is None:
            return None
        if self._ao is None:
            self._ao = self.own(
                AmbientOcclusionPass(self.device, self.width, self.height, self.ambient_occlusion)
            )
        return self._ao

    def _held_bytes(self, besides: str | None = None) -> int:
        """Device memory of the passes made so far (technique passes and cube maps), less
        the pass of technique ``besides``."""
        techniques = sum(
            limits.attachment_bytes(self.width, self.height, self.output, name, self.msaa)
            for name in self._passes
            if name != besides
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
            self._cube_passes[key] = self.own(
                CubemapPass(self.device, int(size), self.output, method)
            )
        return self._cube_passes[key]

    @lifetime.synchronized
    def targets(self, technique: Technique = "forward") -> dict[str, Image]:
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
        check_choice(technique, OPTION_TECHNIQUES, "technique")

    @overload
    def prepare(
        self,
        scene: Scene,
        camera: Camera,
        options: None = None,
        *,
        technique: Literal["path"],
        **option: Any,
    ) -> PreparedPath: ...

    @overload
    def prepare(
        self,
        scene: Scene,
        camera: Camera,
        options: RenderOptions | None = None,
        *,
        before: Sequence[Pass] = (),
        after: Sequence[Pass] = (),
        inputs: Sequence[Resource] = (),
        **option: Any,
    ) -> PreparedFrame: ...

    @lifetime.synchronized
    def prepare(
        self,
        scene: Scene,
        camera: Camera,
        options: RenderOptions | None = None,
        *,
        before: Sequence[Pass] = (),
        after: Sequence[Pass] = (),
        inputs: Sequence[Resource] = (),
        **option: Any,
    ) -> PreparedFrame | PreparedPath:
        """Upload ``scene`` and record its frame once; the caller closes the result.

        The frame is rendered with ``options`` (a `vkrender.options.RenderOptions`, default
        its defaults), each keyword ``option`` replacing one of its fields: ``technique``,
        ``shading``, ``culling``, ``readback``, ``bake_lights``, ``depth_pyramid``,
        ``occlusion_culling`` (documented on `RenderOptions`). ``bake_lights`` compiles the
        scene's lights (up to 32) into the pipelines as specialisation constants: much
        faster shading on lavapipe, one pipeline compile (~0.1–0.3 s) per distinct light
        set. ``depth_pyramid`` builds the hierarchical depth buffer of the frame's depth
        after the technique's passes (`vkrender.techniques.depth_pyramid`); with a full
        readback `Frame.depth_pyramid` holds its levels. ``occlusion_culling`` (forward)
        draws in two phases, culling the instances hidden behind what last frame's visible
        ones draw (`vkrender.techniques.occlusion`); `Frame.culling` counts them.
        ``before`` / ``after``: frame-graph passes (`vkrender.gpu.graph.Pass`) recorded
        before and after the technique's (a shadow map, a depth pyramid over
        ``targets(technique)["depth"]``), ahead of the readback; ``inputs``: what the host
        wrote for them. The graph derives their barriers like the technique's; they stay
        the caller's to close, after the prepared frame. ``technique="path"`` returns a
        `PreparedPath` instead (``samples``, ``bounces``, ``seed``; no ``before``, ``after``
        or ``inputs``).
        """
        chosen = self._chosen(options, option)
        if chosen.technique == "path":
            if before or after or inputs:
                raise ValueError(
                    "technique 'path' records its own dispatches: no before, after or inputs"
                )
            self._check_open()
            return PreparedPath(self, scene, camera, chosen)
        if chosen.aovs:  # the technique's pass was checked without them when made
            self._check_open()
            limits.check_memory(
                self.device,
                self.width,
                self.height,
                self.output,
                chosen.technique,
                self._held_bytes(besides=chosen.technique),
                samples=self.msaa,
                aovs=chosen.aovs,
            )
        return PreparedFrame(self, scene, camera, chosen, before, after, inputs)

    @staticmethod
    def _chosen(options: RenderOptions | None, option: dict[str, Any]) -> RenderOptions:
        """``options`` (default: the defaults) with the keyword ``option``s replaced."""
        if options is not None and not isinstance(options, RenderOptions):
            raise TypeError(
                f"Renderer.prepare: options must be a vkrender.RenderOptions, got {options!r}; "
                "pass single options by keyword, e.g. shading='phong'"
            )
        return (options or RenderOptions()).with_(**option)

    @lifetime.synchronized
    def render(
        self,
        scene: Scene,
        camera: Camera,
        options: RenderOptions | None = None,
        **option: Any,
    ) -> Frame:
        """Render one frame: `prepare` (same options), run, read back. The upload and the
        recorded frame are kept for the next ``render`` of the same scene, unchanged, with
        the same options, which then only moves the camera and runs: nothing is uploaded
        again. Unchanged: the same instance, mesh, material and environment objects, equal
        transforms, lights, ambient and background (a pose's morph weights and joints are
        synced on every run); numbers changed in place inside a Mesh or Texture are not
        seen: give the scene new ones. Another scene or options, `forget` or `close`
        free what was kept. Frames with occlusion culling are never kept (each call must
        start without a last frame's depth)."""
        self._check_open()
        check_inputs(scene, camera)
        chosen = self._chosen(options, option)
        state = SceneState(scene)
        kept = self._kept
        prepared: PreparedFrame | PreparedPath
        if kept is not None and kept[0] == chosen and kept[1].same(state) and not kept[2].closed:
            prepared = kept[2]
            check_frame(self, scene, camera, chosen)
            prepared.set_camera(camera)
        else:
            self.forget()
            # Kept: raster frames without occlusion culling (each of those must start
            # without a last frame's depth); a path frame accumulates, so it starts anew.
            # A kept frame sees its renderer through a weak proxy: the renderer holds it,
            # and a strong reference back would keep a dropped renderer alive through the
            # frame's finalizer (`vkrender.lifetime`).
            if chosen.technique != "path" and not chosen.occlusion_culling:
                prepared = PreparedFrame(weakref.proxy(self), scene, camera, chosen, (), (), ())
                self._kept = (chosen, state, prepared)
            else:
                prepared = self.prepare(scene, camera, chosen)
        done = False
        try:
            prepared.run()
            frame = prepared.frame()
            done = True
            return frame
        finally:
            if not done:  # a frame that failed is not kept for the next call
                self.forget()
            if self._kept is None or self._kept[2] is not prepared:
                prepared.close()

    def forget(self) -> None:
        """Free the scene upload and frame that `render` kept, if any."""
        kept, self._kept = self._kept, None
        if kept is not None:
            kept[2].close()

    @lifetime.synchronized
    def prepare_cubemap(
        self,
        scene: Scene,
        position: Sequence[float] | np.ndarray,
        size: int = 256,
        method: CubeMethod = "vertex",
        near: float = 0.05,
        far: float = 100.0,
        bake_lights: bool = True,
    ) -> PreparedCubemap:
        """Upload ``scene`` and record the six faces of a cube map seen from ``position``
        (Phong shading, the renderer's output format); the caller closes the result.
        ``method``: ``"vertex"`` (default), ``"geometry"``, ``"multiview"`` or ``"six_passes"``
        (`vkrender.techniques.cubemap`)."""
        return PreparedCubemap(self, scene, position, size, method, near, far, bake_lights)

    @lifetime.synchronized
    def render_cubemap(
        self,
        scene: Scene,
        position: Sequence[float] | np.ndarray,
        size: int = 256,
        method: CubeMethod = "vertex",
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

    @lifetime.synchronized
    def close(self) -> None:
        """Close open prepared frames, the passes, then the device. Safe to call again;
        any other call after it raises ClosedError. The prepared frames are listed (by their
        finalizers, `vkrender.lifetime`), not owned (each may close first): they are closed
        here before what the renderer owns, after the queue drained. A device closed under
        the renderer took its objects with it: nothing calls Vulkan then
        (`Device.while_open`)."""
        if self._closed:
            return
        finalizer = getattr(self, "_finalizer", None)  # absent: the constructor failed
        if finalizer is not None:
            finalizer.detach()
        if hasattr(self, "device"):  # else nothing was made yet
            self.device.wait_idle()
            self.forget()  # closed, not dropped: a dropped frame would warn as unclosed
            lifetime.close_tracked(list(self._prepared.values()))
            self._prepared.clear()
            self._passes.clear()
            self._cube_passes.clear()
            self._ao = None
        super().close()

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
