"""``vkrender render`` of a scene file with a [render] table: the file's size, tone map,
exposure and technique fill in what the command line leaves out, and a flag given wins;
the PNG equals the library's frame rendered with the same options and settings."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

from vkrender.io import scene_file
from vkrender.renderer import Renderer

ROOT = Path(__file__).resolve().parents[2]
SCENE = """
[render]
technique = "deferred"
size = [48, 32]
tonemap = "reinhard"
exposure = 1.0

[camera]
eye = [0.0, 2.0, 5.0]
target = [0.0, 0.5, 0.0]

[[objects]]
shape = "sphere"
segments = 16
rings = 8

[[lights]]
type = "point"
position = [1.0, 3.0, 2.0]
intensity = 6.0
"""


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "vkrender", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )


def library_frame(path: Path, **settings: object) -> np.ndarray:
    sf = scene_file.load(path)
    s = sf.settings.with_(**settings)
    with Renderer(
        s.width, s.height, output_format=s.output_format, tonemap=s.tonemap,
        exposure=s.exposure, msaa=s.msaa, validation=True,
    ) as r:  # fmt: skip
        return r.render(sf.scene, sf.camera, sf.options).color


def test_the_render_table_fills_in_what_the_command_line_leaves_out(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    out = tmp_path / "s.png"
    proc = cli("render", str(path), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "(48x32, deferred, phong shading" in proc.stdout
    image = np.asarray(Image.open(out))
    assert image.shape == (32, 48, 4)
    assert np.array_equal(image, library_frame(path))
    clamp = library_frame(path, tonemap="clamp")
    assert not np.array_equal(image, clamp)  # the file's tone map shows in the image

    proc = cli("render", str(path), "--out", str(out), "--tonemap", "clamp", "--width", "40")
    assert proc.returncode == 0, proc.stderr
    assert "(40x32, deferred" in proc.stdout
    assert np.array_equal(
        np.asarray(Image.open(out)), library_frame(path, tonemap="clamp", width=40)
    )
