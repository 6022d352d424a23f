"""Per-pixel outputs beside the colour (AOVs) for vision and data generation, each made
only when a frame names it (`RenderOptions.aovs`), so a frame without them records exactly
the work it did before.

- ``z_depth``: camera-space depth along the view axis in scene units, 0 where no surface
  (the OpenCV / pyrender depth map), from a depth buffer and the projection:
  perspective ``z = n f / (n + (1 − d) (f − n))`` (`Camera.linearize_depth` rearranged so
  nothing cancels near the far plane: float32 keeps the depth's precision), orthographic
  ``z = n + d (f − n)``, at the pixel centre. Alone in a one-sample forward frame: one D32F
  copy into the readback (8 MB at 1080p) and float32 numpy in place; otherwise written by
  the surface pass below.
- ``normals`` (world-space unit shading normals, after normal maps, 0 where no surface) and
  ``instance_ids`` (the place in ``scene.instances``, −1 where no surface) come from an
  octahedral RG16 normal and an R16 instance record per pixel: deferred frames' G-buffer;
  one-sample forward frames' own pass, which writes both as two more targets
  (`techniques.forward.ForwardAovTargets`, pipelines and targets made only for frames that
  ask); forward frames with MSAA, transparent instances or occlusion culling draw the
  deferred technique's G-buffer pass after their own (one more geometry pass, without
  lighting). The background is told apart by the depth, which every surface writes.
- One compute pass (`SurfaceAovs`, glsl/aov_surfaces.comp) makes those of the three asked
  straight into a host-visible buffer: z_depth float32, the decoded unit normals as three
  float32, the ids as int32 mapped through `SceneBuffers.scene_index` with −1 written on
  the device; the host copies each out once (no image copy, decode, cast or mask there:
  the host's float64 decode of the normals once took 1.7 s a 1080p frame).
  Transparent instances are not drawn into these targets: these outputs show what is
  behind them. Flat shading's normals in a forward frame are the face normals it lights
  with; the G-buffer pass interpolates the vertex normals.
- ``alpha``: the display colour's alpha as float32 coverage, with a transparent background
  (`Renderer(background="transparent")`): 0 exactly on background pixels, 1 on covered
  ones, the fraction of samples covered on multisampled edges. It costs nothing: the
  clear values change, not the work.

Each AOV a technique or renderer cannot give is refused by `check_aovs` before GPU work.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol

import numpy as np

from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Pass, Resource, Use, layout_of
from ..gpu.memory import Buffer, Image
from ..gpu.ownership import Owner
from ..gpu.passes import ComputePass, LeavePass
from ..gpu.pipelines import (
    ComputePipeline,
    DescriptorSet,
    GraphicsPipeline,
    PipelineCache,
    SpecValues,
)
from ..gpu.readback import Readback
from ..gpu.samplers import Sampler
from ..gpu_scene.material_maps import MAP_FEATURES
from ..gpu_scene.prepared import PreparedScene
from ..gpu_scene.view import ViewBuffer
from ..options import RenderOptions, SampleCount, Technique
from ..scene.camera import Camera
from .deferred import DeferredPass
from .display import Display
from .gbuffer import MAX_INSTANCES
from .scene_pass import ScenePass, bind_scene


class Renderer(Protocol):
    """What the AOVs read of the `vkrender.Renderer` whose frame they belong to (a
    protocol: the techniques sit below the renderer)."""

    device: Device
    msaa: SampleCount
    display: Display

    def _pass(self, technique: Technique) -> object: ...


SURFACE_AOVS = ("normals", "instance_ids")
"""The AOVs read from a G-buffer or a forward pass's AOV targets."""


def check_aovs(renderer: Renderer, options: RenderOptions, instance_count: int) -> None:
    """ValueError for an AOV this renderer or technique cannot give, before GPU work."""
    if "alpha" in options.aovs and not renderer.display.transparent:
        raise ValueError(
            "the alpha AOV is the coverage over a transparent background; this Renderer "
            "draws the scene's background (use Renderer(..., background='transparent'))"
        )
    if "instance_ids" in options.aovs and instance_count > MAX_INSTANCES:
        raise ValueError(
            f"instance_ids are stored in 16 bits: at most {MAX_INSTANCES} instances, the "
            f"scene has {instance_count}"
        )


