"""`vkrender bench --stress`: random work runs without errors and reports what it did."""

from __future__ import annotations

from vkrender.cli import main as cli_main
from vkrender.stress import random_scene, run_stress


def test_a_short_stress_run_has_no_errors():
    """A few seconds of random scenes, sizes, formats and techniques under validation (a
    message counts as an error): frames are made, repeats are byte-identical, and the
    report holds the RSS figures it promises."""
    report = run_stress(0.05, warmup_s=1.0)
    assert report.errors == 0 and report.warmup["errors"] == 0, report.error_samples
    assert report.frames > 0 and report.renderers > 0
    assert report.repeats_checked > 0 and report.nondeterministic == 0
    d = report.as_dict()
    assert d["rss_first_mb"] > 0 and d["rss_start_mb"] > 0 and d["rss_end_mb"] > 0


def test_random_scenes_are_reproducible_from_the_seed():
    import numpy as np

    a, ca = random_scene(np.random.default_rng(3))
    b, cb = random_scene(np.random.default_rng(3))
    assert [i.material for i in a.instances] == [i.material for i in b.instances]
    assert a.lights == b.lights and np.array_equal(ca.eye, cb.eye)


def test_stress_needs_positive_minutes(capsys):
    assert cli_main(["bench", "--stress", "0"]) == 2
    assert "positive number of minutes" in capsys.readouterr().err
