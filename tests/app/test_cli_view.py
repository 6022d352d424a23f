"""``vkrender render``'s view options: --animation/--time pose a glTF, --frame-all and
--eye/--target/--up/--fov place the camera, --env and --background set what lights and
shows behind the scene; each frame equals the library's render of the same choice."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from PIL import Image

from vkrender.app.cli import main
from vkrender.app.view_options import studio_environment
from vkrender.gltf import default_camera, load
from vkrender.io import gltf_assets as A
from vkrender.scene.scene import world_bounds

W, H = 64, 48


def cli_png(tmp_path, *args):
    out = tmp_path / "cli.png"
    code = main(["render", *map(str, args), "-o", str(out), "--width", str(W),
                 "--height", str(H)])  # fmt: skip
    assert code == 0
    return np.asarray(Image.open(out))


def test_pose_and_camera_flags(tmp_path, renderer):
    boxes = A.animated_boxes(tmp_path / "boxes.glb")
    got = cli_png(tmp_path, boxes, "--animation", 0, "--time", 1.7, "--eye", "1,4,6",
                  "--target", "0,0.5,0", "--fov", 35)  # fmt: skip
    loaded = load(boxes, animation=0, time=1.7)
    cam = replace(loaded.camera(), eye=(1, 4, 6), target=(0, 0.5, 0), fov_y_deg=35.0)
    want = renderer(W, H).render(loaded.scene, cam).color
    np.testing.assert_array_equal(got, want)
    rest = renderer(W, H).render(load(boxes).scene, cam).color
    assert not np.array_equal(got, rest)


def test_frame_all_ignores_the_files_camera(tmp_path, renderer):
    spot = A.textured_spot(tmp_path / "spot.glb")
    got = cli_png(tmp_path, spot, "--frame-all")
    loaded = load(spot)
    want = renderer(W, H).render(loaded.scene, default_camera(world_bounds(loaded.scene)))
    np.testing.assert_array_equal(got, want.color)
    own = renderer(W, H).render(loaded.scene, loaded.camera()).color
    assert not np.array_equal(got, own)


def test_studio_environment_and_background_colour(tmp_path, renderer):
    boxes = A.animated_boxes(tmp_path / "boxes.glb")
    got = cli_png(tmp_path, boxes, "--env", "studio")
    loaded = load(boxes)
    loaded.scene.environment = studio_environment()
    want = renderer(W, H).render(loaded.scene, loaded.camera()).color
    np.testing.assert_array_equal(got, want)
    red = cli_png(tmp_path, boxes, "--env", "studio", "--background-color", "#ff0000")
    assert tuple(red[0, 0, :3]) == (255, 0, 0)
    assert tuple(got[0, 0, :3]) != (255, 0, 0)  # the sky showed there before
