"""The depth-pyramid micro-benchmark's rows, with its peer (moderngl in its own process and
numpy), at a small size; the peer's numpy pyramid against the reference halving."""

import numpy as np
import pytest

from vkrender.benchmarks.peers.moderngl_pyramid import numpy_pyramid
from vkrender.benchmarks.pyramid_bench import bench_depth_pyramid


def test_numpy_peer_halves_by_2x2_down_to_1x1() -> None:
    d = np.arange(7 * 5, dtype=np.float32).reshape(5, 7)
    levels = numpy_pyramid(d)
    assert [lo.shape for lo, _ in levels] == [(5, 7), (2, 3), (1, 1)]
    lo, hi = levels[1]
    want_lo = np.minimum.reduce(
        [d[0:4:2, 0:6:2], d[1:4:2, 0:6:2], d[0:4:2, 1:6:2], d[1:4:2, 1:6:2]]
    )
    want_hi = np.maximum.reduce(
        [d[0:4:2, 0:6:2], d[1:4:2, 0:6:2], d[0:4:2, 1:6:2], d[1:4:2, 1:6:2]]
    )
    np.testing.assert_array_equal(lo, want_lo)
    np.testing.assert_array_equal(hi, want_hi)
    assert levels[2][0][0, 0] == want_lo[:, :2].min() and levels[2][1][0, 0] == want_hi[:, :2].max()


def test_rows_with_the_peer() -> None:
    pytest.importorskip("moderngl")
    rows = bench_depth_pyramid([(33, 17)], 2, 1, None, peer="moderngl", upload=64)
    got = {(r.get("renderer", "vkrender"), r["variant"]): r for r in rows}
    assert set(got) == {
        ("vkrender", "gpu-copy"),
        ("vkrender", "levels"),
        ("vkrender", "single"),
        ("vkrender", "levels-after-upload"),
        ("moderngl", "lecture-passes"),
        ("numpy", "2x2-halving"),
        ("numpy", "exact"),
    }
    for (who, variant), r in got.items():
        assert r["workload"] == "depth-pyramid-33x17" and r["ms_min"] <= r["ms_median"]
        if who == "vkrender" and variant != "gpu-copy":
            assert r["vs_gl"] > 0 and r["vs_numpy"] > 0 and r["dispatches"] > 0
    assert got[("moderngl", "lecture-passes")]["frames"] == 4  # half before ours, half after
