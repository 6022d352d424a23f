"""Path tracing (``technique="path"``): Monte Carlo solution of the rendering equation for
the same `Scene` the rasteriser draws, in a compute shader (glsl/path_trace.comp).

The host flattens the scene into world-space triangles, builds a BVH over them
(`vkrender.scene.bvh`) and uploads the tree, the triangles, their shading normals, each
instance's material and emission, the emissive triangles' power distribution and the
punctual lights. A prepared path frame records one dispatch per sample (rows split across
dispatches for large images); every `PreparedPath.run` adds ``samples`` samples to a
per-pixel running mean and second moment kept on the device, so ``frame.linear`` is the
estimate so far, ``frame.samples`` the count and ``frame.variance`` the variance of that
mean. Everything is checked before any GPU work: the options, the scene's emission, and the
buffers against the device's storage-buffer limit.

What the path tracer takes from a `Material`: its BRDF model and parameters and
``emission`` (texture maps, opacity and alpha cut-outs are not traced: their constant
factors are used). The scene's ``ambient`` is not added (the paths compute the light it
stands for); rays that leave the scene see its environment (constant or sky; none: black),
camera rays its background where it is one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import tonemap as tone
from ..color import encode_srgb8
from ..errors import ClosedError, LimitError, VkRenderError
from ..frame import Frame
from ..gpu import layouts
from ..gpu._vk import vk
from ..gpu.commands import CommandBuffer
from ..gpu.device import Device
from ..gpu.graph import FrameGraph, PassTimer, Use
from ..gpu.layouts import gl_matrix
from ..gpu.memory import Buffer
from ..gpu.passes import ComputePass, LeavePass
from ..gpu.pipelines import ComputePipeline, DescriptorSet
from ..scene import bvh
from ..scene.camera import Camera
from ..scene.lights import DirectionalLight, SpotLight
from ..scene.scene import Scene
from ..scene.transforms import normal_matrix
from .scene_buffers import (
    LIGHT_DIRECTIONAL,
    LIGHT_FEATURE_RANGE,
    LIGHT_POINT,
    LIGHT_SPOT,
    MATERIAL_DTYPE,
    pack_lights,
)

KERNEL = "path_trace.comp"
LOCAL = 8  # the kernel's work-group size, both axes
ROWS_PER_DISPATCH = 512
"""Image rows one dispatch traces: long dispatches risk the driver's watchdog."""
ALL_LIGHTS_UP_TO = 8
"""Scenes with at most this many punctual lights sample every one at each bounce; more,
and one light a bounce is picked uniformly."""
RUSSIAN_ROULETTE_FROM = 3
"""Paths may be ended at random (Russian roulette) from this bounce on."""
MAX_SAMPLES_PER_RUN = 4096
OUTPUT_FORMATS = ("rgba8", "rgba8_srgb", "rgba16f", "rgba32f")
"""Output formats whose display colour the path technique writes."""

NODE_DTYPE = layouts.register(
    "BvhNode",
    np.dtype([("lo", "<f4", 3), ("first", "<i4"), ("hi", "<f4", 3), ("count", "<i4")]),
    "NODE_DTYPE (vkrender.passes.path_tracing)",
)
TRIANGLE_DTYPE = layouts.register(
    "BvhTriangle",
    np.dtype([("v0", "<f4", 4), ("v1", "<f4", 4), ("v2", "<f4", 4)]),
    "TRIANGLE_DTYPE (vkrender.passes.path_tracing)",
)
SHADING_DTYPE = layouts.register(
    "TriangleShading",
    np.dtype([("n0", "<f4", 4), ("n1", "<f4", 4), ("n2", "<f4", 4)]),
    "SHADING_DTYPE (vkrender.passes.path_tracing)",
)
PATH_INSTANCE_DTYPE = layouts.register(
    "PathInstance",
    np.dtype([("material", MATERIAL_DTYPE), ("emission", "<f4", 4)]),
    "PATH_INSTANCE_DTYPE (vkrender.passes.path_tracing)",
)
EMITTER_DTYPE = layouts.register(
    "Emitter",
    np.dtype([("cdf", "<f4"), ("triangle", "<u4")]),
    "EMITTER_DTYPE (vkrender.passes.path_tracing)",
)
PARAMS_DTYPE = np.dtype(
    [
        ("inv_view_proj", "<f4", 16),
        ("size_seed", "<u4", 4),
        ("counts", "<u4", 4),
        ("options", "<u4", 4),
        ("background", "<f4", 4),
        ("env_radiance", "<f4", 4),
        ("zenith", "<f4", 4),
        ("horizon", "<f4", 4),
        ("ground", "<f4", 4),
        ("sun", "<f4", 4),
        ("sun_dir_cos", "<f4", 4),
    ]
)
ACCUM_DTYPE = np.dtype([("mean", "<f4", 4), ("m2", "<f4", 4)])
PUSH_DTYPE = np.dtype([("sample_index", "<u4"), ("row0", "<u4")])
ENV_KINDS = {None: 0, "constant": 1, "sky": 2}


