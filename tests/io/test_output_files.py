"""`vkrender render -o out.exr / out.npy` stores the frame's linear radiance: read back with
the OpenEXR library (or numpy), it equals the library's ``frame.linear`` within half-float
rounding (half), exactly (float, npy)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import OpenEXR
import pytest

from vkrender import AO, Renderer, default_scene
from vkrender.io import scene_file

ROOT = Path(__file__).resolve().parents[2]
W, H = 96, 54
HALF_RELATIVE = 2.0**-11  # round to nearest, 10 stored mantissa bits
HALF_SUBNORMAL_STEP = 2.0**-24  # spacing below 2^-14; round to nearest: half of it
HALF_NORMAL_MIN = 2.0**-14


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "vkrender", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )


def read_exr(path: Path) -> tuple[np.ndarray, list[str]]:
    """The RGBA pixels and the channel names as the OpenEXR library reads them."""
    with OpenEXR.File(str(path)) as exr:
        names = sorted(c.name for c in exr.header()["channels"])
        return np.array(exr.channels()["RGBA"].pixels), names


@pytest.fixture(scope="module")
def linear():
    """The library's linear frame of the default scene at W×H as `vkrender render` renders
    it (scenes/default.toml's [render]: deferred, with GTAO); some values above 1: the
    specular highlights, which a clamped PNG loses."""
    scene, camera = default_scene()
    with Renderer(W, H, ambient_occlusion=AO("gtao"), validation=True) as r:
        frame = r.render(scene, camera, technique="deferred")
    assert frame.linear.dtype == np.float32 and frame.linear.max() > 1.0
    return frame.linear


def assert_no_temporaries(folder: Path) -> None:
    assert not [p.name for p in folder.iterdir() if p.name.startswith(".")]


def test_exr_half_round_trips_within_half_precision(tmp_path, linear):
    out = tmp_path / "frame.exr"
    proc = cli("render", "-o", str(out), "--width", str(W), "--height", str(H))
    assert proc.returncode == 0, proc.stderr
    assert str(out.resolve()) in proc.stdout
    pixels, names = read_exr(out)
    assert names == ["A", "B", "G", "R"] and pixels.dtype == np.float16
    assert pixels.shape == linear.shape
    got = pixels.astype(np.float64)
    want = linear.astype(np.float64)
    normal = np.abs(want) >= HALF_NORMAL_MIN
    relative = np.abs(got - want)[normal] / np.abs(want)[normal]
    assert relative.max() <= HALF_RELATIVE, relative.max()
    assert np.abs(got - want)[~normal].max(initial=0.0) <= HALF_SUBNORMAL_STEP / 2
    assert not np.array_equal(got, want)  # half did round: the file is not float32
    assert_no_temporaries(tmp_path)


def test_exr_float_and_npy_hold_the_linear_frame_exactly(tmp_path, linear):
    exr, npy = tmp_path / "frame.exr", tmp_path / "frame.npy"
    size = ["--width", str(W), "--height", str(H)]
    proc = cli("render", "-o", str(exr), "--exr-type", "float", *size)
    assert proc.returncode == 0, proc.stderr
    pixels, names = read_exr(exr)
    assert pixels.dtype == np.float32 and names == ["A", "B", "G", "R"]
    assert np.array_equal(pixels, linear)
    proc = cli("render", "--out", str(npy), *size)
    assert proc.returncode == 0, proc.stderr
    stored = np.load(npy, allow_pickle=False)
    assert stored.dtype == np.float32 and np.array_equal(stored, linear)
    assert_no_temporaries(tmp_path)


def test_linear_beyond_half_is_refused_for_half_and_kept_by_float(tmp_path, renderer):
    """A light of L_i = 10^6 one unit above a white floor: ~3·10^5 in the linear frame,
    beyond half's 65504. Half output says so and writes nothing; float keeps it exactly."""
    scene = tmp_path / "bright.toml"
    scene.write_text(
        "[camera]\neye = [0.0, 3.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n"
        '[[objects]]\nshape = "plane"\nsize = 4.0\n'
        '[[lights]]\ntype = "point"\nposition = [0.0, 1.0, 0.0]\nintensity = 1000000.0\n'
    )
    out = tmp_path / "bright.exr"
    proc = cli("render", str(scene), "-o", str(out), "--width", "32", "--height", "32")
    assert proc.returncode == 2
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("vkrender: error: "), proc.stderr
    assert "65504" in lines[0] and "--exr-type float" in lines[0] and str(out) in lines[0]
    assert not out.exists() and "Traceback" not in proc.stderr
    assert_no_temporaries(tmp_path)
    proc = cli("render", str(scene), "-o", str(out), "--width", "32", "--height", "32",
               "--exr-type", "float")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    sf = scene_file.load(scene)
    want = renderer(32, 32).render(sf.scene, sf.camera).linear
    assert want.max() > 65504 and np.array_equal(read_exr(out)[0], want)


@pytest.mark.parametrize(
    "target, words",
    [
        ("{tmp}/frame.exr2", ["unsupported extension '.exr2'", ".exr, .npy"]),
        ("{tmp}/frame", ["unsupported extension '(none)'"]),
        ("/proc/vkrender/frame.exr", ["/proc/vkrender/frame.exr"]),
        ("/proc/vkrender/frame.npy", ["/proc/vkrender/frame.npy"]),
    ],
)
def test_bad_linear_outputs_are_one_line_exit_2(tmp_path, target, words):
    out = target.replace("{tmp}", str(tmp_path))
    proc = cli("render", "-o", out, "--width", "16", "--height", "16")
    assert proc.returncode == 2 and proc.stdout == ""
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("vkrender: error: "), proc.stderr
    assert "Traceback" not in proc.stderr
    for word in words:
        assert word in lines[0], lines[0]
    assert list(tmp_path.iterdir()) == []


def test_cubemap_refuses_a_linear_output(tmp_path):
    proc = cli("render", "--cubemap", "-o", str(tmp_path / "cube.exr"), "--cube-size", "8")
    assert proc.returncode == 2 and "--cubemap writes a PNG cross" in proc.stderr
    assert list(tmp_path.iterdir()) == []
