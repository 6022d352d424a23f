"""Prepared frames: a scene uploaded and a frame's commands recorded once, then run any
number of times.

`PreparedFrame` is one camera's frame of a technique (forward or deferred, with the sky,
shadows, occlusion culling and a depth pyramid as the options ask), `PreparedCubemap` the
six faces of a cube map from one point, `PreparedPath` a path-traced frame that each run
refines. Each is a list of frame-graph passes recorded with the barriers the graph derives
(`vkrender.gpu.graph`), and owns what it made (`Owner`): closing it waits for its last
submission, then frees its parts newest first.
"""

from __future__ import annotations

import itertools
import threading
import weakref
from collections.abc import Sequence
from typing import Protocol

import numpy as np

from . import lifetime
from .ao import AO
from .errors import ClosedError, InputTypeError, OptionError, VkRenderError
from .frame import Frame
from .gbuffer_views import MATERIAL_TARGETS, decode_gbuffer
from .gpu.commands import CommandBuffer
from .gpu.device import Device
from .gpu.formats import FormatInfo
from .gpu.graph import FrameGraph, Pass, PassTimer, Resource
from .gpu.memory import Image
from .gpu.ownership import Owner
from .gpu.readback import Readback
from .gpu_scene.path_scene import PathScene, PathSceneBuffers, check_limits
from .gpu_scene.posing import sync_instances
from .gpu_scene.prepared import PreparedScene
from .gpu_scene.view import ViewBuffer
from .options import Background, RenderOptions, SampleCount, Technique
from .scene.camera import Camera
from .scene.mirror import mirror_plane
from .scene.scene import Scene
from .techniques.ambient_occlusion import AmbientOcclusionPass
from .techniques.aovs import AovOutputs, check_aovs
from .techniques.cubemap import CubemapPass
from .techniques.deferred import DeferredBinding, DeferredPass
from .techniques.depth_pyramid import DEFAULT_METHOD, DepthPyramidPass, PyramidReadback
from .techniques.display import Display
from .techniques.forward import ForwardBinding, ForwardPass
from .techniques.mirror import MirrorPasses, check_mirror_frame
from .techniques.msaa import check_technique
from .techniques.occlusion import OcclusionCulling
from .techniques.path_tracing import PathBinding, check_output, display_colour, tracer
from .techniques.sky import SkyPass
from .techniques.strokes import strokes_pass
from .techniques.water import READ_BACK as WATER_IMAGES
from .techniques.water import WaterPasses


class Renderer(Protocol):
    """What a prepared frame uses of the `vkrender.renderer.Renderer` that made it: its
    device, size, output and display, its technique and cube map passes (which it
    borrows), and its list of open prepared frames."""

    device: Device
    width: int
    height: int
    msaa: SampleCount
    output: FormatInfo
    display: Display
    _prepared: dict[int, weakref.finalize]
    _lock: threading.RLock
    ambient_occlusion: AO | None
    background: Background

    def _check_open(self) -> None: ...
    def _pass(self, technique: Technique) -> ForwardPass | DeferredPass: ...
    def _cube_pass(self, size: int, method: str) -> CubemapPass: ...
    def _ao_pass(self) -> AmbientOcclusionPass | None: ...
    def targets(self, technique: Technique = "forward") -> dict[str, Image]: ...


def check_inputs(scene: object, camera: object) -> None:
    """InputTypeError unless ``scene`` is a Scene and ``camera`` a Camera."""
    for what, value, cls in (("scene", scene, Scene), ("camera", camera, Camera)):
        if not isinstance(value, cls):
            raise InputTypeError(
                f"{what} must be a vkrender {cls.__name__}, got {type(value).__name__}"
            )


def check_perspective(camera: Camera) -> None:
    """ValueError for an orthographic or off-centre camera where tiled light culling will
    run: its tile frusta are built for a centred perspective projection (they would cull
    lights wrongly)."""
    if camera.ortho_height is not None:
        raise ValueError(
            "an orthographic camera needs culling='none' for deferred shading of ranged "
            "lights (tiled light culling builds perspective tile frusta)"
        )
    if not camera.centred:
        raise ValueError(
            f"a camera with an off-centre principal point {camera.principal} needs "
            "culling='none' for deferred shading of ranged lights (tiled light culling "
            "builds centred tile frusta)"
        )


