"""The micro-benchmarks: one operation each (readback, light culling, cube maps, BRDF
evaluation, the depth pyramid, occlusion culling, textures, shadows, IBL, MSAA), each timed
against its baseline in the same process."""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from ..frame import Frame
from ..options import CUBE_METHODS, CULLING_MODES, RASTER_TECHNIQUES
from ..prepared import PreparedFrame
from ..renderer import Renderer
from ..scene.camera import Camera
from ..scene.scene import Scene
from ..scene.workloads import spheres_1080p
from ..techniques.deferred import DeferredPass
from .timing import alternated, stats, time_frames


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


def lit_tiles(prepared: PreparedFrame) -> dict[str, float]:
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


def bench_textured(renderer: Renderer, frames: int, warmup: int) -> list[dict]:
    """``spheres-1080p-textured`` forward and deferred, each as a ratio to the untextured
    workload's median (frames alternating, `_alternated`)."""
    from ..scene.workloads import spheres_1080p_textured

    scene, camera = spheres_1080p()
    textured, _ = spheres_1080p_textured()
    rows = []
    for technique in RASTER_TECHNIQUES:
        res = alternated(renderer, scene, textured, camera, technique, frames, warmup)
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
            res = alternated(
                renderer, scene, scene, camera, "forward", frames, warmup, multisampled
            )
        res["one_sample_ms_median"] = res.pop("base_ms_median")
        res["vs_one_sample"] = round(res["ms_median"] / res["one_sample_ms_median"], 3)
        rows.append({"variant": f"forward-msaa{n}", "samples": n, **res})
    return rows


def bench_ao(renderer: Renderer, frames: int, warmup: int, device: str | None = None) -> list[dict]:
    """``spheres-1080p`` deferred with each screen-space AO method (`vkrender.AO`, its
    default radius and samples) as a ratio to the frame without, frames alternating between
    two renderers of the same size; ``ao_share``: the AO passes' GPU time (labels ``ao``,
    ``ao_blur``, ``ao_upsample``) over the frame's."""
    from ..ao import AO, METHODS

    scene, camera = spheres_1080p()
    rows = []
    for method in METHODS:
        options = AO(method)
        with Renderer(
            renderer.width, renderer.height, device=device, ambient_occlusion=options
        ) as occluded:
            res = alternated(renderer, scene, scene, camera, "deferred", frames, warmup, occluded)
        res["no_ao_ms_median"] = res.pop("base_ms_median")
        res["vs_no_ao"] = round(res["ms_median"] / res["no_ao_ms_median"], 3)
        gpu = res["gpu_ms"]
        ao_ms = sum(ms for label, ms in gpu.items() if label.startswith("ao"))
        res["ao_share"] = round(ao_ms / max(sum(gpu.values()), 1e-9), 3)
        # The lighting upsamples the AO as it shades: its cost shows in its own label.
        base_lighting = res["base_gpu_ms"].get("lighting", 0.0)
        if base_lighting > 0 and "lighting" in gpu:
            res["lighting_vs_no_ao"] = round(gpu["lighting"] / base_lighting, 3)
        res["ao"] = {
            "radius": options.radius,
            "samples": options.samples,
            "downsample": options.divisor(renderer.height),
        }
        rows.append({"variant": f"deferred-{method}", **res})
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
    for technique in RASTER_TECHNIQUES:
        res = alternated(renderer, scene, shadowed, camera, technique, frames, warmup)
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
            **stats(prefilter),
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
        for technique in RASTER_TECHNIQUES:
            res = alternated(renderer, scene, lit, camera, technique, frames, warmup)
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
                    res.update(lit_tiles(p))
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


def bench_render_again(
    frames: int, warmup: int, device: str | None = None, size: tuple[int, int] = (480, 360)
) -> dict:
    """A second `Renderer.render` of an unchanged ``spheres-1080p-textured`` scene (64
    textures) at ``size``, against ``prepared.run()`` + ``frame()`` of it, alternating one
    of each a round; ``first_ms``: the first render, which uploads the scene."""
    from ..scene.workloads import spheres_1080p_textured

    scene, camera = spheres_1080p_textured()
    with Renderer(*size, device=device) as r:
        t0 = time.perf_counter()
        r.render(scene, camera)
        first_ms = (time.perf_counter() - t0) * 1e3
        again, direct, cpu = [], [], []
        with r.prepare(scene, camera) as p:
            for i in range(warmup + frames):
                t0, c0 = time.perf_counter(), time.thread_time()
                r.render(scene, camera)
                t1, c1 = time.perf_counter(), time.thread_time()
                p.run()
                p.frame()
                t2 = time.perf_counter()
                if i >= warmup:
                    again.append((t1 - t0) * 1e3)
                    direct.append((t2 - t1) * 1e3)
                    cpu.append((c1 - c0) * 1e3)
            gpu_ms = p.gpu_ms()  # the same recorded passes render() runs
    res: dict[str, Any] = {**stats(again), "python_cpu_ms": round(statistics.median(cpu), 3)}
    res["gpu_ms"] = {k: round(v, 3) for k, v in gpu_ms.items()}
    res["run_frame_ms_median"] = round(statistics.median(direct), 3)
    res["vs_run_frame"] = round(res["ms_median"] / max(res["run_frame_ms_median"], 1e-9), 3)
    return {
        "workload": "textured-480x360",  # spheres-1080p-textured's scene at 480x360
        "variant": "render-again",
        "width": size[0],
        "height": size[1],
        "triangles": scene.triangle_count,
        "lights": len(scene.lights),
        "first_ms": round(first_ms, 3),
        "frames": frames,
        **res,
    }
