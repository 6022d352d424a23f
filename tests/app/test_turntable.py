"""`vkrender turntable SCENE -o DIR --frames N`: N frames on the orbit, each the library's
render from the camera at angle 2πk/N, the scene's centre at the image centre, and a
progress bar with frames/s and ETA on stderr."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from vkrender import turntable
from vkrender.io import gltf, gltf_assets, scene_file

ROOT = Path(__file__).resolve().parents[2]
W, H = 64, 48


def cli(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "vkrender", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        env=env,
    )


def one_line_error(proc: subprocess.CompletedProcess) -> str:
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("vkrender: error: "), proc.stderr
    assert "Traceback" not in proc.stderr
    return lines[0]


@pytest.fixture(scope="module")
def spot_glb(tmp_path_factory):
    return gltf_assets.textured_spot(tmp_path_factory.mktemp("turntable") / "spot.glb")


def test_turntable_frames_are_the_orbit_with_progress(tmp_path, renderer, spot_glb):
    frames = 4
    out, gif = tmp_path / "frames", tmp_path / "spin.gif"
    proc = cli("turntable", str(spot_glb), "-o", str(out), "--frames", str(frames),
               "--width", str(W), "--height", str(H), "--gif", str(gif))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert f"wrote {frames} frames to {out.resolve()}" in proc.stdout
    names = sorted(p.name for p in out.iterdir())
    assert names == [f"frame_{k:04d}.png" for k in range(frames)]  # nothing else left
    # The progress bar (tqdm, carriage-return updates): its last state is all frames done,
    # with the rate in frames/s and the ETA.
    last = proc.stderr.replace("\r", "\n").strip().splitlines()[-1]
    assert f"{frames}/{frames}" in last and "100%" in last, proc.stderr
    assert "frames/s" in last and "ETA 00:00" in last, last
    assert "ETA" in proc.stderr.split(f"{frames}/{frames}")[0]  # shown while running too

    loaded = gltf.load(spot_glb)
    lo, hi = loaded.bounds
    assert np.allclose(turntable.scene_bounds(loaded.scene), loaded.bounds)
    centre, radius = (lo + hi) / 2, np.linalg.norm(hi - lo) / 2
    images = [np.asarray(Image.open(out / n)) for n in names]
    heights, distances = [], []
    for k, image in enumerate(images):
        camera = turntable.orbit_camera(loaded.bounds, k, frames, W / H)
        offset = np.asarray(camera.eye) - centre
        # On the orbit: azimuth 2πk/N about +Y from +Z, a fixed height and distance.
        azimuth = math.atan2(offset[0], offset[2]) % (2 * math.pi)
        assert math.isclose(azimuth, 2 * math.pi * k / frames, abs_tol=1e-9), (k, azimuth)
        heights.append(offset[1])
        distances.append(np.linalg.norm(offset))
        # numpy projection: the centre of the bounds lands on the image centre, and the
        # bounding sphere's extreme points (along the view's right and up) stay in view.
        vp = camera.view_projection(W / H)
        clip = vp @ np.r_[centre, 1.0]
        assert np.allclose(clip[:2] / clip[3], 0.0, atol=1e-9)
        view_dir = -offset / np.linalg.norm(offset)
        right = np.cross(view_dir, (0.0, 1.0, 0.0))
        right /= np.linalg.norm(right)
        up = np.cross(right, view_dir)
        for edge in (centre + radius * right, centre - radius * up, centre + radius * up):
            c = vp @ np.r_[edge, 1.0]
            assert np.all(np.abs(c[:2] / c[3]) < 1.0)
        # The image is the library's render of that camera, byte for byte.
        want = renderer(W, H).render(loaded.scene, camera).color
        assert np.array_equal(image, want), k
    assert np.allclose(heights, heights[0]) and np.allclose(distances, distances[0])
    assert heights[0] > 0
    for a in range(frames):  # the camera did move: every frame differs from the others
        for b in range(a + 1, frames):
            assert not np.array_equal(images[a], images[b])

    with Image.open(gif) as g:
        assert g.n_frames == frames and g.size == (W, H)
        for k in range(frames):
            g.seek(k)
            rgb = np.asarray(g.convert("RGB")).astype(int)
            # GIF holds 256 colours a frame: close to the PNG, far from any other frame.
            assert np.abs(rgb - images[k][..., :3]).mean() < 2.0
            other = images[(k + 1) % frames][..., :3]
            assert np.abs(rgb - other).mean() > 2 * np.abs(rgb - images[k][..., :3]).mean()


def test_turntable_keeps_an_off_origin_sphere_centred(tmp_path):
    """A lone sphere away from the origin: its silhouette's centroid is the image centre in
    every frame (the orbit looks at the bounds' centre), at the same size."""
    scene = tmp_path / "ball.toml"
    scene.write_text(
        '[[objects]]\nshape = "sphere"\nsegments = 32\nrings = 16\n'
        "translate = [3.0, 1.5, -2.0]\n"
        '[[lights]]\ntype = "directional"\ndirection = [-0.3, -1.0, -0.2]\n'
    )
    out = tmp_path / "frames"
    proc = cli("turntable", str(scene), "-o", str(out), "--frames", "3",
               "--width", str(W), "--height", str(H), "--technique", "deferred")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "deferred" in proc.stdout
    sf = scene_file.load(scene)
    background = np.asarray(sf.scene.background)
    areas = []
    for k in range(3):
        image = np.asarray(Image.open(out / f"frame_{k:04d}.png"))
        mask = np.any(image[..., :3] != np.round(background * 255), axis=2)
        rows, cols = np.nonzero(mask)
        assert abs(rows.mean() - (H - 1) / 2) < 0.5 and abs(cols.mean() - (W - 1) / 2) < 0.5
        areas.append(mask.sum())
    assert max(areas) - min(areas) <= 0.02 * max(areas) and areas[0] > 0.1 * W * H


FFMPEG = turntable.ffmpeg_program()


@pytest.mark.skipif(FFMPEG is None, reason="needs ffmpeg: make installs imageio-ffmpeg")
def test_mp4_holds_the_frames(tmp_path, spot_glb):
    """With an ffmpeg (on PATH, or imageio-ffmpeg's, which `make test` installs), --mp4
    writes an H.264 movie of the frames (an odd size padded to even): decoded again by
    ffmpeg, each frame is close to its PNG."""
    out, movie = tmp_path / "frames", tmp_path / "spin.mp4"
    w, h = 65, 37
    proc = cli("turntable", str(spot_glb), "-o", str(out), "--frames", "3", "--width", str(w),
               "--height", str(h), "--mp4", str(movie))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert str(movie.resolve()) in proc.stdout
    raw = subprocess.run(
        [str(FFMPEG), "-loglevel", "error", "-i", str(movie), "-f", "rawvideo", "-pix_fmt",
         "rgb24", "-"],
        capture_output=True,
        check=True,
    ).stdout  # fmt: skip
    decoded = np.frombuffer(raw, np.uint8).reshape(-1, h + 1, w + 1, 3)[:, :h, :w].astype(int)
    assert len(decoded) == 3
    pngs = [np.asarray(Image.open(out / f"frame_{k:04d}.png"))[..., :3] for k in range(3)]
    for k in range(3):
        error = np.abs(decoded[k] - pngs[k]).mean()
        # 4:2:0 chroma and H.264 quantisation: measured 1.06-1.35 levels, against 2.9-3.3
        # from the next frame's PNG.
        assert error < 2.0, (k, error)
        assert error < 0.6 * np.abs(decoded[k] - pngs[(k + 1) % 3]).mean()
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_mp4_without_ffmpeg_says_what_to_install(tmp_path, spot_glb):
    """No ffmpeg on PATH and no imageio-ffmpeg (shadowed by a package that fails to import):
    one line naming both ways to install one, before anything is rendered."""
    empty = tmp_path / "bin"
    empty.mkdir()
    shadow = tmp_path / "site" / "imageio_ffmpeg"
    shadow.mkdir(parents=True)
    (shadow / "__init__.py").write_text("raise ImportError('hidden by the test')\n")
    env = {**os.environ, "PATH": str(empty), "PYTHONPATH": str(shadow.parent)}
    out = tmp_path / "frames"
    proc = cli("turntable", str(spot_glb), "-o", str(out), "--frames", "2",
               "--mp4", str(tmp_path / "spin.mp4"), env=env)  # fmt: skip
    line = one_line_error(proc)
    assert "apt-get install ffmpeg" in line and "vkrender[video]" in line
    assert not out.exists() and not (tmp_path / "spin.mp4").exists()


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--frames", "0"], ["--frames", "at least 1"]),
        (["--gif", "{tmp}/spin.png"], ["--gif", "expected a .gif file"]),
        (["--fps", "0"], ["--fps"]),
    ],
)
def test_turntable_bad_options_are_one_line(tmp_path, spot_glb, extra, words):
    args = [a.replace("{tmp}", str(tmp_path)) for a in extra]
    proc = cli("turntable", str(spot_glb), "-o", str(tmp_path / "frames"), *args)
    line = one_line_error(proc)
    for word in words:
        assert word in line, line
    assert not (tmp_path / "frames").exists()