@dataclass(frozen=True)
class PathOptions:
    """``samples`` per `PreparedPath.run` (1..MAX_SAMPLES_PER_RUN), ``bounces`` (≥ 1:
    1 is direct light only), ``seed`` (0..2³²−1): checked at construction."""

    samples: int = 16
    bounces: int = 8
    seed: int = 0

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("samples", 1, MAX_SAMPLES_PER_RUN),
            ("bounces", 1, 1024),
            ("seed", 0, 2**32 - 1),
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ValueError(f"path tracing {name} must be an integer, got {value!r}")
            if not lo <= value <= hi:
                raise ValueError(f"path tracing {name} must be in {lo}..{hi}, got {value!r}")
            object.__setattr__(self, name, int(value))


@dataclass
class PathScene:
    """A scene as the path tracer's arrays (host side, before any GPU work)."""

    nodes: np.ndarray
    triangles: np.ndarray
    shading: np.ndarray
    instances: np.ndarray
    emitters: np.ndarray
    lights: np.ndarray
    light_count: int
    depth: int
    emissive_power: float

    @classmethod
    def of(cls, scene: Scene) -> PathScene:
        """Flatten, build the BVH, and lay out every buffer of ``scene``."""
        if not scene.instances:
            raise ValueError("scene has no instances to render")
        env = scene.environment
        if env is not None and env.kind not in ENV_KINDS:
            raise ValueError(
                f"the path tracer lights scenes by constant and sky environments; "
                f"this scene's is {env.kind!r}"
            )
        world, owner, local = bvh.world_triangles(scene.instances)
        tree = bvh.build(world)
        if tree.depth > 64:
            raise LimitError(f"the BVH is {tree.depth} levels deep; traversal holds 64")
        order = tree.order
        nodes = np.zeros(tree.node_count, NODE_DTYPE)
        nodes["lo"], nodes["hi"] = tree.lo, tree.hi
        nodes["first"], nodes["count"] = tree.first, tree.count
        tris = np.zeros(order.size, TRIANGLE_DTYPE)
        wt = world[order]
        tris["v0"][:, :3], tris["v1"][:, :3], tris["v2"][:, :3] = wt[:, 0], wt[:, 1], wt[:, 2]
        shading = _shading(scene, owner[order], local[order])
        instances = np.zeros(len(scene.instances), PATH_INSTANCE_DTYPE)
        for k, inst in enumerate(scene.instances):
            mat, out = inst.material, instances[k]["material"]
            out["albedo"] = (*mat.albedo, mat.opacity)
            out["f0_shininess"] = (*mat.f0, mat.shininess)  # type: ignore[misc]
            out["params"] = (mat.roughness, mat.metallic, mat.model_id, mat.anisotropy)
            instances[k]["emission"] = (*mat.emission, 0.0)
        emitters, power = _emitters(scene, wt, owner[order], shading)
        lights = pack_lights(scene.lights)[: max(1, len(scene.lights))]
        return cls(
            nodes, tris, shading, instances, emitters, lights, len(scene.lights), tree.depth, power
        )

    def arrays(self) -> dict[str, np.ndarray]:
        """Binding name → contents."""
        return {
            "BvhNodes": self.nodes,
            "BvhTriangles": self.triangles,
            "Shading": self.shading,
            "PathInstances": self.instances,
            "Emitters": self.emitters,
            "PathLights": self.lights,
        }


def _shading(scene: Scene, owner: np.ndarray, local: np.ndarray) -> np.ndarray:
    """World vertex normals of each triangle (leaf order), n0.w its instance."""
    out = np.zeros(owner.size, SHADING_DTYPE)
    for k, inst in enumerate(scene.instances):
        rows = np.flatnonzero(owner == k)
        if rows.size == 0:
            continue
        mesh = inst.mesh
        nm = normal_matrix(inst.transform)
        n = mesh.normals.astype(np.float64) @ nm.T
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
        idx = mesh.indices[local[rows]]
        for j, name in enumerate(("n0", "n1", "n2")):
            out[name][rows, :3] = n[idx[:, j]]
    out["n0"][:, 3] = owner
    return out


