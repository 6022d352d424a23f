"""The scaling sweep (`vkrender.benchmarks.scaling`) and its fits and pictures
(`vkrender.benchmarks.scaling_plot`): the line fit against lines of known slope and
intercept, the sweep's points and rows on a tiny sweep, the PNGs' sizes, the scaled workload
the peer's process builds, and the pyramids that stand beside vkrender's.

Speed is never asserted here; ``bench --scaling`` measures it.
"""

from __future__ import annotations

import functools
import json
import math
import struct
from pathlib import Path

import matplotlib  # the bench and test extras' dependency: the pictures need it
import numpy as np
import pytest

from reference.hiz import build as reference_pyramid
from vkrender.benchmarks.peers.process import run_peer
from vkrender.benchmarks.peers.pyramid import numpy_pyramid
from vkrender.benchmarks.scaling import (
    Point,
    pyramid_rows,
    run_sweep,
    scaling_row,
    sweep_points,
)
from vkrender.benchmarks.scaling_plot import (
    DPI,
    PYRAMID_FIGSIZE,
    SCALING_FIGSIZE,
    fit_line,
    fit_table,
    fits,
    plot_pyramid,
    plot_scaling,
)
from vkrender.options import PYRAMID_METHODS
from vkrender.renderer import Renderer
from vkrender.scene.workloads import spheres_1080p

TINY_BASE = ((12, 6), (48, 27), 4)


def test_fit_recovers_a_known_line_exactly() -> None:
    x = [0.5, 1.0, 2.5, 7.0, 11.0, 40.0]
    for slope, intercept in ((3.25, 1.75), (-0.125, 250.0), (1e-3, -4.0)):
        f = fit_line(x, [slope * v + intercept for v in x])
        assert abs(f.slope - slope) <= 1e-9
        assert abs(f.intercept - intercept) <= 1e-9
        assert abs(f.r2 - 1.0) <= 1e-9
        assert f.points == len(x)


def test_fit_of_scattered_points_is_numpys_least_squares() -> None:
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 100, 12)
    y = 0.7 * x + 5 + rng.normal(0, 4, 12)
    f = fit_line(x, y)
    slope, intercept = np.polyfit(x, y, 1)
    residual = y - (slope * x + intercept)
    r2 = 1 - (residual**2).sum() / ((y - y.mean()) ** 2).sum()
    assert f.slope == pytest.approx(slope, abs=1e-9)
    assert f.intercept == pytest.approx(intercept, abs=1e-9)
    assert f.r2 == pytest.approx(r2, abs=1e-9)
    assert 0 < f.r2 < 1


@pytest.mark.parametrize("x, y", [([1.0], [2.0]), ([2.0, 2.0], [1.0, 3.0]), ([1, 2], [1])])
def test_fit_refuses_what_defines_no_line(x: list[float], y: list[float]) -> None:
    with pytest.raises(ValueError, match="fit_line needs"):
        fit_line(x, y)


def test_sweep_points_vary_one_thing_at_a_time_around_the_base() -> None:
    points = sweep_points([(8, 4), (12, 6)], [(32, 18)], [1, 4], base=TINY_BASE)
    base = Point(12, 6, 48, 27, 4, ("triangles", "pixels", "lights"))
    assert points == [
        base,
        Point(8, 4, 48, 27, 4, ("triangles",)),
        Point(12, 6, 32, 18, 4, ("pixels",)),
        Point(12, 6, 48, 27, 1, ("lights",)),
    ]
    assert sweep_points([], [], [], base=TINY_BASE) == [base]  # an axis of the base alone
    with pytest.raises(ValueError, match="light counts must be >= 1"):
        sweep_points([], [], [0], base=TINY_BASE)


