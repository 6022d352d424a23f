"""Shadows (SPEC §8): a distance cube map per shadow-casting point or spot light, and a
distance plane per shadow-casting directional light.

`ShadowMaps` holds one cube-map array, six R32F layers per point or spot light that casts
shadows (in the order of `Scene.lights`), then one layer per directional light (an
orthographic view along it over the bounding sphere of the scene, `plane_view_proj`, read
through a 2D-array view), with its depth buffer, and the frame-graph pass that fills all of
them in one render pass: the scene drawn once per face of each light, the face's matrix and
layer in push constants, the vertex shader writing ``gl_Layer`` (glsl/shadow.vert; the
faces follow `vkrender.scene.cubemap`, whose face selection the shaders' cube sampling
applies). Lighting reads it through glsl/lib/shadows.glsl (bias, PCF). A scene without a
shadow-casting light gets a 1-texel placeholder that the shaders bind but never read, so
every pipeline has the same bindings and shadows compile out (``SHADOWS`` = 0).

Cut-out materials (``Material.alpha_cutoff``) cast the shadow of what they draw: a scene
with one fills its cubes with glsl/shadow_cutout.vert/.frag, which binds each group's maps
as the scene's passes do and discards the texels the alpha test cuts out; other scenes keep
the geometry-only pipeline. Transparent instances cast no shadow.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..gpu._vk import ffi, vk
from ..gpu.device import Device
from ..gpu.graph import Pass, Use, layout_of, run_once
from ..gpu.layouts import gl_matrix
from ..gpu.memory import Image
from ..gpu.ownership import Owner
from ..gpu.passes import ClearPass, LeavePass
from ..gpu.pipelines import DescriptorSet, GraphicsPipeline, GraphicsState, VertexLayout
from ..gpu.renderpass import Attachment, Framebuffer, RenderPass
from ..gpu.samplers import Sampler
from ..scene import cubemap
from .scene_buffers import SceneBuffers

DISTANCE_FORMAT = vk.VK_FORMAT_R32_SFLOAT
DEPTH_FORMAT = vk.VK_FORMAT_D32_SFLOAT
SHADOW_SIZE = 512  # texels along a face's edge
NEAR, FAR = 0.02, 200.0  # the shadow faces' depth range (the stored value is the distance)
FAR_AWAY = 3.0e38  # cleared distance: nothing in that direction casts a shadow
SHADOW_FAR_RADII = 20.0  # lib/shadows.glsl: a plane stores distances from this far back


def plane_basis(direction: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(right, up, f) of a directional light travelling along ``direction``, as
    lib/shadows.glsl's shadow_plane_basis builds them."""
    f = np.asarray(direction, dtype=np.float64)
    f = f / np.linalg.norm(f)
    helper = np.array([0.0, 1.0, 0.0]) if abs(f[1]) < 0.99 else np.array([1.0, 0.0, 0.0])
    r = np.cross(f, helper)
    r /= np.linalg.norm(r)
    return r, np.cross(r, f), f


