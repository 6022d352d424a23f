"""Morph targets and skins on the GPU: after a prepared frame's run, the deformed mesh's
vertices in the vertex buffer equal numpy's blend / skinning of the asset's data, written
here from glTF's formulas, at keyframes and between them; re-posing needs no re-recording;
bad weights and joints are refused."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from vkrender.errors import SceneFileError
from vkrender.gltf import load
from vkrender.io import gltf_assets as A

W, H = 48, 36


def gpu_vertices(prepared):
    """The (positions, normals) the GPU wrote for the scene's one deformed mesh."""
    b = prepared.buffers
    ((mesh, first),) = b.deformed
    rows = b.vertices.view(b.vertex_record)[first : first + mesh.vertex_count]
    return rows["position"].astype(np.float64), rows["normal"].astype(np.float64)


def lerp_keys(times, keys, t):
    if t <= times[0]:
        return keys[0].astype(np.float64)
    if t >= times[-1]:
        return keys[-1].astype(np.float64)
    k = int(np.searchsorted(times, t, side="right") - 1)
    u = (t - times[k]) / (times[k + 1] - times[k])
    return (1 - u) * keys[k] + u * keys[k + 1]


def unit(v):
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("deform")
    return A.morphing_plane(folder / "morph.glb"), A.skinned_column(folder / "skin.glb")


def morph_reference(weights):
    base = A.morph_base()
    lift, shear, tilt = (d.astype(np.float64) for d in A.morph_deltas(base))
    p = base.positions + weights[0] * lift + weights[1] * shear
    n = base.normals + weights[1] * tilt
    return p, unit(n)


def test_static_mesh_weights_and_animated_weights(files, renderer):
    morph, _ = files
    r = renderer(W, H)
    loaded = load(morph)
    prepared = r.prepare(loaded.scene, loaded.camera())
    try:
        prepared.run()
        p, n = gpu_vertices(prepared)
        want_p, want_n = morph_reference(np.array(A.MORPH_WEIGHTS))
        np.testing.assert_allclose(p, want_p, atol=1e-5)
        np.testing.assert_allclose(n, want_n, atol=1e-5)
        for t in (0.0, 0.4, 1.0, 1.75, 3.0):
            loaded.pose(t, animation=0)
            prepared.run()
            p, n = gpu_vertices(prepared)
            want_p, want_n = morph_reference(lerp_keys(A.MORPH_TIMES, A.MORPH_KEYS, t))
            np.testing.assert_allclose(p, want_p, atol=1e-5, err_msg=f"t={t}")
            np.testing.assert_allclose(n, want_n, atol=1e-5, err_msg=f"t={t}")
    finally:
        prepared.close()


def rot_z(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    return m


def skin_reference(t):
    """Linear blend skinning of the column: the root at identity, the elbow at
    translate(0, 1, 0) · rotZ(angle(t)) (a slerp about one axis is the lerp of the
    angle), each times its inverse bind matrix."""
    column = A.column_mesh()
    angle = float(lerp_keys(A.BEND_TIMES, np.array(A.BEND_DEGREES), t))
    up = np.eye(4)
    up[1, 3] = 1.0
    joint = [np.eye(4), up @ rot_z(angle) @ np.linalg.inv(up)]
    w1 = A.column_weights(column)
    m = (1 - w1)[:, None, None] * joint[0] + w1[:, None, None] * joint[1]
    p = np.einsum("vij,vj->vi", m[:, :3, :3], column.positions) + m[:, :3, 3]
    n = np.einsum("vji,vj->vi", np.linalg.inv(m[:, :3, :3]), column.normals)
    return p, unit(n)


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_skinned_vertices_at_keyframes_and_between(files, renderer, technique):
    _, skin = files
    r = renderer(W, H)
    loaded = load(skin, animation=0, time=0.0)
    (inst,) = loaded.scene.instances
    np.testing.assert_array_equal(inst.transform, np.eye(4))  # the node's own is ignored
    prepared = r.prepare(loaded.scene, loaded.camera(), technique=technique)
    try:
        recorded = prepared.commands
        for t in (0.0, 0.5, 1.0, 1.4, 2.0):
            loaded.pose(t)
            prepared.run()
            p, n = gpu_vertices(prepared)
            want_p, want_n = skin_reference(t)
            np.testing.assert_allclose(p, want_p, atol=2e-5, err_msg=f"t={t}")
            np.testing.assert_allclose(n, want_n, atol=2e-4, err_msg=f"t={t}")
        assert prepared.commands is recorded
    finally:
        prepared.close()


def test_bounds_follow_the_pose(files):
    _, skin = files
    bent = load(skin, animation=0, time=1.0)
    p, _ = skin_reference(1.0)
    np.testing.assert_allclose(bent.bounds[0], p.min(axis=0), atol=1e-5)
    np.testing.assert_allclose(bent.bounds[1], p.max(axis=0), atol=1e-5)


def _edited(write, tmp_path, edit):
    """The asset as .gltf (buffer beside it) with its JSON edited by ``edit(doc)``."""
    src = write(tmp_path / "asset.gltf")
    doc = json.loads(src.read_text())
    edit(doc)
    out = tmp_path / "edited.gltf"
    out.write_text(json.dumps(doc))
    return out


def _set(*path_and_value):
    *path, key, value = path_and_value

    def edit(doc):
        at = doc
        for p in path:
            at = at[p]
        at[key] = value

    return edit


@pytest.mark.parametrize(
    "write, edit, problem",
    [
        (A.morphing_plane, _set("meshes", 0, "weights", [0.5]), "mesh weights are 1 numbers for 2"),
        (A.morphing_plane, _set("nodes", 0, "weights", [1, 2, 3]), "node weights are 3 numbers"),
        (A.skinned_column, _set("skins", [{"joints": [0]}]), "JOINTS_0 names joint 1, beyond"),
        (A.skinned_column, _set("nodes", 2, "skin", 4), "skin 4 does not exist"),
    ],
)
def test_bad_weights_and_joints(tmp_path, write, edit, problem):
    bad = _edited(write, tmp_path, edit)
    with pytest.raises(SceneFileError, match=problem) as err:
        load(bad)
    assert "edited.gltf" in str(err.value)


def test_node_weights_override_the_mesh_weights(tmp_path):
    loaded = load(_edited(A.morphing_plane, tmp_path, _set("nodes", 0, "weights", [0.0, 1.0])))
    d = loaded.scene.instances[0].mesh.deformation
    np.testing.assert_array_equal(d.morph_weights, [0.0, 1.0])


def test_weights_channel_of_the_wrong_width(tmp_path):
    def three_targets(doc):
        prim = doc["meshes"][0]["primitives"][0]
        prim["targets"].append(dict(prim["targets"][0]))
        doc["meshes"][0]["weights"] = [0.0, 0.0, 0.0]

    bad = _edited(A.morphing_plane, tmp_path, three_targets)
    with pytest.raises(SceneFileError, match="has 2 values a keyframe, its mesh 3 morph targets"):
        load(bad)
