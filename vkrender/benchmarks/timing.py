"""Timing helpers of the benchmark: frames timed on the host, runs alternated with a
baseline, image differences, the CPU's name (a figure says which CPU it comes from)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # annotations only: the GL peers' processes import this without Vulkan
    from ..renderer import Renderer
    from ..scene.camera import Camera
    from ..scene.scene import Scene


def stats(samples_ms: list[float]) -> dict[str, float]:
    return {
        "ms_median": round(statistics.median(samples_ms), 3),
        "ms_min": round(min(samples_ms), 3),
        "ms_max": round(max(samples_ms), 3),
    }


def wall_ms(step: Callable[[], object], frames: int, warmup: int) -> list[float]:
    """The wall time in ms of each of ``frames`` calls of ``step``, after ``warmup``."""
    for _ in range(warmup):
        step()
    out = []
    for _ in range(frames):
        t0 = time.perf_counter()
        step()
        out.append((time.perf_counter() - t0) * 1e3)
    return out


def time_prepared(
    prepared: Any, readback: bool, frames: int, warmup: int
) -> tuple[dict[str, Any], Any]:
    """`time_frames` of a prepared frame's ``run()``, with ``readback`` also its
    ``frame(into=)`` the last frame's arrays (no allocation in the loop); the statistics and
    that last `Frame` (None without readback, after waiting for the last run)."""
    if not readback:
        res = time_frames(prepared.run, frames, warmup, prepared.gpu_ms)
        prepared.commands.wait()
        return res, None
    prepared.run()
    last = prepared.frame()

    def step() -> None:
        prepared.run()
        prepared.frame(into=last)

    return time_frames(step, frames, warmup, prepared.gpu_ms), last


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
    out: dict[str, Any] = dict(stats(wall))
    out["frames"] = frames
    out["gpu_ms"] = {k: round(statistics.median(v), 3) for k, v in passes.items()}
    out["python_cpu_ms"] = round(statistics.median(cpu), 3)
    return out


def alternated(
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
    ``other``'s statistics, and ``base_ms_median`` and ``base_gpu_ms`` (``base``'s median
    time per GPU label). ``other_renderer``: render ``other`` with that renderer (another
    setting of the same size) instead."""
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
            base_gpu: dict[str, list[float]] = {}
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
                    for name, ms in plain.gpu_ms().items():
                        base_gpu.setdefault(name, []).append(ms)
        finally:
            variant.close()
    finally:
        plain.close()
    res: dict[str, Any] = dict(stats(t_other))
    res["frames"] = frames
    res["gpu_ms"] = {k: round(statistics.median(v), 3) for k, v in gpu.items()}
    res["python_cpu_ms"] = round(statistics.median(cpu), 3)
    res["base_ms_median"] = round(statistics.median(t_plain), 3)
    res["base_gpu_ms"] = {k: round(statistics.median(v), 3) for k, v in base_gpu.items()}
    return res


def image_difference(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    d = np.abs(a[..., :3].astype(int) - b[..., :3].astype(int))
    return {
        "mean_abs_lsb": round(float(d.mean()), 4),
        "max_abs_lsb": int(d.max()),
        "pixels_over_2lsb": round(float((d.max(axis=-1) > 2).mean()), 5),
    }


def cpu_name() -> str:
    """The CPU's model name (``/proc/cpuinfo``), since a batch's speed depends on it."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"
