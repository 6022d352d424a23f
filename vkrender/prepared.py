"""Prepared frames: a scene uploaded and a frame's commands recorded once, then run any
number of times.

`PreparedFrame` is one camera's frame of a technique (forward or deferred, with the sky,
shadows, occlusion culling and a depth pyramid as the options ask), `PreparedCubemap` the
six faces of a cube map from one point. Each is a list of frame-graph passes recorded with
the barriers the graph derives (`vkrender.gpu.graph`), and owns what it made (`Owner`):
closing it waits for its last submission, then frees its parts newest first.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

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
from .gpu_scene.posing import sync_instances
from .gpu_scene.prepared import PreparedScene
from .gpu_scene.view import ViewBuffer
from .options import RenderOptions
from .scene.camera import Camera
from .scene.scene import Scene
from .techniques.ambient_occlusion import AmbientOcclusionPass
from .techniques.cubemap import CubemapPass
from .techniques.deferred import DeferredBinding, DeferredPass
from .techniques.depth_pyramid import DEFAULT_METHOD, DepthPyramidPass, PyramidReadback
from .techniques.display import Display
from .techniques.forward import ForwardBinding, ForwardPass
from .techniques.msaa import check_technique
from .techniques.occlusion import OcclusionCulling
from .techniques.sky import SkyPass


class Renderer(Protocol):
    """What a prepared frame uses of the `vkrender.renderer.Renderer` that made it: its
    device, size, output and display, its technique and cube map passes (which it
    borrows), and its list of open prepared frames."""

    device: Device
    width: int
    height: int
    msaa: int
    output: FormatInfo
    display: Display
    _prepared: dict[int, Prepared]
    ambient_occlusion: AO | None

    def _check_open(self) -> None: ...
    def _pass(self, technique: str) -> ForwardPass | DeferredPass: ...
    def _cube_pass(self, size: int, method: str) -> CubemapPass: ...
    def _ao_pass(self) -> AmbientOcclusionPass | None: ...
    def targets(self, technique: str = "forward") -> dict[str, Image]: ...


def check_inputs(scene: object, camera: object) -> None:
    """InputTypeError unless ``scene`` is a Scene and ``camera`` a Camera."""
    for what, value, cls in (("scene", scene, Scene), ("camera", camera, Camera)):
        if not isinstance(value, cls):
            raise InputTypeError(
                f"{what} must be a vkrender {cls.__name__}, got {type(value).__name__}"
            )


def check_perspective(camera: Camera) -> None:
    """ValueError for an orthographic camera where tiled light culling will run: its tile
    frusta are built for a perspective projection (they would cull lights wrongly)."""
    if camera.ortho_height is not None:
        raise ValueError(
            "an orthographic camera needs culling='none' for deferred shading of ranged "
            "lights (tiled light culling builds perspective tile frusta)"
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
    if options.technique == "deferred" and options.culling == "tiled":
        if any(getattr(light, "range", None) for light in scene.lights):
            check_perspective(camera)


class Prepared(Owner):
    """What prepared frames share: a place in the renderer's list of open ones (left when
    closed) and the wait for the last submission before anything is freed."""

    renderer: Renderer
    commands: CommandBuffer

    def _opened(self) -> None:
        """Called last in a constructor: listed by the renderer (which closes what is still
        open before it closes), and, on close, the last submission waited for first."""
        renderer = self.renderer
        renderer._prepared[id(self)] = self
        self.defer(lambda: renderer._prepared.pop(id(self), None))
        self.defer(self.commands.wait)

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
        renderer._check_open()
        check_frame(renderer, scene, camera, options)
        self.renderer = renderer
        self.options = options
        self.technique = options.technique
        self.hiz: DepthPyramidPass | None = None
        self.culling: OcclusionCulling | None = None
        self.hiz_readback: PyramidReadback | None = None
        self.sky: SkyPass | None = None
        self._ran = False
        device = renderer.device
        full = options.full_readback  # linear radiance, depth and G-buffer too
        self.pass_ = renderer._pass(options.technique)
        self.buffers = self.own(PreparedScene(device, scene, options.bake_lights))
        self.view = self.own(ViewBuffer(device, renderer.width, renderer.height))
        self.binding = self.own(
            self.pass_.bind(self.buffers, self.view, options.shading)
            if isinstance(self.pass_, ForwardPass)
            else self.pass_.bind(
                self.buffers, self.view, options.culling, extras=full, ao=renderer._ao_pass()
            )
        )
        self.commands = self.own(CommandBuffer(device))
        self.set_camera(camera)
        outputs = self.pass_.outputs() if full else self.pass_.outputs()[:1]
        if full and isinstance(self.binding, DeferredBinding):
            outputs += self.binding.material_outputs()
            if self.binding.ao is not None:
                outputs.append(self.binding.ao.image)
        self.readback = self.own(Readback(device, outputs)) if options.readback else None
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
        if environment is not None and environment.background and not self.buffers.transparent:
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
        backdrop = [self.sky] if self.sky is not None else []
        technique_passes = (
            [*self.culling.passes(), *backdrop]
            if self.culling is not None
            else self.binding.passes(backdrop)
        )
        passes: list[Pass] = [
            *self.buffers.deformers.passes(),
            *before,
            *self.buffers.shadows.passes(),
            *technique_passes,
        ]
        if self.options.depth_pyramid is not False:
            passes += self._depth_pyramid(self.options.depth_pyramid, self.options.full_readback)
        passes += after
        if self.readback is not None:
            passes += self.readback.passes()
        return passes, inputs, carried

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
                PyramidReadback(self.renderer.device, self.hiz.image, self.hiz.shapes)
            )
            passes += self.hiz_readback.passes()
        return passes

    def _check_ran(self, what: str) -> None:
        self._check_open()
        if not self._ran:
            raise VkRenderError(f"{what} reads the results of a run: call run() first")

    def set_camera(self, camera: Camera) -> None:
        """Move the camera without re-recording (the constants live in mapped buffers)."""
        self._check_open()
        if getattr(self.binding, "cull", False):
            check_perspective(camera)
        self.commands.wait()
        self.view.set_camera(camera)

    def run(self) -> None:
        """Submit the recorded frame and wait for it. Instances the scene replaced since
        the last run at new transforms (`vkrender.io.gltf.GltfScene.pose`) are drawn
        there (`vkrender.gpu_scene.posing`)."""
        self._check_open()
        sync_instances(self.buffers)
        self.buffers.deformers.sync()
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
            if rb.has("ao"):
                into.ao = rb.view("ao")[:, :, 0].copy()
        if self.hiz_readback is not None:
            into.depth_pyramid = self.hiz_readback.pyramid()
        if self.culling is not None:
            into.culling = self.culling.stats()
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

    def run(self) -> None:
        """Submit the recorded cube map frame and wait for it (the scene's current pose)."""
        self._check_open()
        sync_instances(self.buffers)
        self.buffers.deformers.sync()
        self.commands.run()

    def faces(self) -> np.ndarray:
        """(6, size, size, 4): the display colour of the faces +X, −X, +Y, −Y, +Z, −Z."""
        return self.readback.view("color").copy()

    def linear(self) -> np.ndarray:
        """(6, size, size, 4) float32: the faces' linear radiance."""
        return self.readback.view("linear").copy()

    def gpu_ms(self) -> dict[str, float]:
        return self.timer.read_ms()
