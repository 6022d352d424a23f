"""``vkrender animate``: one PNG a frame at k / fps seconds through the animation's last
keyframe, each equal to a fresh render of the file loaded at that time, seen by the
camera of time 0 (posing one prepared frame draws what a new load draws; a deformed
mesh's shadow differs by the plane fitted at time 0), for a rigid, a morphing and a skinned asset;
bad choices are refused before anything renders."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from vkrender.app.animate import frame_times
from vkrender.app.cli import main
from vkrender.gltf import load
from vkrender.io import gltf_assets as A

W, H = 64, 48


def test_frame_times_reach_the_last_keyframe():
    np.testing.assert_allclose(frame_times(3.0, 4.0), np.arange(13) / 4.0)
    np.testing.assert_allclose(frame_times(2.9, 2.0), [0.0, 0.5, 1.0, 1.5, 2.0, 2.5])
    np.testing.assert_allclose(frame_times(0.0, 24.0), [0.0])
    np.testing.assert_allclose(frame_times(3.0, 10.0, frames=3), [0.0, 0.1, 0.2])
    for fps in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="--fps"):
            frame_times(1.0, fps)
    with pytest.raises(ValueError, match="--frames"):
        frame_times(1.0, 1.0, frames=0)


@pytest.mark.parametrize(
    "asset, animation, fps",
    [("animated_boxes", 0, 2.0), ("animated_boxes", 1, 3.0), ("morphing_plane", 0, 2.0),
     ("skinned_column", 0, 2.0)],
)  # fmt: skip
def test_each_frame_is_the_file_loaded_at_its_time(tmp_path, renderer, asset, animation, fps):
    path = getattr(A, asset)(tmp_path / f"{asset}.glb")
    out = tmp_path / "frames"
    code = main(["animate", str(path), "-o", str(out), "--animation", str(animation),
                 "--fps", str(fps), "--width", str(W), "--height", str(H)])  # fmt: skip
    assert code == 0
    loaded = load(path, animation=animation)
    camera = loaded.camera()  # framing the pose at 0, kept for every frame
    times = np.arange(int(np.floor(loaded.animations[animation].duration * fps + 1e-9)) + 1) / fps
    files = sorted(out.glob("frame_*.png"))
    assert [f.name for f in files] == [f"frame_{k:04d}.png" for k in range(len(times))]
    assert len(times) >= 3
    frames = []
    for file, t in zip(files, times, strict=True):
        got = np.asarray(Image.open(file))
        posed = load(path, animation=animation, time=float(t))
        want = renderer(W, H).render(posed.scene, camera).color
        if asset == "animated_boxes":
            np.testing.assert_array_equal(got, want, err_msg=f"{file.name} at t={t}")
        else:  # a directional shadow's plane is fitted to the geometry as prepared (t = 0)
            differ = np.any(got != want, axis=-1)
            assert differ.mean() <= 0.02, (file.name, differ.mean())
            assert np.abs(got.astype(int) - want).max() <= 32, file.name
        frames.append(got)
    assert not all(np.array_equal(frames[0], f) for f in frames[1:])  # it moves


def test_bad_choices_are_refused_before_rendering(tmp_path, capsys):
    boxes = A.animated_boxes(tmp_path / "boxes.glb")
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    out = tmp_path / "frames"
    for extra, problem in (
        ([str(boxes), "--animation", "5"], "boxes.glb: animation 5 asked for"),
        ([str(boxes), "--time", "1"], "--time poses one frame"),
        ([str(boxes), "--fps", "0"], "--fps: expected a positive number"),
        ([str(tmp_path / "tri.obj")], "poses a glTF file"),
    ):
        assert main(["animate", *extra, "-o", str(out)]) == 2
        assert problem in capsys.readouterr().err
    assert not out.exists()