def check_frame(renderer: Renderer, scene: Scene, camera: Camera, options: RenderOptions) -> None:
    """Every check a frame's options and inputs need against this renderer, before any
    GPU work (the options checked their own values when made)."""
    check_technique(options.technique, renderer.msaa)
    if options.occlusion_culling and renderer.msaa > 1:
        raise ValueError(
            f"occlusion_culling draws a single-sample forward pass; this Renderer has "
            f"msaa={renderer.msaa} (use a Renderer with msaa=1)"
        )
    check_inputs(scene, camera)
    if renderer.ambient_occlusion is not None and options.technique != "deferred":
        raise OptionError(
            f"AO needs normals: use technique='deferred' (technique {options.technique!r} "
            "writes no normal target for ambient occlusion)"
        )
    check_aovs(renderer, options, len(scene.instances))
    if options.technique == "deferred" and options.culling == "tiled":
        if any(getattr(light, "range", None) for light in scene.lights):
            check_perspective(camera)


def check_media(renderer: Renderer, scene: Scene, options: RenderOptions, mirror: bool) -> bool:
    """Whether the frame has a mirror or water (a reflected view); the errors of one that
    cannot be drawn, before any GPU work."""
    if mirror and scene.water is not None:
        raise ValueError("a scene holds a mirror or water, not both (one reflected view)")
    if not mirror and scene.water is None:
        return False
    what = "planar mirrors" if mirror else "water surfaces"
    device, culling = renderer.device, options.occlusion_culling
    check_mirror_frame(device, scene, options.technique, renderer.msaa, culling, what)
    return True


_KEYS = itertools.count()
"""Keys of open prepared frames in their Renderer (never reused, unlike ``id``)."""


class Prepared(Owner):
    """What prepared frames share: a place in the renderer's list of open ones (left when
    closed) and the wait for the last submission before anything is freed."""

    renderer: Renderer
    commands: CommandBuffer

    def _opened(self) -> None:
        """Called last in a constructor: listed by the renderer (which closes what is still
        open before it closes) by its finalizer, which closes it, with a ResourceWarning,
        if it is garbage-collected unclosed (`vkrender.lifetime`: nothing it owns may
        refer back to it, or it would never be collected); on close, the last submission
        is waited for first."""
        listing, key = self.renderer._prepared, next(_KEYS)
        self._finalizer = lifetime.track(self, type(self).__name__)
        listing[key] = self._finalizer
        self.defer(lambda: listing.pop(key, None))  # the list, not its renderer
        self.defer(self.commands.wait)

    @lifetime.synchronized
    def close(self) -> None:
        """Free what the frame made, newest first; a second call does nothing."""
        finalizer = getattr(self, "_finalizer", None)
        if finalizer is not None:
            finalizer.detach()
        super().close()

    def _check_open(self) -> None:
        if self.closed or self.renderer.device.closed:
            raise ClosedError(
                f"this {type(self).__name__} is closed (or its Renderer is); prepare it again"
            )


