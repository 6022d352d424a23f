"""The depth-pyramid micro-benchmark's rows, with its peers (moderngl in its own process and
numpy), at a small size."""

import pytest

from vkrender.benchmarks.pyramid_bench import bench_depth_pyramid


def test_rows_with_the_peer() -> None:
    pytest.importorskip("moderngl")
    rows = bench_depth_pyramid([(33, 17)], 2, 1, None, peer="moderngl", upload=64)
    got = {(r.get("renderer", "vkrender"), r["variant"]): r for r in rows}
    assert set(got) == {
        ("vkrender", "gpu-copy"),
        ("vkrender", "levels"),
        ("vkrender", "single"),
        ("vkrender", "levels-after-upload"),
        ("moderngl", "one-draw-a-level"),
        ("numpy", "host"),
        ("numpy", "host-exact"),
    }
    for (who, variant), r in got.items():
        assert r["workload"] == "depth-pyramid-33x17" and r["ms_min"] <= r["ms_median"]
        if who == "vkrender" and variant != "gpu-copy":
            assert r["vs_gl"] > 0 and r["vs_numpy"] > 0 and r["dispatches"] > 0
    assert got[("moderngl", "one-draw-a-level")]["frames"] == 4  # half before ours, half after