def plane_view_proj(
    direction: np.ndarray, centre: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """A directional light's plane: the orthographic world → clip matrix over the sphere
    (``centre``, ``radius``), depth 0..1 along the light, and the point SHADOW_FAR_RADII
    radii back along it from which the plane stores distances."""
    r, u, f = plane_basis(direction)
    c = np.asarray(centre, dtype=np.float64)
    far = SHADOW_FAR_RADII * radius
    source = c - f * far
    m = np.zeros((4, 4))
    m[0, :3], m[0, 3] = r / radius, -float(r @ c) / radius
    m[1, :3], m[1, 3] = u / radius, -float(u @ c) / radius
    m[2, :3], m[2, 3] = f / (2 * radius), (-float(f @ source) - (far - radius)) / (2 * radius)
    m[3, 3] = 1.0
    return m, source


def bounding_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """The sphere about the bounding box of ``points`` (N, 3), a little larger."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    return 0.5 * (lo + hi), max(0.5 * float(np.linalg.norm(hi - lo)) * 1.02, 1e-3)


class ShadowMaps(Owner):
    """The shadow cubes of ``buffers``' scene, for ``lights`` (the positions of its
    shadow-casting point lights, in slot order), and the pass that renders them each frame
    with ``buffers``' draws (vertex layout ``vertex_layout``)."""

    def __init__(
        self,
        buffers: SceneBuffers,
        lights: Sequence[np.ndarray],
        vertex_layout: VertexLayout,
        size: int = SHADOW_SIZE,
        planes: Sequence[np.ndarray] = (),
        sphere: tuple[np.ndarray, float] = (np.zeros(3), 1.0),
    ) -> None:
        """``planes``: the directions of the shadow-casting directional lights (in slot
        order), over ``sphere`` (centre, radius)."""
        self.device: Device = buffers.device
        self.buffers = buffers
        self.lights = [np.asarray(p, dtype=np.float64) for p in lights]
        self.count = len(self.lights)
        self.planes = [np.asarray(d, dtype=np.float64) for d in planes]
        self.sphere = sphere
        # Cube slots: at least one (never drawn by a light) where only planes cast shadows,
        # the cube-array view needing six layers.
        self.cubes = self.count or (1 if self.planes else 0)
        self.size = size if self.cubes else 1
        self.sampler = self.own(Sampler(self.device, "nearest"))
        self.render_pass: RenderPass | None = None
        self.framebuffer: Framebuffer | None = None
        self.pipeline: GraphicsPipeline | None = None
        self.map_sets: list[DescriptorSet] = []
        # Cut-out materials: the alpha-tested pipeline, drawing with the scene's maps.
        maps = buffers.maps
        self.cutout = maps is not None and maps.alpha_mask
        if self.cubes:
            self._build(vertex_layout)
        else:
            self._build_placeholder()

    def _build(self, vertex_layout: VertexLayout) -> None:
        self.render_pass = self.own(
            RenderPass(
                self.device,
                [Attachment("shadow_maps", DISTANCE_FORMAT, clear=(FAR_AWAY,) * 4, then="sample")],
                depth=Attachment("shadow_depth", DEPTH_FORMAT, clear=1.0, then="none"),
            )
        )
        cube_layers = 6 * self.cubes
        layers = cube_layers + len(self.planes)
        self.framebuffer = self.own(
            Framebuffer(self.render_pass, self.size, self.size, layers=layers + (-layers) % 6)
        )
        self.image = self.framebuffer.images["shadow_maps"]
        self.view = self.image.create_view(
            vk.VK_IMAGE_VIEW_TYPE_CUBE_ARRAY, layer_count=cube_layers
        )
        self.plane_view = self.image.create_view(
            vk.VK_IMAGE_VIEW_TYPE_2D_ARRAY,
            base_layer=cube_layers if self.planes else 0,
            layer_count=max(len(self.planes), 1),
        )
        maps = self.buffers.maps
        spec: dict[str, int | float] = {}
        stages = ["shadow.vert", "shadow.frag"]
        if self.cutout:
            assert maps is not None
            spec = {"MATERIAL_MAPS": maps.mask, "ALPHA_MASK": 1}
            stages = ["shadow_cutout.vert", "shadow_cutout.frag"]
        self.pipeline = self.own(
            GraphicsPipeline(
                self.device,
                stages,
                self.render_pass.handle,
                GraphicsState(vertex=vertex_layout, cull_back=False, color_count=1, spec=spec),
            )
        )
        # Where the face's constants start: after DrawMaps in the cut-out stages (their SPIR-V).
        face_block = self.pipeline.layout.modules[0].reflection.block("pc")
        self.face_offset = face_block.struct.member("view_proj").offset
        if self.cutout:
            assert maps is not None
            self.map_sets = [self.own(ds) for ds in maps.descriptor_sets(self.pipeline.layout)]
        proj = cubemap.face_projection(NEAR, FAR)
        self._push: list[bytes] = []
        for slot, position in enumerate(self.lights):
            for face in range(6):
                view_proj = proj @ cubemap.face_view(position, face)
                block = np.zeros(20, np.float32)
                block[:16] = gl_matrix(view_proj)
                block[16:] = (*position, 6 * slot + face)
                self._push.append(block.tobytes())
        centre, radius = self.sphere
        for k, direction in enumerate(self.planes):
            view_proj, source = plane_view_proj(direction, centre, radius)
            block = np.zeros(20, np.float32)
            block[:16] = gl_matrix(view_proj)
            block[16:] = (*source, cube_layers + k)
            self._push.append(block.tobytes())

    def _build_placeholder(self) -> None:
        usage = vk.VK_IMAGE_USAGE_SAMPLED_BIT | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
        self.image = self.own(
            Image(
                self.device, 1, 1, DISTANCE_FORMAT, usage, layers=6, cube=True, name="shadow_maps"
            )
        )
        self.view = self.image.create_view(vk.VK_IMAGE_VIEW_TYPE_CUBE_ARRAY)
        self.plane_view = self.image.create_view(vk.VK_IMAGE_VIEW_TYPE_2D_ARRAY, layer_count=1)
        far = vk.VkClearColorValue(float32=[FAR_AWAY] * 4)
        run_once(
            self.device,
            [
                ClearPass("shadow_placeholder", [(self.image, far)]),
                LeavePass("to_shaders", [Use(self.image, "sampled")]),
            ],
        )

    def features(self) -> dict[str, int | float]:
        """The specialisation constants of lib/shadows.glsl (none without shadows)."""
        if not self.cubes:
            return {}
        out: dict[str, int | float] = {"SHADOWS": self.count, "SHADOW_SIZE": self.size}
        if self.planes:
            centre, radius = self.sphere
            out.update(
                SHADOW_PLANES=len(self.planes),
                SHADOW_CENTER_X=float(centre[0]),
                SHADOW_CENTER_Y=float(centre[1]),
                SHADOW_CENTER_Z=float(centre[2]),
                SHADOW_RADIUS=float(radius),
            )
        return out

    def passes(self) -> list[Pass]:
        """What a frame that shades the scene runs first: the shadow maps (none without)."""
        return [_ShadowPass(self)] if self.cubes else []

    def inputs(self) -> list[Image]:
        """The placeholder, which no pass writes (none with real shadow maps)."""
        return [self.image] if not self.cubes else []

    def use(self) -> Use:
        return Use(self.image, "sampled", format=DISTANCE_FORMAT)

    def bind(self, descriptors: DescriptorSet) -> None:
        """Write the cubes into ``descriptors``' ``shadow_maps`` binding, where it has one."""
        names = descriptors.layout.binding_names()
        for name, view in (("shadow_maps", self.view), ("shadow_planes", self.plane_view)):
            if name in names:
                descriptors.write_image(
                    name, view, layout_of("sampled", self.image), self.sampler.handle
                )


