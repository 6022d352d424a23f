"""Path tracing (``technique="path"``): Monte Carlo solution of the rendering equation for
the same `Scene` the rasteriser draws, in a compute shader (glsl/path_trace.comp).

The scene's triangles, BVH, materials, emitters and lights are storage buffers
(`vkrender.gpu_scene.path_scene`). A `PathBinding` adds the kernel's parameters, a
per-pixel running mean and second moment and a ray counter, and records one dispatch per
sample (rows split across dispatches for large images): every run of its passes adds
``samples`` samples to the running mean (`vkrender.prepared.PreparedPath`).

What the path tracer takes from a `Material`: its BRDF model and parameters and
``emission`` (texture maps, opacity and alpha cut-outs are not traced: their constant
factors are used). The scene's ``ambient`` is not added (the paths compute the light it
stands for); rays that leave the scene see its environment (constant or sky; none: black),
camera rays its background where it is one.
"""

from __future__ import annotations

import math

import numpy as np

from .. import tonemap as tone
from ..color import encode_srgb8
from ..gpu import layouts
from ..gpu._vk import vk
from ..gpu.device import Device
from ..gpu.graph import Use
from ..gpu.layouts import gl_matrix
from ..gpu.memory import Buffer
from ..gpu.ownership import Owner
from ..gpu.passes import ComputePass, LeavePass
from ..gpu.pipelines import ComputePipeline, DescriptorSet
from ..gpu_scene.path_scene import ACCUM_BYTES, ENV_KINDS, PathSceneBuffers
from ..gpu_scene.scene_buffers import (
    LIGHT_DIRECTIONAL,
    LIGHT_FEATURE_RANGE,
    LIGHT_POINT,
    LIGHT_SPOT,
)
from ..options import Tonemap
from ..scene.camera import Camera
from ..scene.lights import DirectionalLight, SpotLight
from ..scene.scene import Scene

KERNEL = "path_trace.comp"
LOCAL = 8  # the kernel's work-group size, both axes
ROWS_PER_DISPATCH = 512
"""Image rows one dispatch traces: long dispatches risk the driver's watchdog."""
ALL_LIGHTS_UP_TO = 8
"""Scenes with at most this many punctual lights sample every one at each bounce; more,
and one light a bounce is picked uniformly."""
RUSSIAN_ROULETTE_FROM = 3
"""Paths may be ended at random (Russian roulette) from this bounce on."""
OUTPUT_FORMATS = ("rgba8", "rgba8_srgb", "rgba16f", "rgba32f")
"""Output formats whose display colour the path technique writes."""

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
assert ACCUM_DTYPE.itemsize == ACCUM_BYTES
# The kernel's push constants, checked against its SPIR-V when the pipeline is built.
PUSH_DTYPE = layouts.register_push(
    KERNEL,
    [("sample_index", "<u4"), ("row0", "<u4")],
    "PUSH_DTYPE (vkrender.techniques.path_tracing)",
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


class PathTracer(Owner):
    """The kernel's pipeline for one set of scene features on one device (shared by the
    prepared path frames of such scenes: `tracer`)."""

    def __init__(self, device: Device, features: dict[str, int | float]) -> None:
        self.device = device
        self.pipeline = self.own(ComputePipeline(device, KERNEL, features))
        layout = self.pipeline.layout
        layout.check_block(
            "params", PARAMS_DTYPE, "PARAMS_DTYPE (vkrender.techniques.path_tracing)"
        )


def tracer(device: Device, scene: Scene) -> PathTracer:
    """The device's shared `PathTracer` for ``scene``'s features (made on first use)."""
    features = scene_features(scene)
    key = "path_tracer:" + ",".join(f"{k}={v}" for k, v in sorted(features.items()))
    return device.shared(key, lambda: PathTracer(device, features))


class PathBinding(Owner):
    """A `PathSceneBuffers` bound to the kernel with its parameters, accumulation (the
    running mean and second moment a pixel, ``width`` × ``height``) and ray counter; `passes`
    trace ``samples`` samples a pixel and leave the results to the host."""

    def __init__(
        self, device: Device, scene: PathSceneBuffers, tracer: PathTracer, width: int, height: int
    ) -> None:
        self.scene = scene
        self.tracer = tracer
        self.width, self.height = width, height
        storage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        self.params = self.own(Buffer(device, PARAMS_DTYPE.itemsize, storage, name="path_params"))
        self.accum = self.own(
            Buffer(device, width * height * ACCUM_DTYPE.itemsize, storage, name="path_accum")
        )
        self.ray_count = self.own(Buffer(device, 4, storage, name="path_rays"))
        self._params = self.params.view(PARAMS_DTYPE, (1,))
        self.accumulation = self.accum.view(ACCUM_DTYPE, (height, width))
        self.rays = self.ray_count.view(np.uint32, (1,))
        self.defer(self._unmap)
        self.descriptors = self.own(DescriptorSet(tracer.pipeline.layout))
        for name, buf in scene.buffers.items():
            self.descriptors.write_buffer(name, buf)
        self.descriptors.write_buffer("params", self.params)
        self.descriptors.write_buffer("Accumulation", self.accum)
        self.descriptors.write_buffer("RayCount", self.ray_count)

    def _unmap(self) -> None:
        """Drop the views of the mapped buffers before the buffers go."""
        self._params = self.accumulation = self.rays = None  # type: ignore[assignment]

    def inputs(self) -> list[Buffer]:
        """What the host writes: the scene's buffers, the parameters, the accumulation
        (cleared by `reset`) and the ray counter."""
        return [*self.scene.buffers.values(), self.params, self.accum, self.ray_count]

    def passes(self, samples: int) -> list[ComputePass | LeavePass]:
        """The dispatches of ``samples`` samples, then the hand-over to the host."""
        passes: list[ComputePass | LeavePass] = list(
            trace_passes(
                self.tracer.pipeline,
                self.descriptors,
                [*self.scene.buffers.values(), self.params],
                [self.accum, self.ray_count],
                self.width,
                self.height,
                samples,
            )
        )
        done = LeavePass(
            "to_host", [Use(self.accum, "host_read"), Use(self.ray_count, "host_read")]
        )
        return [*passes, done]

    def reset(self) -> None:
        """Discard the samples accumulated so far."""
        self.accumulation[...] = np.zeros((), ACCUM_DTYPE)

    def start_run(self, samples_so_far: int) -> None:
        """Before a run: its first sample's index (for the random streams), rays counted
        from 0."""
        self._params["size_seed"][0, 3] = samples_so_far
        self.rays[0] = 0

    def write_params(
        self, scene: Scene, camera: Camera, width: int, height: int, bounces: int, seed: int
    ) -> None:
        """The kernel's parameters for ``camera`` at ``width`` × ``height``."""
        p = self._params
        w, h = width, height
        p["inv_view_proj"][0] = gl_matrix(np.linalg.inv(camera.view_projection(w / h)))
        p["size_seed"][0] = (w, h, seed, 0)
        p["counts"][0] = (
            bounces,
            self.scene.host.light_count,
            self.scene.emitter_count,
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


def display_colour(
    mean: np.ndarray, output_format: str, tonemap: Tonemap, exposure: float
) -> np.ndarray:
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