def test_turntable_refuses_a_file_as_its_folder(tmp_path, spot_glb):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    line = one_line_error(cli("turntable", str(spot_glb), "-o", str(target), "--frames", "1"))
    assert "is a file" in line and str(target) in line


def test_turntable_tone_options_reach_every_frame(tmp_path, spot_glb):
    """--tonemap / --exposure: each frame equals the library's render with that tone."""
    from vkrender.renderer import Renderer

    out = tmp_path / "frames"
    proc = cli("turntable", str(spot_glb), "-o", str(out), "--frames", "2", "--width", str(W),
               "--height", str(H), "--tonemap", "aces", "--exposure", "1.5")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    loaded = gltf.load(spot_glb)
    with Renderer(W, H, tonemap="aces", exposure=1.5) as r:
        for k in range(2):
            want = r.render(loaded.scene, turntable.orbit_camera(loaded.bounds, k, 2, W / H))
            got = np.asarray(Image.open(out / f"frame_{k:04d}.png"))
            assert np.array_equal(got, want.color), k


def test_turntable_msaa_reaches_every_frame(tmp_path, spot_glb):
    """--msaa 4: each frame equals the library's multisampled render of that orbit step."""
    from vkrender.renderer import Renderer

    out = tmp_path / "frames"
    proc = cli("turntable", str(spot_glb), "-o", str(out), "--frames", "2", "--width", str(W),
               "--height", str(H), "--msaa", "4")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    loaded = gltf.load(spot_glb)
    with Renderer(W, H, msaa=4) as r:
        for k in range(2):
            want = r.render(loaded.scene, turntable.orbit_camera(loaded.bounds, k, 2, W / H))
            got = np.asarray(Image.open(out / f"frame_{k:04d}.png"))
            assert np.array_equal(got, want.color), k
    line = one_line_error(cli("turntable", str(spot_glb), "-o", str(tmp_path / "d"),
                              "--msaa", "4", "--technique", "deferred"))  # fmt: skip
    assert "anti-aliases the forward technique only" in line