class _ShadowPass:
    """Every shadow cube's faces in one render pass: per face, push its matrix and layer
    and draw the scene."""

    queue = "graphics"
    name = label = "shadows"

    def __init__(self, maps: ShadowMaps) -> None:
        self.maps = maps
        assert maps.framebuffer is not None and maps.render_pass is not None
        self.clear_values = maps.render_pass.clear_values()

    def uses(self) -> list[Use]:
        assert self.maps.framebuffer is not None
        b = self.maps.buffers
        return [
            *self.maps.framebuffer.uses(),
            *(Use(buf, "vertex") for buf in (b.vertices, b.indices, b.instances)),
            *(b.maps.uses() if self.maps.cutout and b.maps is not None else []),
        ]

    def record(self, cmd: object) -> None:
        maps = self.maps
        assert maps.framebuffer is not None and maps.pipeline is not None
        layout = maps.pipeline.layout
        maps.framebuffer.begin(cmd, self.clear_values)
        maps.pipeline.bind(cmd)
        for block in maps._push:
            vk.vkCmdPushConstants(
                cmd,
                layout.handle,
                layout.push_stages,
                maps.face_offset,
                len(block),
                ffi.from_buffer(block),
            )
            if maps.cutout:  # each group's maps and DrawMaps, as the scene's passes draw
                maps.buffers.record_draws(cmd, layout, maps.map_sets)
            else:
                maps.buffers.record_draws(cmd)
        vk.vkCmdEndRenderPass(cmd)
