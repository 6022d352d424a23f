"""`vkrender bench --stress`: random work runs without errors and reports what it did."""

from __future__ import annotations

from vkrender.app.cli import main as cli_main
from vkrender.benchmarks.stress import random_scene, run_stress


def test_a_short_stress_run_has_no_errors():
    """A few seconds of random scenes, sizes, formats and techniques under validation (a
    message counts as an error): frames are made, repeats are byte-identical, and the
    report holds the RSS figures it promises."""
    report = run_stress(0.05, warmup_s=1.0, warmup_renderers=2)
    assert report.errors == 0 and report.warmup["errors"] == 0, report.error_samples
    assert report.frames > 0 and report.renderers > 0
    assert report.repeats_checked > 0 and report.nondeterministic == 0
    d = report.as_dict()
    assert report.warmup["renderers"] >= 2
    assert d["rss_in_use_samples"] >= 2  # the start and the end, and one per renderer
    for when in ("first", "start", "end"):
        assert 0 < d[f"rss_in_use_{when}_mb"] <= d["rss_raw_max_mb"], (when, d)


def test_in_use_trend_is_medians_of_the_first_and_last_minute_and_a_slope():
    """Samples every 10 s for 10 minutes of 100 MB + 1 MB/min with one outlier in each end
    window: the medians ignore the outliers, the slope is 1 MB/min."""
    from vkrender.benchmarks.stress import StressReport

    mb = 2**20
    report = StressReport()
    report.samples = [(t, int(100 * mb + t / 60 * mb)) for t in range(0, 601, 10)]
    report.samples[1] = (10, 300 * mb)
    report.samples[-2] = (590, 10 * mb)
    start, end, slope = report.in_use_trend()
    # first minute: 100, 100 1/6, ..., 101 with 300 in place of 100 1/6; last: 109 ... 110
    assert abs(start / mb - (100 + 4 / 6)) < 0.01 and abs(end / mb - (109 + 2 / 6)) < 0.01
    assert abs(slope * 60 / mb - 1.0) < 0.2
    assert report.as_dict()["rss_growth_pct"] == round(100 * (end - start) / start, 2)


def test_returning_free_pages_lowers_the_rss_a_kept_heap_holds():
    """The stress run's "in use" figure: after a large block is freed the kept heap
    (`host_heap.keep_freed_memory`) still holds its pages; handing them back lowers the RSS
    by most of the block."""
    import ctypes

    from vkrender.benchmarks.stress import rss_bytes, rss_in_use
    from vkrender.gpu import host_heap

    if not host_heap.keep_freed_memory():
        import pytest

        pytest.skip("not glibc: the heap cannot be kept or trimmed")
    libc = ctypes.CDLL(None)
    libc.malloc.restype = ctypes.c_void_p
    libc.free.argtypes = (ctypes.c_void_p,)
    blocks = [libc.malloc(64 << 10) for _ in range(1024)]  # 64 MB below the mmap threshold
    for b in blocks:
        ctypes.memset(b, 1, 64 << 10)
    for b in blocks:
        libc.free(b)
    kept = rss_bytes()
    assert kept - rss_in_use() > 32 << 20


def test_random_scenes_are_reproducible_from_the_seed():
    import numpy as np

    a, ca = random_scene(np.random.default_rng(3))
    b, cb = random_scene(np.random.default_rng(3))
    assert [i.material for i in a.instances] == [i.material for i in b.instances]
    assert a.lights == b.lights and np.array_equal(ca.eye, cb.eye)


def test_stress_needs_positive_minutes(capsys):
    assert cli_main(["bench", "--stress", "0"]) == 2
    assert "positive number of minutes" in capsys.readouterr().err


def test_stress_scenes_on_a_multisampled_renderer():
    """A multisampled renderer of the stress run draws random scenes forward only, with
    repeats byte-identical and no error (validation on)."""
    import numpy as np

    from vkrender.benchmarks.stress import StressReport, _one_scene
    from vkrender.renderer import Renderer

    report = StressReport()
    problems: list[str] = []
    rng = np.random.default_rng(5)
    with Renderer(64, 48, msaa=4) as renderer:
        for _ in range(4):
            _one_scene(renderer, rng, report, lambda where, exc: problems.append(f"{where}: {exc}"))
    assert not problems and report.scenes == 4
    assert all(
        name.startswith("forward/") and name.endswith("/msaa4") for name in report.techniques
    )
    assert report.repeats_checked == 4 and report.nondeterministic == 0