def test_tiny_sweep_rows_have_the_points_variables_and_timings() -> None:
    points = sweep_points([(8, 4)], [(32, 18)], [2], base=TINY_BASE)
    variants = ["forward", "deferred+readback"]
    emitted: list[dict] = []
    rows = run_sweep(points, variants, frames=2, warmup=1, emit=emitted.append)
    assert rows == emitted
    # One renderer a size: the base's size first, the other size's point last.
    base, fewer_triangles, smaller, fewer_lights = points
    ordered = [base, fewer_triangles, fewer_lights, smaller]
    assert [(r["segments"], r["width"], r["lights"], r["variant"]) for r in rows] == [
        (p.segments, p.width, p.lights, v) for p in ordered for v in variants
    ]
    for row, p in zip(rows, [p for p in ordered for _ in variants], strict=True):
        assert row["workload"] == "spheres-scaling" and row["renderer"] == "vkrender"
        assert row["scaling_axes"] == list(p.axes)
        assert row["triangles"] == spheres_1080p(p.segments, p.rings, p.lights)[0].triangle_count
        assert row["megapixels"] == pytest.approx(p.width * p.height / 1e6)
        assert row["lights_baked"] == p.lights  # a few lights: compiled into the pipelines
        assert row["frames"] == 2 and 0 < row["ms_min"] <= row["ms_median"] <= row["ms_max"]
        assert row["gpu_ms"] and row["device"]
    # Two points on each axis (the base and one more): a line each, for each variant.
    assert sorted((axis, label) for axis, label, _ in fits(rows)) == sorted(
        (axis, f"vkrender {v}") for axis in ("triangles", "pixels", "lights") for v in variants
    )
    assert fit_table(rows).count("\n") == 2 + 6 - 1


def _frame_rows() -> list[dict]:
    """Rows on all three axes and the pyramid's, on exact lines."""
    rows = []
    on_triangles = Point(96, 48, 1920, 1080, 32, ("triangles",))
    for n in (1, 8, 16):
        point = Point(96, 48, 1920, 1080, n, ("lights",))
        timed = {"ms_median": 10 + 2.0 * n, "lights_baked": n}
        rows.append(scaling_row(point, "vkrender", "forward", 1000, timed))
        rows.append(scaling_row(point, "moderngl", "forward", 1000, {"ms_median": 9.0 + 0.5 * n}))
    for n in (64, 128):  # past what a pipeline compiles in: a line of its own
        point = Point(96, 48, 1920, 1080, n, ("lights",))
        timed = {"ms_median": 100 + 3.0 * n, "lights_baked": 0}
        rows.append(scaling_row(point, "vkrender", "forward", 1000, timed))
    for tri in (1000, 5000):
        rows.append(scaling_row(on_triangles, "vkrender", "forward", tri, {"ms_median": tri / 100}))
    for mp in (0.5, 2.0):
        rows.append({"scaling_axes": ["pyramid"], "renderer": "numpy", "variant": "host",
                     "megapixels": mp, "ms_median": 3 * mp, "cpu": "AMD EPYC"})  # fmt: skip
    return rows


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    width, height = struct.unpack(">II", head[16:24])
    return width, height


def test_plots_are_pngs_of_their_stated_size(tmp_path: Path) -> None:
    assert matplotlib.__version__
    rows = _frame_rows()
    out = plot_scaling(rows, tmp_path / "images" / "scaling.png", note="test")
    assert _png_size(out) == (round(SCALING_FIGSIZE[0] * DPI), round(SCALING_FIGSIZE[1] * DPI))
    out = plot_pyramid(rows, tmp_path / "images" / "pyramid.png")
    assert _png_size(out) == (round(PYRAMID_FIGSIZE[0] * DPI), round(PYRAMID_FIGSIZE[1] * DPI))
    lights = {label: f for axis, label, f in fits(rows) if axis == "lights"}
    assert lights["vkrender forward"].slope == pytest.approx(2.0, abs=1e-9)
    assert lights["vkrender forward"].intercept == pytest.approx(10.0, abs=1e-9)
    assert lights["vkrender forward (buffer lights)"].slope == pytest.approx(3.0, abs=1e-9)
    assert lights["moderngl forward"].slope == pytest.approx(0.5, abs=1e-9)


def test_scaled_workload_keeps_the_standard_one_and_its_total_light() -> None:
    standard, _ = spheres_1080p()
    assert standard.triangle_count == 577538 and len(standard.lights) == 32
    assert all(light.intensity == 4 / math.pi for light in standard.lights)
    for n in (1, 7, 100):
        scene, _ = spheres_1080p(24, 12, n)
        assert len(scene.lights) == n
        assert sum(light.intensity for light in scene.lights) == pytest.approx(128 / math.pi)
    with pytest.raises(ValueError, match="segments >= 3"):
        spheres_1080p(2, 12, 4)


