"""`vkrender bench --stress`: random work runs without errors and reports what it did."""

from __future__ import annotations

from vkrender.cli import main as cli_main
from vkrender.stress import random_scene, run_stress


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
    for when in ("first", "start", "end"):
        assert 0 < d[f"rss_in_use_{when}_mb"] <= d[f"rss_raw_{when}_mb"], (when, d)


def test_returning_free_pages_lowers_the_rss_a_kept_heap_holds():
    """The stress run's "in use" figure: after a large block is freed the kept heap
    (`host_heap.keep_freed_memory`) still holds its pages; handing them back lowers the RSS
    by most of the block."""
    import ctypes

    from vkrender.gpu import host_heap
    from vkrender.stress import rss_bytes, rss_in_use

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
