"""The AOV micro-benchmark: what each per-pixel output adds to a ``spheres-1080p`` frame.

For forward and deferred, each AOV alone and all four together are timed against the
colour-only frame (both with ``readback="color"`` and a transparent background, so only the
AOVs differ), frames alternating so a drift of the shared machine's speed weighs on both
alike. A frame's time is its submission, wait and `PreparedFrame.frame` (the host's decode
of the AOVs is part of their cost). Each frame is written into the arrays of the one before
(``frame(into)``), as a loop generating data does: a new `Frame` a call adds the page faults
of ~40 MB of fresh arrays at 1080p (~10 ms), which the loop pays once. Goal (issue 27): all
four ≤ 1.25× the colour frame.
"""

from __future__ import annotations

import time
from typing import Any

from ..options import AOVS
from ..renderer import Renderer
from ..scene.workloads import spheres_1080p
from .timing import stats

AOV_SETS: tuple[tuple[str, ...], ...] = (*((a,) for a in AOVS), AOVS)
"""Each AOV alone, then all four."""


def bench_aovs(
    width: int,
    height: int,
    frames: int,
    warmup: int,
    device: str | int | None = None,
    techniques: tuple[str, ...] = ("forward", "deferred"),
) -> list[dict[str, Any]]:
    """One row per technique and AOV set: its medians and ``vs_colour``, the ratio to the
    colour-only frame's median."""
    scene, camera = spheres_1080p()
    rows = []
    with Renderer(width, height, device=device, background="transparent") as r:
        for technique in techniques:
            for aovs in AOV_SETS:
                res = _alternated(r, scene, camera, technique, aovs, frames, warmup)
                rows.append(
                    {
                        "workload": "spheres-1080p-aovs",
                        "variant": f"{technique}+{'+'.join(aovs) if len(aovs) < 4 else 'all'}",
                        "width": width,
                        "height": height,
                        "triangles": scene.triangle_count,
                        "lights": len(scene.lights),
                        **res,
                    }
                )
    return rows


def _alternated(
    r: Renderer,
    scene: Any,
    camera: Any,
    technique: str,
    aovs: tuple[str, ...],
    frames: int,
    warmup: int,
) -> dict[str, Any]:
    """The AOV frame's statistics against the colour frame's, one of each a round."""
    plain = r.prepare(scene, camera, technique=technique, readback="color")
    try:
        with_aovs = r.prepare(scene, camera, technique=technique, readback="color", aovs=aovs)
        try:
            t_plain: list[float] = []
            t_aovs: list[float] = []
            cpu: list[float] = []
            out_plain = out_aovs = None
            for i in range(warmup + frames):
                t0 = time.perf_counter()
                plain.run()
                out_plain = plain.frame(out_plain)
                t1, c1 = time.perf_counter(), time.thread_time()
                with_aovs.run()
                out_aovs = with_aovs.frame(out_aovs)
                t2, c2 = time.perf_counter(), time.thread_time()
                if i >= warmup:
                    t_plain.append((t1 - t0) * 1e3)
                    t_aovs.append((t2 - t1) * 1e3)
                    cpu.append((c2 - c1) * 1e3)
            gpu, colour_gpu = with_aovs.gpu_ms(), plain.gpu_ms()
        finally:
            with_aovs.close()
    finally:
        plain.close()
    res: dict[str, Any] = dict(stats(t_aovs))
    res["colour_ms_median"] = stats(t_plain)["ms_median"]
    res["vs_colour"] = round(res["ms_median"] / res["colour_ms_median"], 3)
    res["python_cpu_ms"] = round(sorted(cpu)[len(cpu) // 2], 3)  # host: submit, wait, decode
    res["gpu_ms"] = {k: round(v, 3) for k, v in gpu.items()}
    # The device's share alone (the last frame's passes): the host's decode is the rest.
    res["colour_gpu_ms"] = {k: round(v, 3) for k, v in colour_gpu.items()}
    res["vs_colour_gpu"] = round(sum(gpu.values()) / sum(colour_gpu.values()), 3)
    res["frames"] = frames
    return res
