"""`vkrender render --technique path`: the command's image equals the API's, and bad path
options are refused before the device opens."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable

import numpy as np

from vkrender.scene.scene import default_scene


def test_cli_path_render(tmp_path, renderer: Callable) -> None:
    """`vkrender render --technique path`: the PNG equals the API's frame of the same
    samples, bounces and seed (progress in runs of a few samples changes nothing); bad
    options are one error line, exit status 2, before the device opens."""
    out = tmp_path / "p.png"
    args = [
        sys.executable,
        "-m",
        "vkrender",
        "render",
        "--technique",
        "path",
        "--width",
        "32",
        "--height",
        "18",
        "--samples",
        "6",
        "--bounces",
        "2",
        "--seed",
        "3",
        "--quiet",
    ]
    proc = subprocess.run([*args, "-o", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    from PIL import Image

    scene, cam = default_scene()
    want = renderer(32, 18).render(scene, cam, technique="path", samples=6, bounces=2, seed=3)
    assert np.array_equal(np.asarray(Image.open(out)), want.color)
    for extra, message in (
        (["--samples", "0"], "samples"),
        (["--bounces", "0"], "bounces"),
        (["--format", "rgb565"], "output formats"),
        (["--aov", "z_depth"], "aovs z_depth"),
        (["--background", "transparent"], "opaque"),
    ):
        bad = subprocess.run([*args, *extra, "-o", str(out)], capture_output=True, text=True)
        assert bad.returncode == 2 and message in bad.stderr and "Traceback" not in bad.stderr
