"""How frame time grows: ``python -m vkrender.benchmarks.bench --scaling``.

Around the standard workload (spheres-1080p: 96×48 spheres, 1920×1080, 32 lights) one
variable at a time: the triangles (the spheres' tessellation), the pixels (the render size)
and the lights (`vkrender.scene.workloads.spheres_1080p`'s light count, the scene's total
light kept); for each point, vkrender's variants and, with ``--peer moderngl``, the peer's,
each peer run in a process of its own right after vkrender's. Then the depth pyramid at each
of ``--scaling-pyramid-sizes``: vkrender's methods and a GPU copy
(`vkrender.benchmarks.pyramid_bench.bench_depth_pyramid`), and the lecture's one draw a level in
OpenGL and numpy on the host (`vkrender.benchmarks.peers.pyramid`). Every result one JSON
row (`scaling_row`); `vkrender.benchmarks.scaling_plot` fits and draws them.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from ..renderer import Renderer
from ..scene.workloads import SPHERES_1080P_SIZE, spheres_1080p
from .peers.process import run_peer
from .peers.pyramid import numpy_pyramid, random_depth, run_gl_pyramid
from .pyramid_bench import bench_depth_pyramid
from .timing import cpu_name, image_difference, time_frames, time_prepared

AXES = ("triangles", "pixels", "lights")
BASE_TESSELLATION = (96, 48)
BASE_LIGHTS = 32
WORKLOAD = "spheres-scaling"
PYRAMID_WORKLOAD = "depth-pyramid-scaling"


@dataclass(frozen=True)
class Point:
    """One configuration of the sweep, and the axes whose line it lies on."""

    segments: int
    rings: int
    width: int
    height: int
    lights: int
    axes: tuple[str, ...]


def sweep_points(
    tessellations: Iterable[tuple[int, int]],
    sizes: Iterable[tuple[int, int]],
    light_counts: Iterable[int],
    base: tuple[tuple[int, int], tuple[int, int], int] = (
        BASE_TESSELLATION,
        SPHERES_1080P_SIZE,
        BASE_LIGHTS,
    ),
) -> list[Point]:
    """The sweep's configurations, each once: ``base`` ((segments, rings), (width, height),
    lights; the standard workload's) with one of them replaced. ``base`` itself comes first
    and lies on every axis."""
    (seg, rings), (w, h), n = base
    keyed: dict[tuple[int, int, int, int, int], list[str]] = {(seg, rings, w, h, n): []}
    for t in [(seg, rings), *tessellations]:
        keyed.setdefault((*t, w, h, n), []).append("triangles")
    for s in [(w, h), *sizes]:
        keyed.setdefault((seg, rings, *s, n), []).append("pixels")
    for k in [n, *light_counts]:
        if k < 1:
            raise ValueError(f"scaling: light counts must be >= 1, got {k}")
        keyed.setdefault((seg, rings, w, h, k), []).append("lights")
    return [Point(*key, axes=tuple(dict.fromkeys(axes))) for key, axes in keyed.items()]


def scaling_row(point: Point, renderer: str, variant: str, triangles: int, result: dict) -> dict:
    """A sweep result as a JSON row: ``result``'s timings, and the point's variables (over
    the peer's own names for them)."""
    return {
        **result,
        "workload": WORKLOAD,
        "scaling_axes": list(point.axes),
        "renderer": renderer,
        "variant": variant,
        "segments": point.segments,
        "rings": point.rings,
        "width": point.width,
        "height": point.height,
        "megapixels": round(point.width * point.height / 1e6, 6),
        "triangles": triangles,
        "lights": point.lights,
        "cpu": cpu_name(),
        "load_1min": round(os.getloadavg()[0], 2),
    }


def _measure(
    r: Renderer, point: Point, variant: str, frames: int, warmup: int
) -> tuple[dict, Any, int]:
    """vkrender's timed frames of ``variant`` at ``point``; its last frame (readback) or None."""
    technique, _, rb = variant.partition("+")
    scene, camera = spheres_1080p(point.segments, point.rings, point.lights)
    prepared = r.prepare(scene, camera, technique=technique, readback="color" if rb else False)
    try:
        res, last = time_prepared(prepared, bool(rb), frames, warmup)
        res["lights_baked"] = int(prepared.buffers.features.get("BAKED_LIGHTS", 0))
        res["device"] = r.device.info.name
        res["driver"] = f"{r.device.info.driver_name} {r.device.info.driver_info}"
        return res, last, scene.triangle_count
    finally:
        prepared.close()


def run_sweep(
    points: list[Point],
    variants: Iterable[str],
    frames: int,
    warmup: int,
    device: str | None = None,
    peer: str | None = None,
    emit: Callable[[dict], None] = lambda row: None,
) -> list[dict]:
    """Every point's rows, vkrender's and (with ``peer``) the peer's right after each; one
    renderer a size. Each row goes to ``emit`` as soon as it is measured."""
    rows: list[dict] = []

    def out(row: dict) -> None:
        rows.append(row)
        emit(row)

    for size in dict.fromkeys((p.width, p.height) for p in points):
        with Renderer(*size, device=device) as r:
            for point in (p for p in points if (p.width, p.height) == size):
                for variant in variants:
                    res, last, triangles = _measure(r, point, variant, frames, warmup)
                    out(scaling_row(point, "vkrender", variant, triangles, res))
                    if peer:
                        out(_peer_row(point, variant, frames, warmup, peer, triangles, last))
    return rows


def _peer_row(
    point: Point, variant: str, frames: int, warmup: int, peer: str, triangles: int, ours: Any
) -> dict:
    """The peer's row of ``variant`` at ``point``, measured in a process of its own."""
    technique, _, rb = variant.partition("+")
    result, image = run_peer(
        technique,
        point.width,
        point.height,
        frames,
        warmup,
        readback=bool(rb),
        peer=peer,
        tessellation=(point.segments, point.rings),
        lights=point.lights,
    )
    result.pop("samples", None)
    if ours is not None:
        result["image_vs_vkrender"] = image_difference(image, ours.color)
    return scaling_row(point, peer, variant, triangles, result)


def pyramid_rows(
    sizes: list[tuple[int, int]],
    frames: int,
    warmup: int,
    device: str | None = None,
    peer: str | None = None,
) -> list[dict]:
    """The depth pyramid at each size: vkrender's methods and its GPU copy, numpy on the
    host, and (with ``peer``) the lecture's one draw a level in OpenGL in its own process."""
    if not sizes:
        return []
    rows = []
    for row in bench_depth_pyramid(sizes, frames, warmup, device, upload=None):
        rows.append({**row, "renderer": "vkrender"})
    for w, h in sizes:
        depth = random_depth(w, h)
        res = time_frames(functools.partial(numpy_pyramid, depth), frames, warmup)
        rows.append({"width": w, "height": h, "renderer": "numpy", "variant": "host", **res})
    if peer:
        rows += run_gl_pyramid(sizes, frames, warmup)
    base = {"workload": PYRAMID_WORKLOAD, "scaling_axes": ["pyramid"], "cpu": cpu_name()}
    return [
        {
            **row,
            **base,
            "megapixels": round(row["width"] * row["height"] / 1e6, 6),
            "load_1min": round(os.getloadavg()[0], 2),
        }
        for row in rows
    ]