class PreparedFrame(Prepared):
    """A scene uploaded and a frame's commands recorded once; ``run`` resubmits them."""

    def __init__(
        self,
        renderer: Renderer,
        scene: Scene,
        camera: Camera,
        options: RenderOptions,
        before: Sequence[Pass] = (),
        after: Sequence[Pass] = (),
        inputs: Sequence[Resource] = (),
    ) -> None:
        self._lock = renderer._lock
        renderer._check_open()
        check_frame(renderer, scene, camera, options)
        mirror = mirror_plane(scene)
        media = check_media(renderer, scene, options, mirror is not None)
        self.renderer = renderer
        self.mirror: MirrorPasses | None = None
        self.water: WaterPasses | None = None
        self.options = options
        self.technique = options.technique
        self.hiz: DepthPyramidPass | None = None
        self.culling: OcclusionCulling | None = None
        self.hiz_readback: PyramidReadback | None = None
        self.sky: SkyPass | None = None
        self.aov: AovOutputs | None = None
        self._ran = False
        device = renderer.device
        full = options.full_readback  # linear radiance, depth and G-buffer too
        self.pass_ = renderer._pass(options.technique)
        self.buffers = self.own(PreparedScene(device, scene, options.bake_lights))
        self.view = self.own(ViewBuffer(device, renderer.width, renderer.height))
        self.binding = self.own(
            self.pass_.bind(self.buffers, self.view, options.shading, options)
            if isinstance(self.pass_, ForwardPass)
            else self.pass_.bind(
                self.buffers, self.view, options.culling, extras=full, ao=renderer._ao_pass()
            )
        )
        if media:
            assert isinstance(self.pass_, ForwardPass)
            pass_, buffers, view = self.pass_, self.buffers, self.view
            if mirror is not None:
                self.mirror = self.own(MirrorPasses(device, pass_, buffers, view, mirror))
            if scene.water is not None:
                self.water = self.own(WaterPasses(device, pass_, buffers, view, scene.water, full))
            inputs = [*inputs, *(i for m in self._media() for i in m.inputs())]
        self.commands = self.own(CommandBuffer(device))
        self.set_camera(camera)
        outputs = self.pass_.outputs() if full else self.pass_.outputs()[:1]
        if full and isinstance(self.binding, DeferredBinding):
            outputs += self.binding.material_outputs()
            if self.binding.ao is not None:
                outputs.append(self.binding.ao.image)
        stencil = [self.mirror.stencil] if self.mirror is not None and full else []
        if self.water is not None and full:
            outputs += self.water.exposed
        self.readback = self.own(Readback(device, outputs, stencil)) if options.readback else None
        if options.aovs:
            gbuffer = (
                self.binding.framebuffer.images
                if isinstance(self.binding, DeferredBinding)
                else self.binding.aov_images
            )
            depth = renderer.targets(options.technique)["depth"]
            self.aov = self.own(
                AovOutputs(renderer, options, self.buffers, self.view, depth, gbuffer)
            )
        self.timer = self.own(PassTimer(device))
        passes, inputs, carried = self._passes(scene, before, after, inputs)
        self.graph = FrameGraph(
            device,
            passes,
            inputs=[*self.binding.inputs(), *inputs],
            timer=self.timer,
            carried=carried,
        )
        self.graph.record(self.commands.begin())
        self.commands.end()
        self._opened()

    def _passes(
        self,
        scene: Scene,
        before: Sequence[Pass],
        after: Sequence[Pass],
        inputs: Sequence[Resource],
    ) -> tuple[list[Pass], list[Resource], list[Resource]]:
        """The frame's passes in order (the caller's ``before``, shadows, the technique's
        with its backdrop, the depth pyramid, ``after``, the readback), the host-written
        inputs and what is carried to the next frame."""
        device, renderer = self.renderer.device, self.renderer
        carried: list[Resource] = []
        inputs = list(inputs)
        if self.options.occlusion_culling:
            assert isinstance(self.pass_, ForwardPass)
            assert isinstance(self.binding, ForwardBinding)
            self.culling = self.own(OcclusionCulling(device, self.pass_, self.binding))
            inputs += self.culling.inputs()
            carried = self.culling.carried()
        environment = scene.environment
        if (
            environment is not None
            and environment.background
            and not self.buffers.transparent
            and not renderer.display.transparent
        ):
            self.sky = self.own(
                SkyPass(
                    device,
                    self.pass_.backdrop_targets(),
                    renderer.output,
                    self.buffers.environment,
                    self.view,
                    renderer.display,
                )
            )
        backdrop: list[Pass] = [self.sky] if self.sky is not None else []
        targets, view = self.pass_.backdrop_targets(), self.view
        strokes = strokes_pass(device, targets, renderer.output, scene, view, renderer.display)
        if strokes is not None:  # points and lines, after the surfaces (and the sky)
            backdrop.append(self.own(strokes))
            inputs += strokes.inputs()
        if self.culling is not None:  # forward (checked): its encode after transparency
            assert isinstance(self.binding, ForwardBinding)
            encode = [self.binding.encode] if self.binding.encode is not None else []
            technique_passes = [*self.culling.passes(), *backdrop, *encode]
        else:
            technique_passes = self.binding.passes(backdrop)
        media = [p for m in self._media() for p in m.passes()]
        passes: list[Pass] = [
            *self.buffers.deformers.passes(),
            *before,
            *self.buffers.shadows.passes(),
            *technique_passes,
            *media,
        ]
        if self.options.depth_pyramid is not False:
            passes += self._depth_pyramid(self.options.depth_pyramid, self.options.full_readback)
        if self.aov is not None:
            passes, inputs = passes + self.aov.passes(), inputs + self.aov.inputs()
        passes += after
        if self.readback is not None:
            passes += self.readback.passes()
        return passes, inputs, carried

    def _media(self) -> list[MirrorPasses | WaterPasses]:
        return [m for m in (self.mirror, self.water) if m is not None]

    def _depth_pyramid(self, method: bool | str, read: bool) -> list[Pass]:
        """The passes building the depth pyramid of the technique's depth (and reading it
        back with a full readback), after the technique's in the same frame."""
        depth = self.renderer.targets(self.technique)["depth"]
        self.hiz = self.own(
            DepthPyramidPass(
                self.renderer.device, depth, DEFAULT_METHOD if method is True else str(method)
            )
        )
        passes = self.hiz.passes()
        if read:
            self.hiz_readback = self.own(
                PyramidReadback(self.renderer.device, self.hiz.images, self.hiz.shapes)
            )
            passes += self.hiz_readback.passes()
        return passes

    def _check_ran(self, what: str) -> None:
        self._check_open()
        if not self._ran:
            raise VkRenderError(f"{what} reads the results of a run: call run() first")

    @lifetime.synchronized
    def set_camera(self, camera: Camera) -> None:
        """Move the camera without re-recording (the constants live in mapped buffers)."""
        self._check_open()
        if getattr(self.binding, "cull", False):
            check_perspective(camera)
        self.commands.wait()
        self.view.set_camera(camera)
        self.camera = camera
        for m in self._media():
            m.set_camera(camera)

    @lifetime.synchronized
    def run(self) -> None:
        """Submit the recorded frame and wait for it. Instances the scene replaced since
        the last run at new transforms (`vkrender.io.gltf.GltfScene.pose`) are drawn
        there (`vkrender.gpu_scene.posing`)."""
        self._check_open()
        sync_instances(self.buffers)
        self.buffers.deformers.sync()
        self.commands.run()
        self._ran = True

    @lifetime.synchronized
    def gpu_ms(self) -> dict[str, float]:
        """GPU time of each pass of the last run, from timestamp queries."""
        self._check_ran("gpu_ms()")
        return self.timer.read_ms()

    @lifetime.synchronized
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
            if rb.has("ao"):
                into.ao = rb.view("ao")[:, :, 0].copy()
        if self.mirror is not None and rb.stencil:
            into.stencil = rb.stencil_of(self.mirror.stencil.name).copy()
        if self.water is not None and rb.has(WATER_IMAGES[0]):
            into.water = {n.removeprefix("water_"): rb.view(n).copy() for n in WATER_IMAGES}
        if self.hiz_readback is not None:
            into.depth_pyramid = self.hiz_readback.pyramid()
        if self.culling is not None:
            into.culling = self.culling.stats()
        if self.aov is not None:
            for name, value in self.aov.decode(self.camera, into.color, vars(into)).items():
                setattr(into, name, value)
            into.instance_names = self.aov.names
        into.gpu_ms = self.gpu_ms()
        return into


