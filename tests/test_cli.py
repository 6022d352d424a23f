"""The ``vkrender`` command renders a picture a person would recognise as lit spheres."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

from vkrender import default_scene

ROOT = Path(__file__).resolve().parents[1]


def test_render_writes_png_of_lit_spheres(tmp_path):
    out = tmp_path / "render.png"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "vkrender",
            "render",
            "--out",
            str(out),
            "--width",
            "320",
            "--height",
            "180",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr
    assert str(out.resolve()) in proc.stdout
    img = np.asarray(Image.open(out))
    assert img.shape == (180, 320, 4)
    # The spheres: lit (bright, coloured) pixels exist, and the red sphere is red.
    rgb = img[..., :3].astype(int)
    assert (rgb.max(axis=2) > 200).sum() > 50
    scene, camera = default_scene()
    red = scene.instances[1]
    centre = red.transform[:3, 3]
    clip = camera.view_projection(320 / 180) @ np.r_[centre, 1.0]
    x = int((clip[0] / clip[3] + 1) / 2 * 320)
    y = int((clip[1] / clip[3] + 1) / 2 * 180)
    r, g, b = rgb[y, x]
    assert r > 2 * g and r > 2 * b, (r, g, b)


def test_info_names_the_device():
    proc = subprocess.run(
        [sys.executable, "-m", "vkrender", "info"],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    assert proc.returncode == 0 and "llvmpipe" in proc.stdout