def test_peer_process_draws_the_scaled_workload_as_vkrender_does() -> None:
    (segments, rings), (w, h), n = TINY_BASE
    result, image = run_peer(
        "forward", 160, 90, frames=1, warmup=0, tessellation=(segments, rings), lights=n
    )
    scene, camera = spheres_1080p(segments, rings, n)
    with Renderer(160, 90) as r:
        ours = r.render(scene, camera, technique="forward").color
    d = np.abs(image[..., :3].astype(int) - ours[..., :3].astype(int))
    # The peer's measured difference from vkrender on spheres-1080p: max 1 LSB.
    assert d.max() <= 2 and d.mean() < 0.05
    assert not result["peer"]["vulkan_imported"]


@pytest.mark.parametrize("shape", [(32, 64), (16, 16), (1, 8)])
def test_numpy_pyramid_is_the_footprint_pyramid_at_power_of_two_sizes(shape) -> None:
    depth = np.random.default_rng(5).uniform(0, 1, shape).astype(np.float32)
    ours = numpy_pyramid(depth)
    ref = reference_pyramid(depth)
    assert len(ours) == len(ref)
    for (lo, hi), level in zip(ours, ref, strict=True):
        np.testing.assert_array_equal(lo, level[..., 0])
        np.testing.assert_array_equal(hi, level[..., 1])


def test_pyramid_rows_hold_vkrender_numpy_and_the_gl_peer_at_each_size() -> None:
    sizes = [(64, 32), (33, 17)]
    rows = pyramid_rows(sizes, frames=1, warmup=0, peer="moderngl")
    who = {(r["renderer"], r["variant"], r["width"], r["height"]) for r in rows}
    assert who == {
        (renderer, variant, w, h)
        for renderer, variant in [
            ("vkrender", "gpu-copy"),
            *(("vkrender", m) for m in PYRAMID_METHODS),
            ("numpy", "host"),
            ("moderngl", "one-draw-a-level"),
        ]
        for w, h in sizes
    }
    assert len(rows) == len(who)
    assert pyramid_rows([], frames=1, warmup=0, peer="moderngl") == []
    for r in rows:
        assert r["workload"] == "depth-pyramid-scaling" and r["scaling_axes"] == ["pyramid"]
        assert r["megapixels"] == pytest.approx(r["width"] * r["height"] / 1e6)
        assert r["ms_median"] > 0
        if r["renderer"] == "moderngl":  # in its own process, its 1×1 level numpy's
            assert r["top_matches_numpy"] and not r["vulkan_imported"]


def test_bench_scaling_writes_its_rows_and_the_fit_table(tmp_path, monkeypatch, capsys) -> None:
    from vkrender.benchmarks import bench, scaling

    # The command line sweeps around spheres-1080p itself; a tiny base keeps this fast.
    tiny = functools.partial(scaling.sweep_points, base=TINY_BASE)
    monkeypatch.setattr(scaling, "sweep_points", tiny)
    out = tmp_path / "out" / "scaling.jsonl"
    argv = ["--scaling", "--scaling-tessellations", "8x4", "--scaling-sizes", "--scaling-lights"]
    argv += [
        "--scaling-pyramid-sizes",
        "16x8",
        "32x16",
        "--scaling-frames",
        "1",
        "--json",
        str(out),
    ]
    assert bench.main([*argv, "--scaling-variants", "forward"]) == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    frames = [r for r in rows if r["workload"] == "spheres-scaling"]
    assert [(r["segments"], r["rings"]) for r in frames] == [(12, 6), (8, 4)]
    assert {r["renderer"] for r in rows if r["workload"] == "depth-pyramid-scaling"} == {
        "vkrender",
        "numpy",
    }
    printed = capsys.readouterr().out
    assert "| triangles | vkrender forward | " in printed
    assert "| pyramid | numpy host | " in printed
    assert bench.main(["--scaling", "--scaling-frames", "0"]) == 2
    assert bench.main(["--scaling", "--scaling-lights", "0"]) == 2
    assert "light counts must be >= 1" in capsys.readouterr().err
