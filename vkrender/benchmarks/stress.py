"""The stress run: ``vkrender bench --stress MINUTES``.

For that long it renders random scenes (1-6 meshes among spheres, cubes and planes, every
BRDF model, 0-40 point/spot/directional lights with and without ranges, values up to the
documented limits) at random sizes and output formats through random techniques (forward
flat/Gouraud/Phong with baked or buffered lights, deferred tiled or brute force; a third
of the renderers multisampled, at a count the device offers, and those forward only), with
a new Renderer every few scenes and each prepared frame run several times from moved cameras.
It counts frames, errors (any exception, a non-finite linear radiance, a validation
message when ``VKRENDER_VALIDATION=1``) and repeat renders that were not byte-identical.

Memory: the raw resident set size (RSS) is read after the first frames (the largest size
through both techniques), at the start (after a warm-up of the same random work, not
counted in MINUTES: at least WARMUP_S seconds and WARMUP_RENDERERS renderers) and at the
end. Under a CPU driver the process deliberately keeps freed heap memory
(`vkrender.gpu.host_heap`), so the raw RSS is a high-water mark of whatever sizes were
drawn last (measured: it swung between 275 and 370 MB over 6 minutes). What a leak raises
is the RSS *in use*: taken after garbage collection and after the heap has handed its free
pages back (`host_heap.return_free_pages`). That is sampled after every renderer of the
timed run; single samples still scatter by ±10 % with the heap's fragmentation, so the
start and end figures are the medians of the samples of the run's first and last minute
(its first and last quarter when shorter), and the trend is the Theil-Sen slope (median of
the pairwise slopes) over all samples. The growth the run reports is that of the RSS in use.
"""

from __future__ import annotations

import gc
import os
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..gpu import host_heap
from ..options import OUTPUT_FORMATS, RASTER_TECHNIQUES
from ..renderer import Renderer
from ..scene.camera import Camera
from ..scene.geometry import cube, plane, uv_sphere
from ..scene.lights import (
    MAX_RADIANCE,
    MIN_CONE_GAP_DEG,
    MIN_RANGE,
    DirectionalLight,
    PointLight,
    SpotLight,
)
from ..scene.materials import BRDF_MODELS, MAX_SHININESS, Material
from ..scene.scene import Scene
from ..scene.transforms import translate
from ..techniques.msaa import device_sample_counts

SIZES = ((32, 24), (64, 48), (160, 90), (320, 180), (333, 197), (640, 360))
FORMATS = OUTPUT_FORMATS
DEFERRED_FORMATS = ("rgba8", "rgba16", "rgba16f", "rgba32f")  # storage-image formats
SCENES_PER_RENDERER = 6
RUNS_PER_SCENE = 3
WARMUP_S = 60.0
WARMUP_RENDERERS = 40
"""The warm-up before the RSS at the start is taken: at least this long and this many
renderers (see the module doc)."""


def rss_in_use() -> int:
    """The RSS once garbage is collected and the heap has returned its free pages: the
    memory the process uses."""
    gc.collect()
    host_heap.return_free_pages()
    return rss_bytes()


