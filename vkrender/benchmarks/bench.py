"""The benchmark: ``python -m vkrender.benchmarks.bench`` / ``make bench`` / ``vkrender
bench``.

Runs the standard workload ``spheres-1080p`` (SPEC §9) in the variants forward, deferred,
forward+readback, deferred+readback, then micro-benchmarks (tiled vs brute-force deferred
lighting with 256 and 1024 ranged lights at ``--culling-size``; readback against a plain
numpy copy; BRDF evaluator throughput on 2^20 samples; the depth pyramid built both ways at
``--hiz-sizes`` against a GPU copy of the same depth; ``occluded-city`` with and without
occlusion culling at ``--occlusion-size``; the cube-map methods on ``cube-room``; upload +
mips of a 4096² RGBA8 texture against a numpy copy, and ``spheres-1080p-textured`` against
the untextured workload; forward with each MSAA count the device offers against one sample a
pixel; ``--batch-frames`` frames of ``--batch-size`` rendered sequentially against
``vkrender batch`` on two one-CPU Ray workers, each a whole command in its own process,
`vkrender.benchmarks.batch_benchmark`). Each result is a warm-up, then ``--frames`` timed
frames of a command buffer recorded once, reported as one JSON line; a table follows.
``--peer moderngl`` renders the same workload with moderngl on llvmpipe (OpenGL) in a
separate process that never loads Vulkan (`vkrender.benchmarks.peers.process`) and prints
vkrender/peer ratios and how much the images differ; for each variant one peer process runs
half of its frames just before ours and another the other half just after.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..frame import Frame
from ..io.images import save_png
from ..options import CULLING_MODES, TECHNIQUES
from ..prepared import PreparedFrame
from ..renderer import Renderer
from ..scene.camera import Camera
from ..scene.scene import Scene
from ..scene.workloads import SPHERES_1080P_SIZE, spheres_1080p
from ..techniques.deferred import DeferredPass
from .batch_benchmark import SCENES as BATCH_SCENES
from .batch_benchmark import bench_batch
from .peers.process import PeerProcessError, combine, run_peer

VARIANTS = (*TECHNIQUES, *(f"{t}+readback" for t in TECHNIQUES))
MICRO = (
    "readback-copy",
    "culling",
    "cubemap",
    "brdf",
    "hiz",
    "occlusion",
    "textures",
    "shadows",
    "ibl",
    "msaa",
    "batch",
)


def _stats(samples_ms: list[float]) -> dict[str, float]:
    return {
        "ms_median": round(statistics.median(samples_ms), 3),
        "ms_min": round(min(samples_ms), 3),
        "ms_max": round(max(samples_ms), 3),
    }


def time_frames(
    step: Callable[[], object],
    frames: int,
    warmup: int,
    gpu: Callable[[], dict[str, float]] | None = None,
) -> dict[str, Any]:
    """Wall time, Python-thread CPU time and per-pass GPU time of ``frames`` calls."""
    for _ in range(warmup):
        step()
    wall: list[float] = []
    cpu: list[float] = []
    passes: dict[str, list[float]] = {}
    for _ in range(frames):
        c0, t0 = time.thread_time(), time.perf_counter()
        step()
        wall.append((time.perf_counter() - t0) * 1e3)
        cpu.append((time.thread_time() - c0) * 1e3)
        for name, ms in (gpu() if gpu else {}).items():
            passes.setdefault(name, []).append(ms)
    out: dict[str, Any] = dict(_stats(wall))
    out["frames"] = frames
    out["gpu_ms"] = {k: round(statistics.median(v), 3) for k, v in passes.items()}
    out["python_cpu_ms"] = round(statistics.median(cpu), 3)
    return out


def bench_variant(
    renderer: Renderer,
    scene: Scene,
    camera: Camera,
    variant: str,
    frames: int,
    warmup: int,
    bake_lights: bool = True,
) -> tuple[dict, Frame | None]:
    technique, _, rb = variant.partition("+")
    prepared: PreparedFrame = renderer.prepare(
        scene,
        camera,
        technique=technique,
        readback="color" if rb else False,
        bake_lights=bake_lights,
    )
    try:
        last = None
        if rb:
            prepared.run()
            last = prepared.frame()

            def step() -> None:
                prepared.run()
                prepared.frame(into=last)
        else:
            step = prepared.run
        result = time_frames(step, frames, warmup, prepared.gpu_ms)
        if last is None:
            prepared.commands.wait()
        features = prepared.buffers.features
        result["specialised"] = {
            "baked_lights": int(features.get("BAKED_LIGHTS", 0)),
            "shared_material": bool(features.get("SHARED_MATERIAL", 0)),
        }
        result.update(_lit_tiles(prepared))
        return result, last
    finally:
        prepared.close()


def bench_readback_copy(renderer: Renderer, scene: Scene, camera: Camera, frames: int) -> dict:
    """Host side of readback: copying the mapped RGBA8 frame out vs a numpy-to-numpy copy.

    The two copies alternate, one of each a frame, so both see the same machine state (timed
    one after the other, a sub-millisecond copy drifted by up to a third between them)."""
    prepared = renderer.prepare(scene, camera, readback="color")
    try:
        prepared.run()
        readback = prepared.readback
        assert readback is not None  # prepared with readback="color"
        mapped = readback.view("color")
        dst = np.empty_like(mapped)
        src = mapped.copy()
        t_map, t_np = [], []
        for i in range(frames + 2):  # two warm-up rounds
            t0 = time.perf_counter()
            np.copyto(dst, mapped)
            t1 = time.perf_counter()
            np.copyto(dst, src)
            t2 = time.perf_counter()
            if i >= 2:
                t_map.append((t1 - t0) * 1e3)
                t_np.append((t2 - t1) * 1e3)
    finally:
        prepared.close()
    ms_map, ms_np = statistics.median(t_map), statistics.median(t_np)
    return {
        "mapped_copy_ms": round(ms_map, 3),
        "numpy_copy_ms": round(ms_np, 3),
        "ratio": round(ms_map / max(ms_np, 1e-9), 3),
        "bytes": int(dst.nbytes),
        "frames": frames,
    }


def bench_cubemap(size: int, frames: int, warmup: int, device: str | None) -> list[dict]:
    """`cube_room` into six ``size``² faces by every cube-map method, each as a ratio to
    ``six_passes``; a method the driver renders wrong is reported as refused."""
    from ..errors import FormatError
    from ..options import CUBE_METHODS
    from ..scene.workloads import cube_room

    scene, centre = cube_room()
    rows: list[dict] = []
    with Renderer(size, size, device=device) as r:
        for method in CUBE_METHODS:
            row = {
                "workload": "cube-room",
                "variant": method,
                "width": size,
                "height": size,
                "faces": 6,
                "triangles": scene.triangle_count,
                "lights": len(scene.lights),
            }
            try:
                p = r.prepare_cubemap(scene, centre, size, method=method)
            except FormatError as e:
                rows.append({**row, "refused": str(e)})
                continue
            try:
                rows.append({**row, **time_frames(p.run, frames, warmup, p.gpu_ms)})
            finally:
                p.close()
    base = next(r for r in rows if r["variant"] == "six_passes")
    for row in rows:
        if "ms_median" in row:
            row["vs_six_passes"] = round(row["ms_median"] / base["ms_median"], 3)
    return rows


def _lit_tiles(prepared: PreparedFrame) -> dict[str, float]:
    """The fraction of tiles a deferred frame lit, where it lights tiles (culled lights);
    the full-screen lighting pass has no tile list."""
    pass_ = prepared.pass_
    if not isinstance(pass_, DeferredPass) or not getattr(prepared.binding, "cull", False):
        return {}
    return {"lit_tiles": round(pass_.lit_tiles() / pass_.tile_count, 3)}


def bench_texture_upload(renderer: Renderer, frames: int, size: int = 4096) -> dict:
    """Upload + GPU mip generation of a ``size``² RGBA8 sRGB texture against a numpy copy of
    the same bytes, alternated (one of each a round, after a warm-up round), medians.

    Timed per upload, as `vkrender.gpu_scene.textures.upload` does it: a new `GpuTexture`
    (image and level views; its staging buffer: the pixels' own pages imported, or a copy
    where the device cannot import them) and its frame recorded, submitted and waited for
    (fence) with every level made and left sampled. The compute kernels are built once
    beforehand, as a renderer holds them. Where the time goes: ``create_ms`` (the
    `GpuTexture`), ``run_ms`` (record, submit, wait, free the staging), ``gpu_ms`` (GPU
    timestamps: ``upload`` the copy into mip 0, ``mipmaps`` every other level) and
    ``host_ms`` (the total less the GPU's part). ``import``: whether the pixels were read
    in place."""
    from ..gpu.graph import PassTimer
    from ..gpu.host_memory import HostBuffer
    from ..gpu_scene.textures import GpuTexture, TextureKernels
    from ..scene.texture import Texture

    device = renderer.device
    rng = np.random.default_rng(1)
    pixels = rng.integers(0, 256, (size, size, 4), dtype=np.uint8)
    texture = Texture(pixels, srgb=True, name="bench texture")
    dst = np.empty_like(pixels)
    rounds: dict[str, list[float]] = {}
    imported = False
    timer = PassTimer(device)
    try:
        with TextureKernels(device) as kernels:
            for i in range(frames + 1):  # one warm-up round
                t0 = time.perf_counter()
                gpu = GpuTexture(device, texture, kernels)
                try:
                    t1 = time.perf_counter()
                    imported = isinstance(gpu.staging, HostBuffer)
                    gpu.upload(timer)
                    t2 = time.perf_counter()
                finally:
                    gpu.close()
                t3 = time.perf_counter()
                np.copyto(dst, pixels)
                t4 = time.perf_counter()
                if i >= 1:
                    gpu_ms = timer.read_ms()
                    sample = {
                        "upload_mips": (t2 - t0) * 1e3,
                        "numpy_copy": (t4 - t3) * 1e3,
                        "create": (t1 - t0) * 1e3,
                        "run": (t2 - t1) * 1e3,
                        "host": (t2 - t0) * 1e3 - sum(gpu_ms.values()),
                        **{f"gpu_{k}": v for k, v in gpu_ms.items()},
                    }
                    for key, ms in sample.items():
                        rounds.setdefault(key, []).append(ms)
    finally:
        timer.close()
    med = {key: round(statistics.median(v), 3) for key, v in rounds.items()}
    return {
        "upload_mips_ms": med["upload_mips"],
        "numpy_copy_ms": med["numpy_copy"],
        "ratio": round(med["upload_mips"] / max(med["numpy_copy"], 1e-9), 3),
        "create_ms": med["create"],
        "run_ms": med["run"],
        "host_ms": med["host"],
        "gpu_ms": {k[4:]: v for k, v in med.items() if k.startswith("gpu_")},
        "import": imported,
        "bytes": int(pixels.nbytes),
        "levels": texture.levels,
        "frames": frames,
    }


def _alternated(
    renderer: Renderer,
    base: Scene,
    other: Scene,
    camera: Camera,
    technique: str,
    frames: int,
    warmup: int,
    other_renderer: Renderer | None = None,
) -> dict[str, Any]:
    """``other``'s frames timed against ``base``'s, both prepared and alternating (one of
    each a round), so a drift of the shared machine's speed weighs on both alike:
    ``other``'s statistics, and ``base_ms_median``. ``other_renderer``: render ``other``
    with that renderer (another setting of the same size) instead."""
    plain = renderer.prepare(base, camera, technique=technique, readback=False)
    try:
        variant = (other_renderer or renderer).prepare(
            other, camera, technique=technique, readback=False
        )
        try:
            t_plain: list[float] = []
            t_other: list[float] = []
            cpu: list[float] = []
            gpu: dict[str, list[float]] = {}
            for i in range(warmup + frames):
                t0 = time.perf_counter()
                plain.run()
                t1, c1 = time.perf_counter(), time.thread_time()
                variant.run()
                t2, c2 = time.perf_counter(), time.thread_time()
                if i >= warmup:
                    t_plain.append((t1 - t0) * 1e3)
                    t_other.append((t2 - t1) * 1e3)
                    cpu.append((c2 - c1) * 1e3)
                    for name, ms in variant.gpu_ms().items():
                        gpu.setdefault(name, []).append(ms)
        finally:
            variant.close()
    finally:
        plain.close()
    res: dict[str, Any] = dict(_stats(t_other))
    res["frames"] = frames
    res["gpu_ms"] = {k: round(statistics.median(v), 3) for k, v in gpu.items()}
    res["python_cpu_ms"] = round(statistics.median(cpu), 3)
    res["base_ms_median"] = round(statistics.median(t_plain), 3)
    return res


def bench_textured(renderer: Renderer, frames: int, warmup: int) -> list[dict]:
    """``spheres-1080p-textured`` forward and deferred, each as a ratio to the untextured
    workload's median (frames alternating, `_alternated`)."""
    from ..scene.workloads import spheres_1080p_textured

    scene, camera = spheres_1080p()
    textured, _ = spheres_1080p_textured()
    rows = []
    for technique in TECHNIQUES:
        res = _alternated(renderer, scene, textured, camera, technique, frames, warmup)
        res["untextured_ms_median"] = res.pop("base_ms_median")
        res["vs_untextured"] = round(res["ms_median"] / res["untextured_ms_median"], 3)
        res["textures"] = 64
        rows.append({"variant": technique, **res})
    return rows


def bench_msaa(
    renderer: Renderer, frames: int, warmup: int, device: str | None = None
) -> list[dict]:
    """``spheres-1080p`` forward with each multisample count the device offers, as a ratio
    to one sample a pixel (frames alternating between two renderers of the same size)."""
    from ..techniques.msaa import device_sample_counts

    scene, camera = spheres_1080p()
    rows = []
    for n in device_sample_counts(renderer.device):
        if n == 1:
            continue
        with Renderer(renderer.width, renderer.height, device=device, msaa=n) as multisampled:
            res = _alternated(
                renderer, scene, scene, camera, "forward", frames, warmup, multisampled
            )
        res["one_sample_ms_median"] = res.pop("base_ms_median")
        res["vs_one_sample"] = round(res["ms_median"] / res["one_sample_ms_median"], 3)
        rows.append({"variant": f"forward-msaa{n}", "samples": n, **res})
    return rows


def bench_shadows(renderer: Renderer, frames: int, warmup: int, casters: int = 4) -> list[dict]:
    """``spheres-1080p`` with shadows from its first ``casters`` lights, forward and
    deferred, each as a ratio to the workload without shadows (frames alternating)."""
    import dataclasses

    from ..scene.lights import PointLight

    scene, camera = spheres_1080p()
    shadowed, _ = spheres_1080p()
    shadowed.lights = [
        dataclasses.replace(light, shadows=True)
        if k < casters and isinstance(light, PointLight)
        else light
        for k, light in enumerate(shadowed.lights)
    ]
    rows = []
    for technique in TECHNIQUES:
        res = _alternated(renderer, scene, shadowed, camera, technique, frames, warmup)
        res["unshadowed_ms_median"] = res.pop("base_ms_median")
        res["vs_unshadowed"] = round(res["ms_median"] / res["unshadowed_ms_median"], 3)
        res["shadow_casters"] = casters
        rows.append({"variant": technique, **res})
    return rows


def bench_ibl(renderer: Renderer, frames: int, warmup: int) -> list[dict]:
    """Image-based lighting on ``spheres-1080p``: the prefilter of `Environment.sky` (once
    per prepared scene, ``frames`` times, wall time; the device's BRDF table once before
    it, timed apart), then forward
    and deferred frames with the sky as a ratio to the workload without an environment
    (frames alternating), with the sky as the background and without it (``-no-sky``:
    the shading cost of IBL alone)."""
    import dataclasses

    from ..gpu_scene.environment import EnvironmentKernels, EnvironmentMaps
    from ..scene.environment import Environment

    device = renderer.device
    start = time.perf_counter()
    device.shared("environment kernels", lambda: EnvironmentKernels(device))
    table_ms = (time.perf_counter() - start) * 1e3
    sky = Environment.sky()
    prefilter: list[float] = []
    cpu: list[float] = []
    for _ in range(frames):
        c0 = time.thread_time()
        maps = EnvironmentMaps(device, sky)
        cpu.append((time.thread_time() - c0) * 1e3)
        prefilter.append(maps.prefilter_s * 1e3)
        maps.close()
    scene, camera = spheres_1080p()
    rows: list[dict] = [
        {
            "variant": f"prefilter-{sky.size}",
            **_stats(prefilter),
            "frames": frames,
            "gpu_ms": {},
            "python_cpu_ms": round(statistics.median(cpu), 3),
            "brdf_table_ms": round(table_ms, 3),
            "levels": sky.levels,
        }
    ]
    for background in (True, False):
        lit = dataclasses.replace(
            scene, environment=dataclasses.replace(sky, background=background)
        )
        for technique in TECHNIQUES:
            res = _alternated(renderer, scene, lit, camera, technique, frames, warmup)
            res["no_environment_ms_median"] = res.pop("base_ms_median")
            res["vs_no_environment"] = round(res["ms_median"] / res["no_environment_ms_median"], 3)
            suffix = "" if background else "-no-sky"
            rows.append({"variant": technique + suffix, **res})
    return rows


def bench_culling(
    width: int, height: int, frames: int, warmup: int, device: str | None
) -> list[dict]:
    """Deferred lighting with many ranged lights: tiled culling vs brute force."""
    from ..scene.workloads import many_lights

    rows = []
    with Renderer(width, height, device=device) as r:
        for count in (256, 1024):
            scene, camera = many_lights(count)
            for culling in CULLING_MODES:
                p = r.prepare(scene, camera, technique="deferred", culling=culling, readback=False)
                try:
                    res = time_frames(p.run, frames, warmup, p.gpu_ms)
                    res.update(_lit_tiles(p))
                finally:
                    p.close()
                rows.append(
                    {
                        "workload": f"many-lights-{count}",
                        "variant": f"deferred-{culling}",
                        "width": width,
                        "height": height,
                        "triangles": scene.triangle_count,
                        "lights": count,
                        **res,
                    }
                )
    return rows


def bench_brdf(count: int, frames: int, warmup: int) -> list[dict]:
    """Throughput of the BRDF evaluator (vkrender.brdf, its default device) on ``count``
    random configurations: packing, upload, the compute kernel and the copy back, as a user
    calls it; the warm-up pays for the pipeline."""
    from .. import brdf

    rng = np.random.default_rng(1)

    def unit(k: int) -> np.ndarray:
        v = rng.normal(size=(k, 3))
        v[:, 2] = np.abs(v[:, 2])
        return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(np.float32)

    n = np.tile(np.array([0, 0, 1], dtype=np.float32), (count, 1))
    l, v = unit(count), unit(count)
    rows = []
    for model, params in (
        ("blinn_phong_normalized", {"kd": 0.5, "f0": 0.04, "shininess": 64.0}),
        ("ggx", {"kd": 0.5, "f0": 0.04, "roughness": 0.5}),
    ):

        def call(model: str = model, params: dict[str, Any] = params) -> None:
            brdf.evaluate(model, n, l, v, **params)

        res = time_frames(call, frames, max(warmup, 1))
        rows.append(
            {
                "workload": "brdf-evaluate",
                "variant": model,
                "samples": count,
                "msamples_per_s": round(count / res["ms_median"] / 1e3, 2),
                **res,
            }
        )
    return rows


def bench_depth_pyramid(
    sizes: list[tuple[int, int]], frames: int, warmup: int, device: str | None
) -> list[dict]:
    """The pyramid of a random D32F depth image, both methods, and a GPU copy of the same
    depth image (vkCmdCopyImage, D32F to D32F) as the yardstick; GPU ms from timestamps."""
    from ..gpu._vk import vk
    from ..gpu.commands import CommandBuffer
    from ..gpu.device import Device
    from ..gpu.graph import FrameGraph, Pass, PassTimer, Use, run_once
    from ..gpu.memory import Buffer, Image
    from ..gpu.passes import CopyImagePass, LeavePass, UploadPass
    from ..techniques.depth_pyramid import METHODS, DepthPyramidPass

    rows = []
    usage = (
        vk.VK_IMAGE_USAGE_SAMPLED_BIT
        | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
        | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
        | vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT
    )
    with Device(device) as dev:
        for w, h in sizes:
            depth = np.random.default_rng(1).uniform(0.0, 1.0, (h, w)).astype(np.float32)
            src = Image(dev, w, h, vk.VK_FORMAT_D32_SFLOAT, usage, name="depth")
            copy = Image(dev, w, h, vk.VK_FORMAT_D32_SFLOAT, usage, name="depth_copy")
            with Buffer.from_array(dev, depth, vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT) as staging:
                run_once(
                    dev,
                    [UploadPass("upload", staging, src), LeavePass("keep", [Use(src, "sampled")])],
                    inputs=[staging],
                )
            try:
                results: dict[str, dict[str, Any]] = {}
                for variant in ("copy", *METHODS):
                    hiz = DepthPyramidPass(dev, src, variant) if variant != "copy" else None
                    passes: list[Pass] = (
                        hiz.passes() if hiz else [CopyImagePass("depth_pyramid", src, copy)]
                    )
                    timer = PassTimer(dev)
                    cb = CommandBuffer(dev)
                    try:
                        FrameGraph(dev, passes, inputs=[src], timer=timer).record(cb.begin())
                        cb.end()
                        results[variant] = time_frames(cb.run, frames, warmup, timer.read_ms)
                        results[variant]["dispatches"] = len(passes) if hiz else 0
                    finally:
                        cb.close()
                        timer.close()
                        if hiz:
                            hiz.close()
            finally:
                copy.close()
                src.close()
            copy_gpu = results["copy"]["gpu_ms"]["depth_pyramid"]
            for variant, res in results.items():
                gpu = res["gpu_ms"]["depth_pyramid"]
                rows.append(
                    {
                        "workload": f"depth-pyramid-{w}x{h}",
                        "variant": "gpu-copy" if variant == "copy" else variant,
                        "width": w,
                        "height": h,
                        "triangles": 0,
                        "lights": 0,
                        "vs_copy_gpu": round(gpu / max(copy_gpu, 1e-9), 3),
                        **res,
                    }
                )
    return rows


def bench_occlusion(
    width: int, height: int, frames: int, warmup: int, device: str | None
) -> list[dict]:
    """``occluded-city`` (2000 towers) forward, with and without occlusion culling, the
    camera moving every frame, the colour read back: end to end per frame."""
    from ..scene.workloads import occluded_city, occluded_city_camera

    scene, camera = occluded_city()
    rows = []
    with Renderer(width, height, device=device) as r:
        for culled in (False, True):
            p = r.prepare(scene, camera, readback="color", occlusion_culling=culled)
            try:
                p.run()
                tick, last = [0], p.frame()

                def step(p: PreparedFrame = p, tick: list[int] = tick, last: Frame = last) -> None:
                    tick[0] += 1
                    p.set_camera(occluded_city_camera(0.05 * tick[0]))
                    p.run()
                    p.frame(into=last)

                res = time_frames(step, frames, warmup, p.gpu_ms)
                stats = p.frame().culling
            finally:
                p.close()
            rows.append(
                {
                    "workload": "occluded-city",
                    "variant": "forward-culled" if culled else "forward",
                    "width": width,
                    "height": height,
                    "triangles": scene.triangle_count,
                    "lights": len(scene.lights),
                    "instances": len(scene.instances),
                    "drawn": stats.get("drawn", len(scene.instances)),
                    **res,
                }
            )
    rows[1]["speedup"] = round(rows[0]["ms_median"] / rows[1]["ms_median"], 3)
    return rows


def image_difference(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    d = np.abs(a[..., :3].astype(int) - b[..., :3].astype(int))
    return {
        "mean_abs_lsb": round(float(d.mean()), 4),
        "max_abs_lsb": int(d.max()),
        "pixels_over_2lsb": round(float((d.max(axis=-1) > 2).mean()), 5),
    }


def run(args: argparse.Namespace) -> list[dict]:
    width, height = args.size
    scene, camera = spheres_1080p()
    rows: list[dict] = []
    frames_out: dict[str, Frame] = {}

    def emit(row: dict) -> None:
        rows.append(row)
        print(json.dumps(row), flush=True)

    with Renderer(width, height, device=args.device) as r:
        info = r.device.info
        base = {
            "workload": "spheres-1080p",
            "width": width,
            "height": height,
            "triangles": scene.triangle_count,
            "lights": len(scene.lights),
            "device": info.name,
            "driver": f"{info.driver_name} {info.driver_info}",
            # Process-wide: the peer, in a process of its own, runs without it.
            "host_heap_kept": r.device.host_heap_kept,
            "float_filtering": r.device.float_filtering,
        }
        for variant in args.variants:
            technique, _, rb = variant.partition("+")
            # One peer process runs half the peer's frames before ours and another the other
            # half after, so a drift of the machine's speed during the run (10-15 % within a
            # minute) weighs on both alike.
            before = args.frames // 2
            peer_runs: list[tuple[dict, np.ndarray]] = []
            if args.peer and before:
                peer_runs.append(_run_peer(args, variant, before))
            res, last = bench_variant(
                r, scene, camera, variant, args.frames, args.warmup, args.bake_lights
            )
            if args.peer:
                peer_runs.append(_run_peer(args, variant, args.frames - before))
            if technique not in frames_out:
                frames_out[technique] = last or r.render(
                    scene, camera, technique=technique, bake_lights=args.bake_lights
                )
            ours = {**base, "variant": variant, **res}
            if not args.peer:
                emit(ours)
                continue
            theirs = peer_result(variant, args, peer_runs, frames_out[technique].color)
            ours["vs_peer"] = {
                "median": round(ours["ms_median"] / theirs["ms_median"], 3),
                "min": round(ours["ms_min"] / theirs["ms_min"], 3),
                "peer": args.peer,
                "process": theirs["peer"]["process"],
            }
            emit(ours)
            emit({**base, **theirs})
        if "textures" in args.micro:
            emit(
                {
                    **base,
                    "workload": "texture-4096-rgba8",
                    "variant": "upload+mips",
                    **bench_texture_upload(r, max(3, args.frames // 4)),
                }
            )
            for row in bench_textured(r, args.frames, args.warmup):
                emit({**base, "workload": "spheres-1080p-textured", **row})
        if "msaa" in args.micro:
            for row in bench_msaa(r, args.frames, args.warmup, args.device):
                emit({**base, "workload": "spheres-1080p-msaa", **row})
        if "shadows" in args.micro:
            for row in bench_shadows(r, args.frames, args.warmup):
                emit({**base, "workload": "spheres-1080p-shadows", **row})
        if "ibl" in args.micro:
            for row in bench_ibl(r, args.frames, args.warmup):
                emit({**base, "workload": "spheres-1080p-ibl", **row})
        if "readback-copy" in args.micro:
            emit(
                {
                    **base,
                    "workload": "readback-rgba8",
                    "variant": "host-copy",
                    **bench_readback_copy(r, scene, camera, args.frames),
                }
            )
    if "culling" in args.micro:
        cw, ch = args.culling_size
        for row in bench_culling(cw, ch, args.frames, args.warmup, args.device):
            emit(
                {
                    **row,
                    "device": base["device"],
                    "driver": base["driver"],
                    "host_heap_kept": base["host_heap_kept"],
                    "float_filtering": base["float_filtering"],
                }
            )
    extra = {k: base[k] for k in ("device", "driver", "host_heap_kept", "float_filtering")}
    if "hiz" in args.micro:
        for row in bench_depth_pyramid(args.hiz_sizes, args.frames, args.warmup, args.device):
            emit({**row, **extra})
    if "occlusion" in args.micro:
        ow, oh = args.occlusion_size
        for row in bench_occlusion(ow, oh, args.frames, args.warmup, args.device):
            emit({**row, **extra})
    if "cubemap" in args.micro:
        for row in bench_cubemap(512, args.frames, args.warmup, args.device):
            emit({**row, **extra})
    if "brdf" in args.micro:
        for row in bench_brdf(1 << 20, args.frames, args.warmup):
            emit(
                {
                    **row,
                    "width": 0,
                    "height": 0,
                    "triangles": 0,
                    "lights": 0,
                    "device": base["device"],
                    "driver": base["driver"],
                    "host_heap_kept": base["host_heap_kept"],
                    "float_filtering": base["float_filtering"],
                }
            )
    if "batch" in args.micro:
        for row in bench_batch(
            args.batch_frames,
            args.batch_size,
            rounds=args.batch_rounds,
            device=args.device,
            scenes=tuple(args.batch_scenes),
        ):
            emit({**row, "cpu": _cpu_name(), **extra})
    if args.save:
        for name, frame in frames_out.items():
            save_png(frame.color, Path(args.save) / f"spheres-1080p.{name}.png")
    return rows


def _run_peer(args: argparse.Namespace, variant: str, frames: int) -> tuple[dict, np.ndarray]:
    """``args.warmup`` untimed and ``frames`` timed frames of the peer, in a new process."""
    technique, _, rb = variant.partition("+")
    width, height = args.size
    return run_peer(
        technique, width, height, frames, args.warmup, readback=bool(rb), peer=args.peer
    )


def peer_result(
    variant: str, args: argparse.Namespace, runs: list[tuple[dict, np.ndarray]], ours: np.ndarray
) -> dict:
    """The peer's timed frames of one variant over its runs, and how far its last image is
    from ours."""
    technique = variant.partition("+")[0]
    res = combine([result for result, _ in runs])
    image = runs[-1][1]
    if args.save:
        save_png(image, Path(args.save) / f"spheres-1080p.{technique}.{args.peer}.png")
    return {
        **res,
        "variant": variant,
        "renderer": args.peer,
        "image_vs_vkrender": image_difference(image, ours),
    }


def table(rows: list[dict]) -> str:
    """The results as a fixed-width table, with vkrender/peer ratios where both ran."""
    lines = [
        f"{'workload':<20} {'variant':<20} {'renderer':<9} {'median ms':>10} "
        f"{'min':>9} {'max':>9} {'py cpu ms':>9} {'vs peer':>8}  gpu ms per pass"
    ]
    for r in rows:
        if "refused" in r:
            lines.append(f"{r['workload']:<20} {r['variant']:<20} refused: {r['refused']}")
            continue
        if "upload_mips_ms" in r:
            lines.append(
                f"{r['workload']:<20} {r['variant']:<20} {r['upload_mips_ms']:.1f} ms vs "
                f"numpy copy {r['numpy_copy_ms']:.2f} ms (ratio {r['ratio']:.2f}, "
                f"{r['bytes']} bytes, {r['levels']} levels; GPU "
                + ", ".join(f"{k} {v:.1f}" for k, v in r["gpu_ms"].items())
                + f", host {r['host_ms']:.1f})"
            )
            continue
        if "write_ms_per_frame" in r:
            lines.append(
                f"{r['workload']:<20} {r['variant']:<20} {r['frames_per_s']:.0f} frames/s of "
                f"{r['frame_bytes']} bytes through Ray and written ({r['write_ms_per_frame']:.2f}"
                " ms a write)"
            )
            continue
        if "frames_per_s" in r:
            speedup = r["speedup_vs_sequential"]
            lines.append(
                f"{r['workload']:<20} {r['variant']:<20} {r['frames_per_s']:.1f} frames/s "
                f"rendering ({speedup['rendering']:.2f}x sequential), "
                f"{r['command_frames_per_s']:.1f} over the command ({speedup['command']:.2f}x)"
                + (
                    f"; overhead {r['overhead_ms_per_frame']:.1f} ms a frame"
                    if "overhead_ms_per_frame" in r
                    else ""
                )
            )
            continue
        if "ms_median" not in r:
            lines.append(
                f"{r['workload']:<20} {r['variant']:<20} mapped copy "
                f"{r['mapped_copy_ms']:.2f} ms vs numpy copy {r['numpy_copy_ms']:.2f} "
                f"ms (ratio {r['ratio']:.2f}, {r['bytes']} bytes)"
            )
            continue
        who = r.get("renderer", "vkrender")
        ratio = f"{r['vs_peer']['median']:.2f}" if "vs_peer" in r else ""
        if "vs_six_passes" in r:
            ratio = f"{r['vs_six_passes']:.2f}*"
        if "vs_untextured" in r:
            ratio = f"{r['vs_untextured']:.2f}u"  # textured / untextured
        if "vs_unshadowed" in r:
            ratio = f"{r['vs_unshadowed']:.2f}s"  # with shadows / without
        if "vs_no_environment" in r:
            ratio = f"{r['vs_no_environment']:.2f}e"  # with the sky / without
        passes = ", ".join(f"{k} {v:.1f}" for k, v in r.get("gpu_ms", r.get("pass_ms", {})).items())
        lines.append(
            f"{r['workload']:<20} {r['variant']:<20} {who:<9} {r['ms_median']:>10.1f} "
            f"{r['ms_min']:>9.1f} {r['ms_max']:>9.1f} {r.get('python_cpu_ms', 0):>9.3f} "
            f"{ratio:>8}  {passes}"
        )
    if any("vs_six_passes" in r for r in rows):
        lines.append("*: cube-room, the method's median over six_passes' (one pass per face)")
    if any("vs_unshadowed" in r for r in rows):
        lines.append("NNs: spheres-1080p with 4 shadow-casting lights / without (same technique)")
    if any("vs_no_environment" in r for r in rows):
        lines.append("NNe: spheres-1080p lit by the sky (IBL) / without an environment")
    if any("vs_untextured" in r for r in rows):
        lines.append("NNu: spheres-1080p-textured median / spheres-1080p median (same technique)")
    peers = {(r["vs_peer"]["peer"], r["vs_peer"]["process"]) for r in rows if "vs_peer" in r}
    for peer, process in sorted(peers):
        lines.append(
            f"vs peer: vkrender median / {peer} median, the {peer} peer run in a "
            f"{process} process (half its frames just before ours, half just after)"
        )
    return "\n".join(lines)


def _cpu_name() -> str:
    """The CPU's model name (``/proc/cpuinfo``), since a batch's speed depends on it."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 1920x1080, got {text!r}") from None
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}")
    return w, h


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="vkrender bench",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--size",
        type=_size,
        default=SPHERES_1080P_SIZE,
        help="render size WxH (default 1920x1080, the workload's size)",
    )
    p.add_argument("--frames", type=int, default=20, help="timed frames per result (>= 1)")
    p.add_argument("--warmup", type=int, default=2)
    p.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS))
    p.add_argument(
        "--micro",
        nargs="*",
        choices=MICRO,
        default=list(MICRO),
        help="micro-benchmarks to run (none: --micro with no names)",
    )
    p.add_argument(
        "--culling-size",
        type=_size,
        default=(960, 540),
        help="size of the light-culling micro-benchmark (default 960x540: brute "
        "force with 1024 lights takes ~8 s a frame at 1080p)",
    )
    p.add_argument(
        "--hiz-sizes",
        type=_size,
        nargs="+",
        default=[(1920, 1080), (4096, 4096)],
        help="depth sizes of the depth-pyramid micro-benchmark",
    )
    p.add_argument(
        "--occlusion-size",
        type=_size,
        default=(1280, 720),
        help="size of the occlusion-culling micro-benchmark (occluded-city)",
    )
    p.add_argument(
        "--batch-size",
        type=_size,
        default=(320, 240),
        help="frame size of the batch micro-benchmark (default 320x240)",
    )
    p.add_argument(
        "--batch-frames",
        type=int,
        default=64,
        help="frames of the batch micro-benchmark: one orbit of the default scene (default 64)",
    )
    p.add_argument(
        "--batch-scenes",
        nargs="+",
        default=list(BATCH_SCENES),
        metavar="SCENE",
        help="scenes of the batch micro-benchmark (default: spheres-1080p default)",
    )
    p.add_argument(
        "--batch-rounds",
        type=int,
        default=2,
        help="runs of each side of the batch micro-benchmark, alternating (default 2)",
    )
    p.add_argument(
        "--peer",
        choices=("moderngl",),
        default=None,
        help="also render with this peer, in a separate process, and print ratios",
    )
    p.add_argument("--save", type=Path, default=None, help="write each variant's last frame")
    p.add_argument("--json", type=Path, default=None, help="write the JSON lines to a file")
    p.add_argument(
        "--no-bake-lights",
        dest="bake_lights",
        action="store_false",
        help="read the lights from the light buffer instead of compiling them "
        "into the pipelines (to measure what baking buys)",
    )
    p.add_argument("--device", default=None)
    p.add_argument(
        "--stress",
        type=float,
        default=None,
        metavar="MINUTES",
        help="instead of the benchmark: random scenes, sizes and techniques for MINUTES, "
        "reporting frames, errors and RSS at the start and the end (vkrender.benchmarks.stress)",
    )
    p.add_argument("--seed", type=int, default=16, help="the stress run's random seed")
    p.add_argument(
        "--stress-warmup",
        type=float,
        default=60.0,
        metavar="SECONDS",
        help="random work before the stress run's RSS at the start is taken (default 60)",
    )
    p.add_argument(
        "--stress-warmup-renderers",
        type=int,
        default=40,
        metavar="N",
        help="and at least this many renderers of it (default 40)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.stress is not None:
        return stress_main(args)
    if args.frames < 1:
        print("vkrender bench: error: --frames must be >= 1", file=sys.stderr)
        return 2
    try:
        rows = run(args)
    except PeerProcessError as exc:
        print(f"vkrender bench: error: {exc}", file=sys.stderr)
        return 1
    print()
    print(table(rows))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return 0


def stress_main(args: argparse.Namespace) -> int:
    """``--stress MINUTES``: one JSON line (also to ``--json``); exit 1 on any error."""
    from .stress import run_stress

    if not args.stress > 0:
        print("vkrender bench: error: --stress needs a positive number of minutes", file=sys.stderr)
        return 2
    report = run_stress(
        args.stress,
        args.device,
        args.seed,
        log=print,
        warmup_s=args.stress_warmup,
        warmup_renderers=args.stress_warmup_renderers,
    ).as_dict()
    line = json.dumps(report)
    print(line)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(line + "\n")
    return 1 if report["errors"] or report["warmup"]["errors"] else 0


if __name__ == "__main__":
    sys.exit(main())
