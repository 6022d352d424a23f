"""`vkrender render --aov ... --camera-json`: the AOV files beside the image (or layers of
one EXR), and a camera file that reproduces the render's projection."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vkrender.app.cli import main as cli_main
from vkrender.io import gltf
from vkrender.io.gltf_assets import nested_hierarchy
from vkrender.scene import Camera

W, H = 64, 48
AOV_ARGS = ["--aov", "z_depth", "--aov", "normals", "--aov", "instance_ids"]


@pytest.fixture(scope="module")
def nested(tmp_path_factory):
    return nested_hierarchy(tmp_path_factory.mktemp("gltf") / "nested.gltf")


def test_glTF_node_names_name_instances(nested) -> None:
    scene = gltf.load(nested).scene
    assert [inst.name for inst in scene.instances] == ["arm", "hand", "side"]
    assert scene.index("hand") == 1
    with pytest.raises(KeyError, match="'arm', 'hand', 'side'"):
        scene.index("foot")


def test_render_writes_aovs_and_camera(nested, tmp_path) -> None:
    out, cam = tmp_path / "shot.png", tmp_path / "cam.json"
    size = ["--width", str(W), "--height", str(H)]
    rc = cli_main(
        ["render", str(nested), "-o", str(out), *size, *AOV_ARGS, "--camera-json", str(cam)]
    )
    assert rc == 0
    z = np.load(tmp_path / "shot.z_depth.npy")
    n = np.load(tmp_path / "shot.normals.npy")
    ids = np.load(tmp_path / "shot.instance_ids.npy")
    assert z.shape == (H, W) and z.dtype == np.float32
    assert n.shape == (H, W, 3) and ids.dtype == np.int32
    assert set(np.unique(ids)) == {-1, 0, 1, 2}  # background and the three nodes
    surface = ids >= 0
    # The forward depth and the surface pass's ids cover the same pixels (one sample).
    assert np.array_equal(z > 0, surface)
    np.testing.assert_allclose(np.linalg.norm(n[surface], axis=1), 1.0, atol=1e-4)
    record = json.loads(cam.read_text())
    assert (record["width"], record["height"]) == (W, H)
    loaded = gltf.load(nested)
    camera = Camera.from_intrinsics(record["K"], W, H, record["pose"], near=record["near"],
                                    far=record["far"])  # fmt: skip
    np.testing.assert_allclose(
        camera.view_projection(W / H), loaded.cameras[0].view_projection(W / H), atol=1e-9
    )
    # z_depth back-projects through the recorded camera onto the nodes' geometry: every
    # point lies within the scene's bounds.
    from vkrender.io.point_clouds import back_project

    points, _ = back_project(z, camera)
    corners = np.concatenate([inst.transform[:3, 3][None] for inst in loaded.scene.instances])
    assert np.all(np.linalg.norm(points - corners.mean(axis=0), axis=1) < 5.0)


def test_exr_output_holds_named_aov_layers(nested, tmp_path) -> None:
    import OpenEXR

    out = tmp_path / "shot.exr"
    size = ["--width", str(W), "--height", str(H), "--exr-type", "float"]
    assert cli_main(["render", str(nested), "-o", str(out), *size, *AOV_ARGS]) == 0
    assert cli_main(["render", str(nested), "-o", str(tmp_path / "ref.png"), *size, *AOV_ARGS]) == 0
    with OpenEXR.File(str(out)) as exr:
        channels = exr.channels()
        names = set(channels)
        z = np.array(channels["z_depth.Z"].pixels)
        ids = np.array(channels["instance_ids.id"].pixels)
    assert {"RGBA", "z_depth.Z", "normals.X", "normals.Y", "normals.Z", "instance_ids.id"} <= names
    np.testing.assert_array_equal(z, np.load(tmp_path / "ref.z_depth.npy"))
    np.testing.assert_array_equal(ids, np.load(tmp_path / "ref.instance_ids.npy"))
    assert not (tmp_path / "shot.z_depth.npy").exists()


def test_bad_aov_name_is_refused(nested, tmp_path, capsys) -> None:
    out = tmp_path / "x.png"
    assert cli_main(["render", str(nested), "-o", str(out), "--aov", "depth"]) == 2
    assert "invalid choice: 'depth'" in capsys.readouterr().err
    assert not out.exists()