def _emitters(
    scene: Scene, world: np.ndarray, owner: np.ndarray, shading: np.ndarray
) -> tuple[np.ndarray, float]:
    """The emissive triangles' cumulative distribution by power (area × luminance of L_e),
    and each one's density per area written into shading n1.w; the total power."""
    emission = np.array([inst.material.emission for inst in scene.instances], np.float64)
    lum = emission @ np.array([0.2126, 0.7152, 0.0722])
    lum = np.where(emission.max(axis=1) > 0, np.maximum(lum, 1e-12), 0.0)
    w = world.astype(np.float64)
    area = 0.5 * np.linalg.norm(np.cross(w[:, 1] - w[:, 0], w[:, 2] - w[:, 0]), axis=1)
    power = area * lum[owner]
    idx = np.flatnonzero(power > 0)
    if idx.size == 0:
        return np.zeros(1, EMITTER_DTYPE), 0.0
    total = float(power[idx].sum())
    out = np.zeros(idx.size, EMITTER_DTYPE)
    cdf = np.cumsum(power[idx]) / total
    cdf[-1] = 1.0
    out["cdf"], out["triangle"] = cdf, idx
    shading["n1"][idx, 3] = (power[idx] / total) / area[idx]
    return out, total


def storage_limit(device: Device) -> int:
    """The most bytes one storage buffer may hold on ``device`` (maxStorageBufferRange)."""
    return int(device.limits.maxStorageBufferRange)


def check_limits(device: Device, scene: Scene, width: int, height: int) -> None:
    """LimitError, before the BVH is built or anything allocated, when a buffer of the path
    tracer would exceed the device's storage-buffer range (its largest: the triangles, two
    BVH nodes a triangle at most, and the accumulation, 32 bytes a pixel) or all of them
    its heap."""
    limit = storage_limit(device)
    triangles = scene.triangle_count
    needs = {
        "triangle": triangles * TRIANGLE_DTYPE.itemsize,
        "shading": triangles * SHADING_DTYPE.itemsize,
        "BVH node": 2 * triangles * NODE_DTYPE.itemsize,
        "accumulation": width * height * ACCUM_DTYPE.itemsize,
    }
    for name, size in needs.items():
        if size > limit:
            what = f"{triangles} triangles" if name != "accumulation" else f"{width}x{height}"
            raise LimitError(
                f"path tracing {what}: its {name} buffer needs {size} bytes "
                f"({size / 2**20:.1f} MiB); {device.info.name} allows {limit} bytes in one "
                "storage buffer (maxStorageBufferRange)"
            )
    total = sum(needs.values())
    if total > device.heap_bytes:
        raise LimitError(
            f"path tracing needs {total / 2**20:.1f} MiB of buffers; the device heap holds "
            f"{device.heap_bytes / 2**20:.1f} MiB"
        )


def check_output(output_format: str) -> None:
    if output_format not in OUTPUT_FORMATS:
        raise ValueError(
            f"technique 'path' writes output formats {', '.join(OUTPUT_FORMATS)}; this "
            f"Renderer's is {output_format!r}"
        )


