"""Layered rendering (SPEC §8): the scene into the six faces of a cube map.

One cube-compatible 6-layer colour image (the display colour), a 6-layer linear-radiance
image and a 6-layer depth image, filled by forward shading (Phong) from a point, in one of
four ways (``METHODS``):

- ``"geometry"``, the lecture's: one render pass over all six layers; a geometry shader
  with six invocations per triangle writes ``gl_Layer`` (glsl/cube_layers.geom);
- ``"vertex"``: one render pass over all six layers; each mesh is drawn once per face with
  the face in a push constant, and the vertex shader writes ``gl_Layer``
  (``shaderOutputLayer``, glsl/cube_layer.vert);
- ``"multiview"``: one render pass with view mask 0b111111 (VK_KHR_multiview); each draw is
  broadcast to the six layers and ``gl_ViewIndex`` picks the face (glsl/cube_multiview.vert);
- ``"six_passes"``: the usual baseline, one render pass per face over that layer, with a
  view buffer of its own.

The face matrices and the face order come from `vkrender.scene.cubemap` (Vulkan's face
selection); the views mirror the world, so the pipelines take clockwise front faces.

A method the driver gets wrong is refused, not used: the first `CubemapPass` of a one-pass
method on a device renders a small probe scene with it and with ``"six_passes"`` and
compares the faces (`probe_method`, once per device and method in a process). Mesa 22.3's
lavapipe fails the probe with ``"multiview"``: whole faces come out as another face's
image, so that method raises `FormatError` there, naming the mismatch.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..errors import FormatError
from ..gpu import layouts
from ..gpu._vk import ffi, vk
from ..gpu.commands import CommandBuffer
from ..gpu.device import Device
from ..gpu.formats import FormatInfo
from ..gpu.graph import FrameGraph, Pass, Resource, Use
from ..gpu.layouts import gl_matrix
from ..gpu.memory import Buffer, Image
from ..gpu.ownership import Owner
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState, PipelineCache
from ..gpu.readback import Readback
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from ..gpu_scene.prepared import PreparedScene
from ..gpu_scene.scene_buffers import VERTEX_LAYOUT
from ..gpu_scene.view import ViewBuffer
from ..options import CUBE_METHODS, check_choice
from ..scene import cubemap
from ..scene.scene import Scene, default_scene
from .display import Display
from .forward import DEPTH_FORMAT, LINEAR_FORMAT, shading_mode
from .scene_pass import ScenePass, bind_scene, scene_inputs

METHODS: dict[str, int] = {name: k for k, name in enumerate(CUBE_METHODS)}
_STAGES = {
    "geometry": ["forward.vert", "cube_layers.geom", "forward.frag"],
    "vertex": ["cube_layer.vert", "forward.frag"],
    "multiview": ["cube_multiview.vert", "forward.frag"],
    "six_passes": ["forward.vert", "forward.frag"],
}
_FEATURE = {"geometry": "geometryShader", "vertex": "shaderOutputLayer", "multiview": "multiview"}
ALL_FACES = 0b111111

# CubeViewBlock (glsl/lib/cube_views.glsl): the six faces' world → clip matrices.
CUBE_VIEW_DTYPE = layouts.register(
    "CubeViewBlock",
    np.dtype([("face_view_proj", "<f4", (6, 16))]),
    "CUBE_VIEW_DTYPE (vkrender.techniques.cubemap)",
)

# CubeFace (glsl/cube_layer.vert): the face a round of draws of method "vertex" renders.
_CUBE_FACE_PUSH = layouts.register_push(
    "cube_layer.vert", [("face", "<u4")], "_CUBE_FACE_PUSH (vkrender.techniques.cubemap)"
)


def cube_method(name: str) -> int:
    check_choice(name, CUBE_METHODS, "cube map method")
    return METHODS[name]


_PROBES: dict[tuple[str, str, str], str | None] = {}  # (device, driver, method) → mismatch
PROBE_SIZE = 16


def probe_method(device: Device, output: FormatInfo, method: str) -> str | None:
    """Render a probe scene (a ground plane and spheres around the centre, lit) into a cube
    map with ``method`` and with ``"six_passes"``; None if every face is byte-identical,
    else what differed. Measured once per device, driver and method in a process."""
    key = (device.info.name, device.info.driver_info, method)
    if key not in _PROBES:
        scene, _ = default_scene(textures=False)
        faces = {}
        for m in (method, "six_passes"):
            p = CubemapPass(device, PROBE_SIZE, output, m, probe=False)
            try:
                faces[m] = _render_probe(p, scene)
            finally:
                p.close()
        wrong = np.any(faces[method] != faces["six_passes"], axis=-1)
        bad_faces = ", ".join(cubemap.FACES[f] for f in range(6) if wrong[f].any())
        _PROBES[key] = (
            None
            if not wrong.any()
            else f"{int(wrong.sum())} of {wrong.size} pixels of a probe scene differ from "
            f"'six_passes' (faces {bad_faces})"
        )
    return _PROBES[key]


def _render_probe(p: CubemapPass, scene: Scene) -> np.ndarray:
    with (
        PreparedScene(p.device, scene, bake_lights=True) as buffers,
        p.bind(buffers, (0.0, 1.0, 3.0), 0.05, 100.0) as binding,
        Readback(p.device, p.outputs()[:1]) as readback,
        CommandBuffer(p.device) as cb,
    ):
        passes = [*buffers.shadows.passes(), *binding.passes(), *readback.passes()]
        FrameGraph(p.device, passes, inputs=binding.inputs()).record(cb.begin())
        cb.end()
        cb.run()
        return readback.view("color").copy()


class CubemapPass(Owner):
    """Render pass, 6-layer images and pipelines of one method at one face size."""

    def __init__(
        self, device: Device, size: int, output: FormatInfo, method: str, probe: bool = True
    ) -> None:
        """``probe``: refuse a one-pass method that `probe_method` finds wrong here."""
        cube_method(method)
        feature = _FEATURE.get(method)
        if feature is not None and not device.features[feature]:
            raise FormatError(
                f"cube map method {method!r} needs the device feature {feature!r}, which "
                f"{device.info.name} lacks; use method='six_passes'"
            )
        if probe and method != "six_passes":
            mismatch = probe_method(device, output, method)
            if mismatch is not None:
                raise FormatError(
                    f"cube map method {method!r} renders wrong faces on {device.info.name} "
                    f"({device.info.driver_info}): {mismatch}; use method 'geometry', "
                    "'vertex' or 'six_passes'"
                )
        self.device = device
        self.size = size
        self.method = method
        self.output = output
        self.display = Display.of(output)  # cube faces: the default clamp, no exposure
        self.render_pass = self.own(
            RenderPass(
                device,
                colors=[
                    Attachment("color", output.vk_format, then="sample"),
                    Attachment("linear", LINEAR_FORMAT, then="copy"),
                ],
                depth=Attachment("depth", DEPTH_FORMAT, clear=1.0, then="copy"),
                view_mask=ALL_FACES if method == "multiview" else 0,
            )
        )
        self.framebuffer = self.own(Framebuffer(self.render_pass, size, size, layers=6))
        self.framebuffers: list[Framebuffer] = [self.framebuffer]
        if method == "six_passes":
            for face in range(6):
                self.framebuffers.append(
                    self.own(
                        Framebuffer(
                            self.render_pass, size, size, borrow=self.framebuffer.images, layer=face
                        )
                    )
                )
        self.pipelines: PipelineCache[GraphicsPipeline] = self.own(PipelineCache(self._build))

    def _build(self, key: tuple) -> GraphicsPipeline:
        state = GraphicsState(
            vertex=VERTEX_LAYOUT,
            color_count=2,
            front_face_cw=True,
            spec={
                "SHADING": shading_mode("phong"),
                **self.display.spec(),
                **dict(key[1]),
            },
        )
        return GraphicsPipeline(self.device, _STAGES[self.method], self.render_pass.handle, state)

    def bind(
        self, buffers: PreparedScene, position: ArrayLike, near: float, far: float
    ) -> CubemapBinding:
        """``buffers`` seen from ``position`` (the cube's centre) between ``near`` and ``far``."""
        return CubemapBinding(self, buffers, position, near, far)

    def outputs(self) -> list[Image]:
        """The 6-layer images: display colour (cube-compatible, sampleable), linear, depth."""
        imgs = self.framebuffer.images
        return [imgs["color"], imgs["linear"], imgs["depth"]]


class _LayerPass(ScenePass):
    """Method "vertex": the scene drawn once per face inside one render pass, the face
    index pushed before each round of draws."""

    def record_draws(self, cmd: object) -> None:
        layout = self.pipeline.layout
        for face in range(6):
            data = layouts.push_bytes(_CUBE_FACE_PUSH, face=face)
            vk.vkCmdPushConstants(
                cmd, layout.handle, layout.push_stages, 0, len(data), ffi.from_buffer(data)
            )
            super().record_draws(cmd)


class CubemapBinding(Owner):
    """One scene seen from one point into a `CubemapPass`: view buffers (one per face for
    ``six_passes``, else one plus the six matrices), descriptor sets and the passes."""

    def __init__(
        self,
        pass_: CubemapPass,
        buffers: PreparedScene,
        position: ArrayLike,
        near: float,
        far: float,
    ) -> None:
        if buffers.maps is not None or buffers.transparent:
            raise ValueError(
                "cube maps are rendered with untextured, opaque shading: this scene has "
                "texture maps, vertex colours or transparent materials, which render_cubemap "
                "does not draw yet"
            )
        self.pass_ = pass_
        self.buffers = buffers
        self._views: list[ViewBuffer] = []
        self._sets: list[DescriptorSet] = []
        self.cube: Buffer | None = None
        self.pipeline = pass_.pipelines.borrow(
            self, PipelineCache.key(pass_.method, buffers.features)
        )
        self._bind(position, near, far)

    def _bind(self, position: ArrayLike, near: float, far: float) -> None:
        p, device, size = self.pass_, self.pass_.device, self.pass_.size
        proj = cubemap.face_projection(near, far)
        faces = range(6) if p.method == "six_passes" else range(1)
        for face in faces:
            view = self.own(ViewBuffer(device, size, size))
            self._views.append(view)
            view.set_matrices(cubemap.face_view(position, face), proj, position, near, far)
            ds = self.own(DescriptorSet(self.pipeline.layout))
            self._sets.append(ds)
            bind_scene(ds, self.buffers, view)
        extra: list[Use] = []
        if p.method != "six_passes":
            self.cube = self.own(
                Buffer(
                    device,
                    CUBE_VIEW_DTYPE.itemsize,
                    vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT,
                    name="cube",
                )
            )
            block = self.cube.view(CUBE_VIEW_DTYPE, (1,))
            matrices = cubemap.face_view_projections(position, near, far)
            block["face_view_proj"][0] = [gl_matrix(m) for m in matrices]
            del block
            self._sets[0].write_buffer("cube", self.cube)
            extra.append(Use(self.cube, "uniform"))
        clears = p.display.clears(self.buffers.scene.background)
        if p.method == "six_passes":
            self._passes: list[Pass] = [
                ScenePass(
                    f"face {cubemap.FACES[face]}",
                    p.framebuffers[1 + face],
                    self.pipeline,
                    self._sets[face],
                    self.buffers,
                    self._views[face],
                    clears,
                    keep_others=face > 0,
                    label="cubemap",
                )
                for face in range(6)
            ]
        else:
            cls = _LayerPass if p.method == "vertex" else ScenePass
            self._passes = [
                cls(
                    "cubemap",
                    p.framebuffer,
                    self.pipeline,
                    self._sets[0],
                    self.buffers,
                    self._views[0],
                    clears,
                    extra=extra,
                )
            ]

    def passes(self) -> list[Pass]:
        return list(self._passes)

    def inputs(self) -> Sequence[Resource]:
        """What the host wrote: the scene's buffers, the views, the six matrices."""
        extra = [v.buffer for v in self._views[1:]] + ([self.cube] if self.cube else [])
        return [*scene_inputs(self.buffers, self._views[0]), *extra]