def rss_bytes() -> int:
    """The process's resident set size, from /proc/self/statm (0 where there is none)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


@dataclass
class StressReport:
    """What a stress run did and what went wrong."""

    seconds: float = 0.0
    frames: int = 0
    scenes: int = 0
    renderers: int = 0
    errors: int = 0
    error_samples: list[str] = field(default_factory=list)
    nondeterministic: int = 0
    repeats_checked: int = 0
    rss_first: int = 0
    samples: list[tuple[float, int]] = field(default_factory=list)  # (s, RSS in use)
    raw_max: int = 0
    raw_first: int = 0
    raw_start: int = 0
    raw_end: int = 0
    techniques: dict[str, int] = field(default_factory=dict)
    warmup: dict[str, float] = field(default_factory=dict)

    def in_use_trend(self) -> tuple[float, float, float]:
        """Median RSS in use over the first and the last minute of the samples (quarter,
        when the run is shorter than four minutes), and the Theil-Sen slope (bytes/s: the median
        of the pairwise slopes, which a few scattered samples do not move)."""
        if not self.samples:
            return 0.0, 0.0, 0.0
        t = np.array([s[0] for s in self.samples])
        rss = np.array([s[1] for s in self.samples], dtype=np.float64)
        window = min(60.0, (t[-1] - t[0]) / 4)
        first = rss[t <= t[0] + window]
        last = rss[t >= t[-1] - window]
        i, j = np.triu_indices(len(t), 1)
        apart = t[j] > t[i]
        pairwise = (rss[j] - rss[i])[apart] / (t[j] - t[i])[apart]
        slope = float(np.median(pairwise)) if pairwise.size else 0.0
        return float(np.median(first)), float(np.median(last)), slope

    def as_dict(self) -> dict[str, Any]:
        start, end, slope = self.in_use_trend()
        growth = (end - start) / start if start else 0.0
        return {
            "stress_seconds": round(self.seconds, 1),
            "frames": self.frames,
            "scenes": self.scenes,
            "renderers": self.renderers,
            "errors": self.errors,
            "error_samples": self.error_samples,
            "repeats_checked": self.repeats_checked,
            "nondeterministic": self.nondeterministic,
            "warmup": self.warmup,
            "rss_in_use_first_mb": round(self.rss_first / 2**20, 1),
            "rss_in_use_start_mb": round(start / 2**20, 1),
            "rss_in_use_end_mb": round(end / 2**20, 1),
            "rss_in_use_samples": len(self.samples),
            "rss_in_use_slope_mb_per_min": round(slope * 60 / 2**20, 2),
            "rss_growth_pct": round(100 * growth, 2),
            "rss_raw_first_mb": round(self.raw_first / 2**20, 1),
            "rss_raw_start_mb": round(self.raw_start / 2**20, 1),
            "rss_raw_end_mb": round(self.raw_end / 2**20, 1),
            "rss_raw_max_mb": round(self.raw_max / 2**20, 1),
            "techniques": self.techniques,
        }


def random_scene(rng: np.random.Generator) -> tuple[Scene, Camera]:
    """A random scene within the documented limits, and a camera looking at it."""
    scene = Scene(ambient=tuple(rng.uniform(0, 0.2, 3)), background=tuple(rng.uniform(0, 1, 3)))
    models = list(BRDF_MODELS)
    for _ in range(int(rng.integers(1, 7))):
        kind = rng.integers(3)
        mesh = (
            uv_sphere(
                float(rng.uniform(0.2, 1.5)), int(rng.integers(3, 48)), int(rng.integers(2, 24))
            )
            if kind == 0
            else cube(float(rng.uniform(0.2, 2)))
            if kind == 1
            else plane(float(rng.uniform(1, 20)))
        )
        material = Material(
            albedo=tuple(rng.uniform(0, 1, 3)),
            f0=tuple(rng.uniform(0, 1, 3)),
            shininess=float(rng.choice([rng.uniform(0, 256), rng.uniform(0, MAX_SHININESS)])),
            model=str(rng.choice(models)),
            roughness=float(rng.uniform(0, 1)),
            metallic=float(rng.uniform(0, 1)),
            anisotropy=float(rng.uniform(-1, 1)),
        )
        scene.add(mesh, material, translate(tuple(rng.uniform(-3, 3, 3))))
    for _ in range(int(rng.integers(0, 41))):
        color = tuple(rng.uniform(0, 1, 3))
        intensity = float(rng.choice([rng.uniform(0, 30), rng.uniform(0, MAX_RADIANCE)]))
        position = tuple(rng.uniform(-6, 6, 3))
        direction = tuple(rng.normal(size=3) + 1e-3)
        rng_range = None if rng.random() < 0.4 else float(rng.uniform(MIN_RANGE, 15))
        kind = rng.integers(3)
        if kind == 0:
            scene.add_light(PointLight(position, color, intensity, rng_range))
        elif kind == 1:
            inner = float(rng.uniform(0, 80))
            outer = float(rng.uniform(inner + 1.01 * MIN_CONE_GAP_DEG, 90))
            scene.add_light(
                SpotLight(position, direction, color, intensity, inner, outer, rng_range)
            )
        else:
            scene.add_light(DirectionalLight(direction, color, intensity))
    return scene, random_camera(rng)


def random_camera(rng: np.random.Generator) -> Camera:
    azimuth, elevation = rng.uniform(0, 2 * np.pi), rng.uniform(0.05, 1.4)
    eye = rng.uniform(3, 16) * np.array(
        [
            np.cos(elevation) * np.cos(azimuth),
            np.sin(elevation),
            np.cos(elevation) * np.sin(azimuth),
        ]
    )
    return Camera(eye, tuple(rng.uniform(-1, 1, 3)), fov_y_deg=float(rng.uniform(20, 100)))


def _technique(rng: np.random.Generator, output_format: str, msaa: int = 1) -> dict[str, Any]:
    """Random technique options; deferred only for the formats its lighting pass can store
    and without MSAA (it refuses the others, which is not what a stress run counts)."""
    if rng.random() < 0.5 or output_format not in DEFERRED_FORMATS or msaa > 1:
        return dict(
            technique="forward",
            shading=str(rng.choice(["flat", "gouraud", "phong"])),
            bake_lights=bool(rng.random() < 0.5),
        )
    return dict(
        technique="deferred",
        culling=str(rng.choice(["tiled", "none"])),
        bake_lights=bool(rng.random() < 0.5),
    )


def run_stress(
    minutes: float,
    device: str | int | None = None,
    seed: int = 16,
    log: Any = None,
    warmup_s: float = WARMUP_S,
    warmup_renderers: int = WARMUP_RENDERERS,
) -> StressReport:
    """Render random work for ``minutes`` after a warm-up of at least ``warmup_s`` seconds
    and ``warmup_renderers`` renderers of the same work; see the module doc for what is
    counted."""
    rng = np.random.default_rng(seed)
    report = StressReport()
    t0 = time.perf_counter()

    def error(where: str, exc: BaseException | str) -> None:
        report.errors += 1
        if len(report.error_samples) < 10:
            text = exc if isinstance(exc, str) else f"{type(exc).__name__}: {exc}"
            report.error_samples.append(f"{where}: {text}"[:300])

    # The largest size through both techniques first, then random work until the heap
    # has reached its working size (a CPU driver's process keeps its peak heap).
    largest = max(SIZES, key=lambda s: s[0] * s[1])
    with Renderer(*largest, output_format="rgba32f", device=device) as r:
        report.renderers += 1
        multisampled = [n for n in device_sample_counts(r.device) if n > 1]
        scene, camera = random_scene(rng)
        for technique in RASTER_TECHNIQUES:
            r.render(scene, camera, technique=technique)
            report.frames += 1
    report.raw_first = rss_bytes()
    report.rss_first = rss_in_use()
    _work(t0 + warmup_s, device, rng, report, error, log, t0, multisampled, warmup_renderers)
    counted = ("frames", "renderers", "scenes", "errors", "repeats_checked", "nondeterministic")
    report.warmup = {k: getattr(report, k) for k in counted}
    report.warmup["seconds"] = round(time.perf_counter() - t0, 1)
    for k in counted:
        setattr(report, k, 0)
    report.techniques.clear()
    report.raw_start = report.raw_max = rss_bytes()
    t1 = time.perf_counter()
    report.samples.append((0.0, rss_in_use()))
    _work(t1 + 60.0 * minutes, device, rng, report, error, log, t0, multisampled, sample_from=t1)
    report.raw_end = rss_bytes()
    report.raw_max = max(report.raw_max, report.raw_end)
    report.samples.append((time.perf_counter() - t1, rss_in_use()))
    report.seconds = time.perf_counter() - t1
    return report


def _work(
    deadline,
    device,
    rng,
    report,
    error,
    log,
    t0,
    multisampled: list[int],
    min_renderers: int = 0,
    sample_from=None,
) -> None:
    """New renderers of random sizes, formats and MSAA (one in three multisampled, at a
    count among ``multisampled``), each drawing SCENES_PER_RENDERER random scenes, until
    ``deadline`` and until ``report`` counts ``min_renderers``; with ``sample_from`` (a
    perf_counter time) the RSS in use is sampled after each renderer."""
    while time.perf_counter() < deadline or report.renderers < min_renderers:
        size = SIZES[int(rng.integers(len(SIZES)))]
        fmt = FORMATS[int(rng.integers(len(FORMATS)))]
        msaa = int(rng.choice(multisampled)) if multisampled and rng.random() < 1 / 3 else 1
        try:
            renderer = Renderer(*size, output_format=fmt, device=device, msaa=msaa)
        except Exception as exc:  # noqa: BLE001  (counted, the run goes on)
            error(f"Renderer{size} {fmt} msaa={msaa}", exc)
            continue
        report.renderers += 1
        try:
            for _ in range(SCENES_PER_RENDERER):
                if time.perf_counter() >= deadline and report.renderers >= min_renderers:
                    break
                _one_scene(renderer, rng, report, error)
        finally:
            renderer.close()
        report.raw_max = max(report.raw_max, rss_bytes())
        if sample_from is not None:
            report.samples.append((time.perf_counter() - sample_from, rss_in_use()))
        if log is not None:
            log(
                f"{time.perf_counter() - t0:6.0f} s: {report.frames} frames, "
                f"{report.renderers} renderers, {report.errors} errors, "
                f"RSS {rss_bytes() / 2**20:.0f} MB"
            )


def _one_scene(renderer: Renderer, rng: np.random.Generator, report: StressReport, error) -> None:
    options = _technique(rng, renderer.output.name, renderer.msaa)
    name = "/".join(str(v) for v in options.values())
    if renderer.msaa > 1:
        name += f"/msaa{renderer.msaa}"
    report.techniques[name] = report.techniques.get(name, 0) + 1
    report.scenes += 1
    try:
        scene, camera = random_scene(rng)
        with renderer.prepare(scene, camera, **options) as prepared:
            first = None
            for k in range(RUNS_PER_SCENE):
                prepared.set_camera(camera if k != 1 else random_camera(rng))
                prepared.run()
                frame = prepared.frame()
                report.frames += 1
                if frame.linear is not None and not np.isfinite(frame.linear).all():
                    error(name, "non-finite linear radiance")
                if k == 0:
                    first = frame.color.copy()
                elif k == 2 and first is not None:  # back at the first camera
                    report.repeats_checked += 1
                    if not np.array_equal(first, frame.color):
                        report.nondeterministic += 1
                        error(name, "a repeat of the same frame differs")
        renderer.device.check_validation()
    except Exception as exc:  # noqa: BLE001  (counted, the run goes on)
        error(name, exc)