def trace_passes(
    pipeline: ComputePipeline,
    descriptors: DescriptorSet,
    reads: list[Buffer],
    updates: list[Buffer],
    width: int,
    height: int,
    samples: int,
) -> list[ComputePass]:
    """One compute pass per sample and band of rows: each reads the scene and updates the
    running mean the one before it wrote (the graph orders them)."""
    uses = [*(Use(b, "storage_read") for b in reads), *(Use(b, "storage") for b in updates)]
    gx = -(-width // LOCAL)
    passes = []
    push = np.zeros((), PUSH_DTYPE)
    for k in range(samples):
        for row0 in range(0, height, ROWS_PER_DISPATCH):
            push["sample_index"], push["row0"] = k, row0
            rows = min(ROWS_PER_DISPATCH, height - row0)
            passes.append(
                ComputePass(
                    f"path_trace_{k}_{row0}",
                    pipeline,
                    descriptors,
                    uses,
                    (gx, -(-rows // LOCAL), 1),
                    label="path_trace",
                    push=push.tobytes(),
                )
            )
    return passes


def scene_features(scene: Scene) -> dict[str, int | float]:
    """The specialisation constants that compile out the BRDF models and light kinds a
    scene does not use (lavapipe runs every branch a SIMD group may take)."""
    mask = 0
    for inst in scene.instances:
        mask |= 1 << inst.material.model_id
    kinds = 1 << LIGHT_POINT
    for light in scene.lights:
        kinds |= 1 << {DirectionalLight: LIGHT_DIRECTIONAL, SpotLight: LIGHT_SPOT}.get(
            type(light), LIGHT_POINT
        )
        if getattr(light, "range", None):
            kinds |= LIGHT_FEATURE_RANGE
    return {"BRDF_MODEL_MASK": mask, "LIGHT_FEATURES": kinds}


class PathTracer:
    """The kernel's pipeline for one set of scene features on one device (shared by the
    prepared path frames of such scenes)."""

    def __init__(self, device: Device, features: dict[str, int | float]) -> None:
        self.device = device
        self.pipeline = ComputePipeline(device, KERNEL, features)
        try:
            layout = self.pipeline.layout
            layout.check_block(
                "params", PARAMS_DTYPE, "PARAMS_DTYPE (vkrender.passes.path_tracing)"
            )
            layout.check_block("pc", PUSH_DTYPE, "PUSH_DTYPE (vkrender.passes.path_tracing)")
        except BaseException:
            self.pipeline.close()
            raise

    def close(self) -> None:
        self.pipeline.close()


def _display(mean: np.ndarray, output_format: str, tonemap: str, exposure: float) -> np.ndarray:
    """The display colour of linear radiance in ``output_format``, as the raster writes it:
    exposure and tone curve, then the exact sRGB encode (8-bit) or the float value."""
    shown = tone.apply(mean[..., :3], tonemap, exposure)
    h, w = mean.shape[:2]
    if output_format in ("rgba8", "rgba8_srgb"):
        out = np.empty((h, w, 4), np.uint8)
        out[..., :3], out[..., 3] = encode_srgb8(shown), 255
        return out
    dtype = np.float16 if output_format == "rgba16f" else np.float32
    out = np.ones((h, w, 4), dtype)
    out[..., :3] = shown
    return out


class PreparedPath:
    """A scene uploaded for path tracing and its run recorded once: each `run` adds
    ``options.samples`` samples a pixel; `frame` reads the estimate so far."""

    def __init__(self, renderer: Any, scene: Scene, camera: Camera, options: PathOptions) -> None:
        check_output(renderer.output.name)
        if renderer.msaa > 1:
            raise ValueError(
                f"technique 'path' anti-aliases by sampling each pixel's area; this Renderer "
                f"has msaa={renderer.msaa} (use msaa=1)"
            )
        self.renderer = renderer
        self.options = options
        self.width, self.height = renderer.width, renderer.height
        self.scene = scene
        device = renderer.device
        check_limits(device, scene, self.width, self.height)  # all before any GPU work
        host = PathScene.of(scene)
        arrays = host.arrays()
        pixels = self.width * self.height
        self.host = host
        self._closed = False
        self._ran = False
        self.samples = 0
        self.buffers: list[Buffer] = []
        features = scene_features(scene)
        key = "path_tracer:" + ",".join(f"{k}={v}" for k, v in sorted(features.items()))
        self.tracer = device.shared(key, lambda: PathTracer(device, features))
        storage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        try:
            self.scene_buffers = {
                name: Buffer.from_array(device, a, storage) for name, a in arrays.items()
            }
            self.buffers = list(self.scene_buffers.values())
            self.params = Buffer(device, PARAMS_DTYPE.itemsize, storage, name="path_params")
            self.accum = Buffer(device, pixels * ACCUM_DTYPE.itemsize, storage, name="path_accum")
            self.ray_count = Buffer(device, 4, storage, name="path_rays")
            self.buffers += [self.params, self.accum, self.ray_count]
            self._rays = self.ray_count.view(np.uint32, (1,))
            self._params = self.params.view(PARAMS_DTYPE, (1,))
            self._accum = self.accum.view(ACCUM_DTYPE, (self.height, self.width))
            self.descriptors = DescriptorSet(self.tracer.pipeline.layout)
            for name, buf in self.scene_buffers.items():
                self.descriptors.write_buffer(name, buf)
            self.descriptors.write_buffer("params", self.params)
            self.descriptors.write_buffer("Accumulation", self.accum)
            self.descriptors.write_buffer("RayCount", self.ray_count)
            self.set_camera(camera)
            self.timer = PassTimer(device)
            self.commands = CommandBuffer(device)
            passes = trace_passes(
                self.tracer.pipeline,
                self.descriptors,
                [*self.scene_buffers.values(), self.params],
                [self.accum, self.ray_count],
                self.width,
                self.height,
                options.samples,
            )
            done = LeavePass(
                "to_host", [Use(self.accum, "host_read"), Use(self.ray_count, "host_read")]
            )
            self.graph = FrameGraph(device, [*passes, done], inputs=self.buffers, timer=self.timer)
            self.graph.record(self.commands.begin())
            self.commands.end()
        except BaseException:
            self.close()
            raise
        renderer._prepared[id(self)] = self

    def _write_params(self, camera: Camera) -> None:
        scene, opt, p = self.scene, self.options, self._params
        w, h = self.width, self.height
        p["inv_view_proj"][0] = gl_matrix(np.linalg.inv(camera.view_projection(w / h)))
        p["size_seed"][0] = (w, h, opt.seed, 0)
        p["counts"][0] = (
            opt.bounces,
            self.host.light_count,
            _emitter_count(self.host),
            RUSSIAN_ROULETTE_FROM,
        )
        env = scene.environment
        kind = ENV_KINDS[env.kind if env is not None else None]
        p["options"][0] = (kind, int(env is not None and env.background), ALL_LIGHTS_UP_TO, 0)
        p["background"][0] = (*scene.background, 1.0)
        if env is not None:
            p["env_radiance"][0] = (*env.radiance, 0.0)
            for name in ("zenith", "horizon", "ground", "sun"):
                p[name][0] = (*getattr(env, name), 0.0)
            cos_r = math.cos(math.radians(env.sun_radius_deg)) if env.sun_radius_deg > 0 else 2.0
            p["sun_dir_cos"][0] = (*env.sun_direction, cos_r)

    def set_camera(self, camera: Camera) -> None:
        """Move the camera; the accumulated samples are discarded."""
        self._check_open()
        if not isinstance(camera, Camera):
            raise TypeError(f"camera must be a vkrender Camera, got {type(camera).__name__}")
        if getattr(self, "commands", None) is not None:
            self.commands.wait()
        self._write_params(camera)
        self.reset()

    def reset(self) -> None:
        """Discard the samples accumulated so far."""
        self._check_open()
        self._accum[...] = np.zeros((), ACCUM_DTYPE)
        self.samples = 0

    def run(self) -> None:
        """Trace ``options.samples`` more samples a pixel and wait for them."""
        self._check_open()
        self._params["size_seed"][0, 3] = self.samples
        self._rays[0] = 0
        self.commands.run()
        self.samples += self.options.samples
        self._ran = True

    def rays(self) -> int:
        """Rays the last run traced (camera, bounce and shadow rays): for rays/s."""
        self._check_ran("rays()")
        return int(self._rays[0])

    def gpu_ms(self) -> dict[str, float]:
        self._check_ran("gpu_ms()")
        return self.timer.read_ms()

    def frame(self, into: Frame | None = None) -> Frame:
        """The estimate so far: ``linear`` the mean radiance (alpha 1), ``variance`` (H, W, 3)
        the variance of that mean per channel, ``samples`` the count, ``color`` the display
        colour of the mean in the renderer's output format and tone curve."""
        self._check_ran("frame()")
        accum = self._accum
        mean = accum["mean"].copy()
        n = self.samples
        variance = accum["m2"][..., :3] / (n * max(n - 1, 1))
        r = self.renderer
        color = _display(mean, r.output.name, r.display.tonemap, r.display.exposure)
        frame = Frame(color=color, linear=mean, samples=n, variance=variance)
        frame.gpu_ms = self.gpu_ms()
        return frame

    def _check_open(self) -> None:
        if self._closed or self.renderer.device.closed:
            raise ClosedError(
                "this prepared frame is closed (or its Renderer is); prepare the scene again"
            )

    def _check_ran(self, what: str) -> None:
        self._check_open()
        if not self._ran:
            raise VkRenderError(f"{what} reads the results of a run: call run() first")

    def close(self) -> None:
        """Free the commands and buffers. Safe to call again."""
        if self._closed:
            return
        self._closed = True
        self.renderer._prepared.pop(id(self), None)
        for name in ("commands", "timer", "descriptors"):
            part = getattr(self, name, None)
            if part is not None:
                part.close()
        self._params = self._accum = self._rays = None  # type: ignore[assignment]
        for b in reversed(self.buffers):
            b.close()
        self.buffers = []

    def __enter__(self) -> PreparedPath:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _emitter_count(host: PathScene) -> int:
    return 0 if host.emissive_power <= 0 else int(host.emitters.size)
