"""Mesh.colors: checked at construction; OBJ vertex colours (``v x y z r g b``) read
through trimesh as linear RGBA."""

from __future__ import annotations

import numpy as np
import pytest

from vkrender.scene.geometry import Mesh, load_obj


def _quad(colors):
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float32)
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    return Mesh(p, n, np.zeros((4, 2)), np.array([[0, 1, 2], [0, 2, 3]]), "q", colors)


def test_rgb_gets_alpha_one_and_bad_colors_are_refused():
    m = _quad(np.full((4, 3), 0.5))
    np.testing.assert_array_equal(m.colors, np.tile([0.5, 0.5, 0.5, 1.0], (4, 1)))
    with pytest.raises(ValueError, match="colors has 3 rows"):
        _quad(np.ones((3, 4)))
    with pytest.raises(ValueError, match=r"colors must lie in \[0, 1\]"):
        _quad(np.full((4, 4), 1.5))
    with pytest.raises(ValueError, match="colors must have shape"):
        _quad(np.ones((4, 2)))


def test_obj_vertex_colors_decoded_to_linear(tmp_path):
    obj = tmp_path / "painted.obj"
    obj.write_text(
        "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 1 1 0 0 0 1\nv 0 1 0 0.5 0.5 0.5\nf 1 2 3\nf 1 3 4\n"
    )
    mesh = load_obj(obj)
    assert mesh.colors is not None
    byte = np.round(np.array([1.0, 0.0, 0.0, 0.5]) * 255) / 255  # trimesh keeps bytes
    srgb = np.where(byte <= 0.04045, byte / 12.92, ((byte + 0.055) / 1.055) ** 2.4)
    want = np.array(
        [[srgb[0], srgb[1], srgb[1]], [srgb[1], srgb[0], srgb[1]], [srgb[1], srgb[1], srgb[0]]]
        + [[srgb[3]] * 3]
    )
    order = np.argsort(mesh.positions[:, 0] * 2 + mesh.positions[:, 1])  # (0,0) (0,1) (1,0) (1,1)
    got = mesh.colors[order]
    np.testing.assert_allclose(got[:, :3], want[[0, 3, 1, 2]], atol=1e-6)
    np.testing.assert_array_equal(got[:, 3], 1.0)
    plain = tmp_path / "plain.obj"
    plain.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n")
    assert load_obj(plain).colors is None