class SurfacePass(Owner):
    """The G-buffer of a forward frame that cannot write its surface AOVs itself (MSAA,
    transparent instances, occlusion culling: `techniques.forward.writes_aovs`): the
    deferred technique's G-buffer pass (its pipelines and targets) after the forward draws."""

    def __init__(self, deferred: DeferredPass, buffers: PreparedScene, view: ViewBuffer) -> None:
        gbuffer = deferred.gbuffer
        mask = buffers.maps.mask if buffers.maps is not None else 0
        self.framebuffer = gbuffer.framebuffer_for(mask)
        pipeline: GraphicsPipeline = gbuffer.pipeline
        if buffers.maps is not None:
            features = {k: v for k, v in buffers.features.items() if k in MAP_FEATURES}
            pipeline = gbuffer.textured.borrow(self, PipelineCache.key("textured", features))
        self.descriptors = self.own(DescriptorSet(pipeline.layout))
        bind_scene(self.descriptors, buffers, view)
        map_sets = buffers.maps.descriptor_sets(pipeline.layout) if buffers.maps else []
        for ds in map_sets:
            self.own(ds)
        self.pass_ = ScenePass(
            "aov_gbuffer",
            self.framebuffer,
            pipeline,
            self.descriptors,
            buffers,
            view,
            map_sets=map_sets,
        )

    def images(self) -> list[Image]:
        """What the surface AOVs are decoded from: normal, instance and depth."""
        imgs = self.framebuffer.images
        return [imgs["normal"], imgs["instance"], imgs["depth"]]


AOV_GROUP = 64  # glsl/aov_surfaces.comp's workgroup: 64 invocations of four pixels each
MAX_GROUPS_X = 4096  # the dispatch's rows of groups, within every device's 65535
SURFACE_WORDS = {"z_depth": 1, "normals": 3, "instance_ids": 1}
"""The 32-bit words a pixel of each AOV the surface pass writes takes."""