class PreparedCubemap(Prepared):
    """A scene uploaded and a cube map's frame (six faces from one point) recorded once."""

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
        if mirror_plane(scene) is not None or scene.water is not None:
            raise ValueError("cube maps draw no mirrors or water: render those scenes' frames")
        self._lock = renderer._lock
        self.renderer = renderer
        device = renderer.device
        self.pass_ = renderer._cube_pass(size, method)
        self.buffers = self.own(PreparedScene(device, scene, bake_lights))
        self.binding = self.own(self.pass_.bind(self.buffers, position, near, far))
        self.readback = self.own(Readback(device, self.pass_.outputs()[:2]))
        self.timer = self.own(PassTimer(device))
        self.commands = self.own(CommandBuffer(device))
        passes = [
            *self.buffers.deformers.passes(),
            *self.buffers.shadows.passes(),
            *self.binding.passes(),
            *self.readback.passes(),
        ]
        self.graph = FrameGraph(device, passes, inputs=self.binding.inputs(), timer=self.timer)
        self.graph.record(self.commands.begin())
        self.commands.end()
        self._opened()

    @lifetime.synchronized
    def run(self) -> None:
        """Submit the recorded cube map frame and wait for it (the scene's current pose)."""
        self._check_open()
        sync_instances(self.buffers)
        self.buffers.deformers.sync()
        self.commands.run()

    @lifetime.synchronized
    def faces(self) -> np.ndarray:
        """(6, size, size, 4): the display colour of the faces +X, −X, +Y, −Y, +Z, −Z."""
        return self.readback.view("color").copy()

    @lifetime.synchronized
    def linear(self) -> np.ndarray:
        """(6, size, size, 4) float32: the faces' linear radiance."""
        return self.readback.view("linear").copy()

    @lifetime.synchronized
    def gpu_ms(self) -> dict[str, float]:
        return self.timer.read_ms()


def check_path(renderer: Renderer, scene: Scene, camera: Camera) -> None:
    """Every check a path frame needs against this renderer, before any GPU work: the
    inputs, the output format, no MSAA, AO or transparent background, the buffers against
    the device's limits."""
    check_inputs(scene, camera)
    check_output(renderer.output.name)
    if renderer.msaa > 1:
        raise ValueError(
            f"technique 'path' anti-aliases by sampling each pixel's area; this Renderer "
            f"has msaa={renderer.msaa} (use msaa=1)"
        )
    if renderer.ambient_occlusion is not None:
        raise OptionError(
            "AO approximates occluded indirect light; technique 'path' traces it: use a "
            "Renderer without ambient_occlusion"
        )
    if renderer.background == "transparent":
        raise OptionError(
            "technique 'path' writes opaque pixels (alpha 1): use a Renderer with "
            "background='scene'"
        )
    check_limits(renderer.device, scene, renderer.width, renderer.height)


class PreparedPath(Prepared):
    """A scene uploaded for path tracing (`vkrender.techniques.path_tracing`) and its run
    recorded once: each `run` adds ``options.samples`` samples a pixel; `frame` reads the
    estimate so far."""

    def __init__(
        self, renderer: Renderer, scene: Scene, camera: Camera, options: RenderOptions
    ) -> None:
        self._lock = renderer._lock
        renderer._check_open()
        check_path(renderer, scene, camera)
        check_media(renderer, scene, options, mirror_plane(scene) is not None)  # forward only
        self.renderer = renderer
        self.options = options
        self.scene = scene
        self.samples = 0
        self._ran = False
        device = renderer.device
        self.width, self.height = renderer.width, renderer.height
        self.host = PathScene.of(scene)
        self.buffers = self.own(PathSceneBuffers(device, self.host))
        self.binding = self.own(
            PathBinding(device, self.buffers, tracer(device, scene), self.width, self.height)
        )
        self.commands = self.own(CommandBuffer(device))
        self.set_camera(camera)
        self.timer = self.own(PassTimer(device))
        passes = self.binding.passes(options.samples)
        self.graph = FrameGraph(device, passes, inputs=self.binding.inputs(), timer=self.timer)
        self.graph.record(self.commands.begin())
        self.commands.end()
        self._opened()

    @lifetime.synchronized
    def set_camera(self, camera: Camera) -> None:
        """Move the camera; the accumulated samples are discarded."""
        self._check_open()
        check_inputs(self.scene, camera)
        self.commands.wait()
        opt = self.options
        self.binding.write_params(
            self.scene, camera, self.width, self.height, opt.bounces, opt.seed
        )
        self.reset()

    @lifetime.synchronized
    def reset(self) -> None:
        """Discard the samples accumulated so far."""
        self._check_open()
        self.commands.wait()
        self.binding.reset()
        self.samples = 0

    @lifetime.synchronized
    def run(self) -> None:
        """Trace ``options.samples`` more samples a pixel and wait for them."""
        self._check_open()
        self.binding.start_run(self.samples)
        self.commands.run()
        self.samples += self.options.samples
        self._ran = True

    @lifetime.synchronized
    def rays(self) -> int:
        """Rays the last run traced (camera, bounce and shadow rays): for rays/s."""
        self._check_ran("rays()")
        return int(self.binding.rays[0])

    @lifetime.synchronized
    def gpu_ms(self) -> dict[str, float]:
        """GPU time of each pass of the last run, from timestamp queries."""
        self._check_ran("gpu_ms()")
        return self.timer.read_ms()

    def _check_ran(self, what: str) -> None:
        self._check_open()
        if not self._ran:
            raise VkRenderError(f"{what} reads the results of a run: call run() first")

    @lifetime.synchronized
    def frame(self) -> Frame:
        """The estimate so far: ``linear`` the mean radiance (alpha 1), ``variance`` (H, W, 3)
        the variance of that mean per channel, ``samples`` the count, ``color`` the display
        colour of the mean in the renderer's output format and tone curve."""
        self._check_ran("frame()")
        accum = self.binding.accumulation
        mean = accum["mean"].copy()
        n = self.samples
        variance = accum["m2"][..., :3] / (n * max(n - 1, 1))
        display = self.renderer.display
        color = display_colour(mean, self.renderer.output.name, display.tonemap, display.exposure)
        return Frame(color=color, linear=mean, samples=n, variance=variance, gpu_ms=self.gpu_ms())