class SurfaceAovs(Owner):
    """The frame's z_depth, normals and instance ids (those asked) made by one compute pass
    (glsl/aov_surfaces.comp) from a depth, an octahedral normal and an instance-record
    target, written into one host-visible buffer: the host copies each out once, with
    nothing to decode, convert or mask."""

    def __init__(
        self,
        device: Device,
        aovs: tuple[str, ...],
        images: tuple[Image, Image, Image],
        view: ViewBuffer,
        scene_index: np.ndarray,
    ) -> None:
        """``images``: depth, normal, instance, one sample a pixel."""
        depth, normal, instance = images
        self.shape = (depth.height, depth.width)
        pixels = depth.width * depth.height
        quads = -(-pixels // 4)  # the shader makes four pixels at a time, whole uvec4s
        self.offsets: dict[str, int] = {}
        words = 0
        for name, size in SURFACE_WORDS.items():
            if name in aovs:
                self.offsets[name] = words
                words += size * 4 * quads
        storage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        self.buffer = self.own(Buffer(device, 4 * words, storage, name="aovs"))
        index = np.ascontiguousarray(scene_index, dtype=np.int32)
        self.index = self.own(Buffer.from_array(device, index, storage, name="scene_index"))
        spec: SpecValues = {
            "AOV_Z": self.offsets.get("z_depth", -1),
            "AOV_NORMALS": self.offsets.get("normals", -1),
            "AOV_IDS": self.offsets.get("instance_ids", -1),
            "AOV_REMAP": int(not np.array_equal(index, np.arange(len(index)))),
        }
        self.pipeline = self.own(ComputePipeline(device, "aov_surfaces.comp", spec))
        self.sampler = self.own(Sampler(device, "nearest"))
        self.descriptors = self.own(DescriptorSet(self.pipeline.layout))
        for binding, img in zip(("g_depth", "g_normal", "g_instance"), images, strict=True):
            self.descriptors.write_image(
                binding, img.view, layout_of("sampled", img), self.sampler.handle
            )
        self.descriptors.write_buffer("view", view.buffer)
        self.descriptors.write_buffer("SceneIndex", self.index)
        self.descriptors.write_buffer("Aovs", self.buffer)
        needed = -(-quads // AOV_GROUP)
        groups = (min(needed, MAX_GROUPS_X), -(-needed // MAX_GROUPS_X), 1)
        self.pass_ = ComputePass(
            "aov_surfaces",
            self.pipeline,
            self.descriptors,
            [
                *(Use(img, "sampled") for img in dict.fromkeys(images)),
                Use(view.buffer, "uniform"),
                Use(self.index, "storage_read"),
                Use(self.buffer, "storage_write"),
            ],
            groups=groups,
        )

    def passes(self) -> list[Pass]:
        """The compute pass, then the host's read of its buffer."""
        return [self.pass_, LeavePass("aov_host", [Use(self.buffer, "host_read")])]

    def read(self, name: str, into: object = None) -> np.ndarray:
        """AOV ``name`` copied out of the mapped buffer once: into ``into`` where it is an
        array of its shape and type (an earlier frame's), else into a new array."""
        h, w = self.shape
        dtype = np.int32 if name == "instance_ids" else np.float32
        shape = (h, w, 3) if name == "normals" else (h, w)
        view = self.buffer.view(dtype, shape, offset=4 * self.offsets[name])
        if isinstance(into, np.ndarray) and into.shape == shape and into.dtype == dtype:
            np.copyto(into, view)
            return into
        return view.copy()


class AovOutputs(Owner):
    """The passes and readbacks of one prepared frame's AOVs, and their decoding."""

    def __init__(
        self,
        renderer: Renderer,
        options: RenderOptions,
        buffers: PreparedScene,
        view: ViewBuffer,
        depth: Image,
        gbuffer: dict[str, Image] | None,
    ) -> None:
        """``depth``: the technique's frame depth (resolved with MSAA); ``gbuffer``: the
        ``normal``, ``instance`` and ``depth`` targets the technique wrote (the deferred
        G-buffer, a forward pass's AOV targets), None for a forward frame without them."""
        self.aovs = options.aovs
        self.names = tuple(inst.name for inst in buffers.scene.instances)
        self.surface: SurfacePass | None = None
        self.surfaces: SurfaceAovs | None = None
        self.depth_readback: Readback | None = None
        device = renderer.device
        # Multisampled depth is the nearest sample's: z_depth takes the pixel centre's,
        # from the one-sample G-buffer pass, like the normals and ids. One-sample forward
        # frames asking z_depth alone linearise their own depth on the host.
        surfaces = any(a in SURFACE_AOVS for a in self.aovs) or (
            "z_depth" in self.aovs and (renderer.msaa > 1 or gbuffer is not None)
        )
        if "z_depth" in self.aovs and not surfaces:
            self.depth_readback = self.own(Readback(device, [depth]))
        if surfaces:
            if gbuffer is None:
                deferred = renderer._pass("deferred")
                assert isinstance(deferred, DeferredPass)
                self.surface = self.own(SurfacePass(deferred, buffers, view))
                normal, instance, gdepth = self.surface.images()
            else:
                normal, instance, gdepth = gbuffer["normal"], gbuffer["instance"], gbuffer["depth"]
            wanted = tuple(a for a in self.aovs if a in SURFACE_WORDS)
            self.surfaces = self.own(
                SurfaceAovs(device, wanted, (gdepth, normal, instance), view, buffers.scene_index)
            )

    def passes(self) -> list[Pass]:
        """After the technique's passes: the forward frame's G-buffer pass, the AOVs' pass
        and copies."""
        passes: list[Pass] = [self.surface.pass_] if self.surface is not None else []
        if self.surfaces is not None:
            passes += self.surfaces.passes()
        if self.depth_readback is not None:
            passes += self.depth_readback.passes()
        return passes

    def inputs(self) -> list[Resource]:
        """What the host writes for these passes: the record-to-instance map."""
        return [self.surfaces.index] if self.surfaces is not None else []

    def decode(
        self, camera: Camera, color: np.ndarray, into: Mapping[str, object] | None = None
    ) -> dict[str, np.ndarray]:
        """The AOVs of the last run by Frame field name: new arrays, or for the surface
        AOVs the arrays of ``into`` (an earlier Frame's fields) written over, so a loop of
        frames allocates none for them."""
        into = into or {}
        out: dict[str, np.ndarray] = {}
        if self.depth_readback is not None:
            out["z_depth"] = z_depth(self.depth_readback.view("depth")[:, :, 0], camera)
        if self.surfaces is not None:
            for name in self.surfaces.offsets:
                out[name] = self.surfaces.read(name, into.get(name))
        if "alpha" in self.aovs:
            out["alpha"] = coverage(color)
        return out


def z_depth(depth: np.ndarray, camera: Camera) -> np.ndarray:
    """float32 (h, w) view-axis depth in scene units from Vulkan depth, 0 where it is 1
    (no surface): the projection's depth mapping inverted (`Camera.linearize_depth`), in
    float32 in place. Perspective as ``n f / (n + (1 − d) (f − n))``: 1 − d is exact for
    d in [0.5, 1], so nothing cancels near the far plane (glsl/aov_surfaces.comp's form)."""
    n, f = np.float32(camera.near), np.float32(camera.far)
    if camera.ortho_height is not None:
        z = np.multiply(depth, f - n)
        z += n
    else:
        z = np.subtract(np.float32(1.0), depth)
        z *= f - n
        z += n
        np.divide(n * f, z, out=z)
    z[depth >= 1.0] = 0.0
    return z


def coverage(color: np.ndarray) -> np.ndarray:
    """float32 (h, w) alpha of a display image in [0, 1] (its integer range normalised)."""
    a = np.asarray(color)[:, :, 3]
    if a.dtype.kind == "u":
        return (a / np.float32(np.iinfo(a.dtype).max)).astype(np.float32)
    return a.astype(np.float32)
