"""Tests of vkrender.scene.geometry against analytic values."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from vkrender.scene import Mesh, cube, face_normals, load_obj, plane, uv_sphere, vertex_normals


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise angle in radians, accurate for tiny angles (unlike arccos of the dot)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def sphere_direction(i: np.ndarray, j: np.ndarray, segments: int, rings: int) -> np.ndarray:
    """Unit direction of sphere vertex (i, j), written out from the documented formula."""
    theta = math.pi * i / rings
    phi = 2 * math.pi * j / segments
    return np.stack(
        [np.sin(theta) * np.cos(phi), np.cos(theta), -np.sin(theta) * np.sin(phi)], axis=-1
    )


@pytest.fixture(scope="module")
def sphere() -> Mesh:
    return uv_sphere(radius=2.5, segments=96, rings=48)


def test_sphere_counts_and_dtypes(sphere: Mesh) -> None:
    assert sphere.vertex_count == 97 * 49 == 4753
    assert sphere.triangle_count == 2 * 96 * 47 == 9024
    assert sphere.positions.dtype == np.float32 and sphere.positions.shape == (4753, 3)
    assert sphere.normals.dtype == np.float32 and sphere.uvs.shape == (4753, 2)
    assert sphere.indices.dtype == np.uint32 and sphere.indices.shape == (9024, 3)
    assert sphere.name == "sphere"
    small = uv_sphere(segments=8, rings=4)
    assert (small.vertex_count, small.triangle_count) == (9 * 5, 2 * 8 * 3)


def test_sphere_positions_normals_uvs_are_analytic(sphere: Mesh) -> None:
    i, j = np.divmod(np.arange(4753), 97)
    expected = sphere_direction(i, j, 96, 48)
    np.testing.assert_allclose(sphere.normals, expected, atol=1e-6)
    np.testing.assert_allclose(sphere.positions, 2.5 * expected, atol=1e-5)
    np.testing.assert_allclose(
        np.linalg.norm(sphere.positions.astype(np.float64), axis=1), 2.5, rtol=1e-6
    )
    np.testing.assert_allclose(
        np.linalg.norm(sphere.normals.astype(np.float64), axis=1), 1.0, atol=1e-6
    )
    np.testing.assert_allclose(sphere.uvs[:, 0], j / 96, atol=1e-7)
    np.testing.assert_allclose(sphere.uvs[:, 1], 1 - i / 48, atol=1e-7)
    np.testing.assert_allclose(sphere.positions[0], [0, 2.5, 0], atol=1e-6)
    np.testing.assert_allclose(sphere.positions[-1], [0, -2.5, 0], atol=1e-6)
    equator_quarter = 24 * 97 + 24
    np.testing.assert_allclose(sphere.positions[equator_quarter], [0, 0, -2.5], atol=1e-6)
    np.testing.assert_allclose(sphere.uvs[equator_quarter], [0.25, 0.5])


def test_sphere_triangles_are_ccw_from_outside_and_not_degenerate(sphere: Mesh) -> None:
    p = sphere.positions.astype(np.float64)[sphere.indices.astype(np.int64)]
    a, b, c = p[:, 0], p[:, 1], p[:, 2]
    outward = np.sum(np.cross(b - a, c - a) * (a + b + c) / 3, axis=1)
    assert np.all(outward > 0)
    corners = sphere.positions[sphere.indices.astype(np.int64)]
    assert not np.any(np.all(corners[:, 0] == corners[:, 1], axis=1))
    assert not np.any(np.all(corners[:, 1] == corners[:, 2], axis=1))
    assert not np.any(np.all(corners[:, 0] == corners[:, 2], axis=1))


def test_sphere_vertex_normals_match_analytic(sphere: Mesh) -> None:
    """Area-weighted face normals approximate the sphere normal away from seam and poles.

    Excluded: the pole rows (each pole copy touches at most one triangle, one copy
    none, so it gets the (0, 1, 0) fallback) and the seam columns j = 0 and
    j = segments (duplicated vertices that each see only the triangles on their
    own side, so they lean by about half a segment, ~0.035 rad here). Elsewhere
    the error comes from the quad diagonal making each vertex's fan asymmetric; it
    is zero on the equator and grows towards the poles, where the quads become
    slivers: ~0.011 rad on the ring next to a pole, < 1e-3 rad between 45 and 135
    degrees of colatitude.
    """
    computed = vertex_normals(sphere.positions, sphere.indices)
    assert computed.dtype == np.float32
    i, j = np.divmod(np.arange(4753), 97)
    error = angle_between(computed, sphere_direction(i, j, 96, 48)).reshape(49, 97)
    interior = error[1:-1, 1:-1]
    assert interior.max() < 0.012
    colatitude = np.degrees(np.pi * np.arange(49) / 48)
    band = (colatitude > 45) & (colatitude < 135)
    assert error[band, 1:-1].max() < 1e-3
    assert error[24, 1:-1].max() < 1e-5
    assert error[1:-1, [0, -1]].max() < 0.04
    np.testing.assert_allclose(np.linalg.norm(computed.astype(np.float64), axis=1), 1.0, atol=1e-6)


def test_face_normal_is_ab_cross_ac_with_twice_the_area() -> None:
    a, b, c = np.array([1.0, 1.0, 1.0]), np.array([2.0, 3.0, 4.0]), np.array([5.0, 6.0, 7.0])
    positions = np.array([a, b, c])
    raw = face_normals(positions, [[0, 1, 2]], normalize=False)
    np.testing.assert_allclose(raw, [[-3.0, 6.0, -3.0]])
    la, lb, lc = np.linalg.norm(b - c), np.linalg.norm(a - c), np.linalg.norm(a - b)
    s = (la + lb + lc) / 2
    heron_area = math.sqrt(s * (s - la) * (s - lb) * (s - lc))
    assert np.linalg.norm(raw[0]) == pytest.approx(2 * heron_area, rel=1e-9)
    unit = face_normals(positions, [[0, 1, 2]])
    np.testing.assert_allclose(unit, [[-1 / math.sqrt(6), 2 / math.sqrt(6), -1 / math.sqrt(6)]])
    reversed_winding = face_normals(positions, [[0, 2, 1]])
    np.testing.assert_allclose(reversed_winding, -unit)


def test_degenerate_triangles_give_zero_not_nan() -> None:
    positions = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2], [0.3, 0.1, 0.7], [1, 0, 0], [0, 1, 0]])
    with np.errstate(all="raise"):
        normals = face_normals(positions, [[0, 1, 2], [3, 3, 4], [0, 4, 5]])
    np.testing.assert_array_equal(normals[:2], np.zeros((2, 3)))
    np.testing.assert_allclose(normals[2], [0, 0, 1])


def test_vertex_normals_are_area_weighted() -> None:
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 3, 0], [0, 0, 3]], dtype=np.float64)
    indices = np.array([[0, 1, 2], [0, 3, 4]])
    normals = vertex_normals(positions, indices)
    np.testing.assert_allclose(normals[0], np.array([9.0, 0.0, 1.0]) / math.sqrt(82), atol=1e-6)
    np.testing.assert_allclose(normals[1], [0, 0, 1], atol=1e-7)
    np.testing.assert_allclose(normals[3], [1, 0, 0], atol=1e-7)
    assert angle_between(normals[0], [1, 0, 1]) > 0.6


def test_vertex_normals_fall_back_to_up_when_sum_vanishes() -> None:
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 0, -1], [5, 5, 5]], dtype=np.float64)
    indices = np.array([[0, 1, 2], [0, 2, 1]])
    with np.errstate(all="raise"):
        normals = vertex_normals(positions, indices)
    np.testing.assert_array_equal(normals, np.tile([0.0, 1.0, 0.0], (4, 1)))


def cube_from_shared_corners(h: float) -> tuple[np.ndarray, np.ndarray]:
    """8 shared corners, each face split along the diagonal joining its two even-parity corners.

    Even-parity corners (x*y*z > 0) form a tetrahedron with exactly two opposite
    corners on every face, so every corner gets the same weight from each of its
    three faces and its area-weighted normal must be the corner diagonal.
    """
    corners = np.array([[x, y, z] for x in (-h, h) for y in (-h, h) for z in (-h, h)])
    triangles = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            t = np.zeros(3)
            t[(axis + 1) % 3] = 1.0
            b = np.cross(n, t)
            quad = [h * (n + st * t + sb * b) for st, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            ids = [int(np.flatnonzero(np.all(np.isclose(corners, q), axis=1))[0]) for q in quad]
            start = next(k for k in range(4) if np.prod(corners[ids[k]]) > 0)
            ids = ids[start:] + ids[:start]
            triangles += [[ids[0], ids[1], ids[2]], [ids[0], ids[2], ids[3]]]
    return corners, np.array(triangles)


def test_shared_corner_cube_vertex_normals_are_diagonals() -> None:
    corners, triangles = cube_from_shared_corners(0.5)
    p = corners[triangles]
    outward = np.sum(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]) * p.mean(axis=1), axis=1)
    assert np.all(outward > 0)
    normals = vertex_normals(corners, triangles)
    np.testing.assert_allclose(normals, np.sign(corners) / math.sqrt(3), atol=1e-6)


def test_cube_has_flat_axis_aligned_normals() -> None:
    mesh = cube(size=2.0)
    assert (mesh.vertex_count, mesh.triangle_count) == (24, 12)
    n = mesh.normals
    assert np.all(np.sum(np.abs(n) == 1.0, axis=1) == 1) and np.all(np.sum(n == 0.0, axis=1) == 2)
    directions = {tuple(row) for row in n.astype(int).tolist()}
    assert directions == {(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)}
    for direction in directions:
        assert np.sum(np.all(n == direction, axis=1)) == 4
    np.testing.assert_allclose(np.sum(mesh.positions * n, axis=1), 1.0)
    assert np.all(np.abs(mesh.positions) == 1.0)
    idx = mesh.indices.astype(np.int64)
    faces = face_normals(mesh.positions, mesh.indices)
    for corner in range(3):
        np.testing.assert_allclose(faces, n[idx[:, corner]], atol=1e-7)
    assert set(np.unique(mesh.uvs).tolist()) == {0.0, 1.0}


def test_plane_faces_up_with_documented_uvs() -> None:
    mesh = plane(size=4.0, y=-1.5)
    assert (mesh.vertex_count, mesh.triangle_count) == (4, 2)
    np.testing.assert_allclose(mesh.positions[:, 1], -1.5)
    assert set(np.abs(mesh.positions[:, [0, 2]]).ravel().tolist()) == {2.0}
    np.testing.assert_array_equal(mesh.normals, np.tile([0, 1, 0], (4, 1)))
    np.testing.assert_allclose(
        face_normals(mesh.positions, mesh.indices), [[0, 1, 0], [0, 1, 0]], atol=1e-7
    )
    for (x, z), uv in {(-2, 2): (0, 0), (2, 2): (1, 0), (2, -2): (1, 1), (-2, -2): (0, 1)}.items():
        row = np.flatnonzero((mesh.positions[:, 0] == x) & (mesh.positions[:, 2] == z))
        assert row.size == 1
        np.testing.assert_array_equal(mesh.uvs[row[0]], uv)


def triangle_arrays() -> dict[str, object]:
    return dict(
        positions=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float64),
        normals=np.array([[0, 0, 1]] * 3, dtype=np.float64),
        uvs=np.zeros((3, 2)),
        indices=np.array([[0, 1, 2]], dtype=np.int64),
    )


def test_mesh_coerces_dtypes_and_layout() -> None:
    arrays = triangle_arrays()
    arrays["positions"] = np.asfortranarray(
        np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float64)
    )
    mesh = Mesh(**arrays, name="tri")
    for array, dtype in (
        (mesh.positions, np.float32),
        (mesh.normals, np.float32),
        (mesh.uvs, np.float32),
        (mesh.indices, np.uint32),
    ):
        assert array.dtype == dtype and array.flags.c_contiguous
    assert (mesh.vertex_count, mesh.triangle_count) == (3, 1)
    with pytest.raises(AttributeError):
        mesh.name = "other"  # type: ignore[misc]


@pytest.mark.parametrize(
    ("field", "value", "problem"),
    [
        ("positions", np.zeros((3, 2)), "positions must have shape"),
        ("positions", np.array([[0, 0, 0], [1, np.nan, 0], [0, 1, 0]]), "non-finite"),
        ("uvs", np.zeros((2, 2)), "uvs has 2 rows"),
        ("normals", np.array([[0, 0, 2]] * 3), "unit length"),
        ("indices", np.array([[0, 1, 3]]), "refers to vertex 3"),
        ("indices", np.array([[0, -1, 2]]), "negative"),
        ("indices", np.array([[0.0, 1.0, 2.0]]), "integers"),
        ("indices", np.zeros((0, 3), dtype=np.int64), "at least one triangle"),
    ],
)
def test_mesh_validation_names_mesh_and_problem(
    field: str, value: np.ndarray, problem: str
) -> None:
    arrays = triangle_arrays()
    arrays[field] = value
    with pytest.raises(ValueError, match="bad_mesh") as info:
        Mesh(**arrays, name="bad_mesh")
    assert problem in str(info.value)


def test_mesh_rejects_no_vertices() -> None:
    with pytest.raises(ValueError, match="'empty'.*at least one vertex"):
        Mesh(
            np.zeros((0, 3)),
            np.zeros((0, 3)),
            np.zeros((0, 2)),
            np.zeros((1, 3), dtype=np.int64),
            name="empty",
        )


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_load_obj_uses_file_normals_and_uvs(tmp_path: Path) -> None:
    obj = write(
        tmp_path / "tilted.obj",
        "v 0 0 0\nv 2 0 0\nv 0 2 0\n"
        "vt 0.1 0.2\nvt 0.9 0.2\nvt 0.1 0.8\n"
        "vn 0 0 5\nvn 0.6 0 0.8\nvn 0 0.6 0.8\n"
        "f 1/1/1 2/2/2 3/3/3\n",
    )
    mesh = load_obj(obj)
    assert mesh.name == "tilted" and (mesh.vertex_count, mesh.triangle_count) == (3, 1)
    expected = {
        (0, 0): ([0, 0, 1], [0.1, 0.2]),
        (2, 0): ([0.6, 0, 0.8], [0.9, 0.2]),
        (0, 2): ([0, 0.6, 0.8], [0.1, 0.8]),
    }
    for (x, y), (normal, uv) in expected.items():
        row = np.flatnonzero((mesh.positions[:, 0] == x) & (mesh.positions[:, 1] == y))[0]
        np.testing.assert_allclose(mesh.normals[row], normal, atol=1e-6)
        np.testing.assert_allclose(mesh.uvs[row], uv, atol=1e-6)
    np.testing.assert_allclose(face_normals(mesh.positions, mesh.indices), [[0, 0, 1]], atol=1e-7)


def test_load_obj_without_normals_or_uvs_computes_normals(tmp_path: Path) -> None:
    obj = write(tmp_path / "quad.obj", "v 0 0 0\nv 1 0 0\nv 1 0 -1\nv 0 0 -1\nf 1 2 3 4\n")
    mesh = load_obj(str(obj))
    assert (mesh.vertex_count, mesh.triangle_count) == (4, 2)
    np.testing.assert_allclose(mesh.normals, np.tile([0, 1, 0], (4, 1)), atol=1e-7)
    np.testing.assert_array_equal(mesh.uvs, np.zeros((4, 2)))


def test_load_obj_missing_file_names_path(tmp_path: Path) -> None:
    missing = tmp_path / "nowhere" / "missing.obj"
    with pytest.raises(FileNotFoundError, match="missing.obj") as info:
        load_obj(missing)
    assert str(missing) in str(info.value)


@pytest.mark.parametrize(
    ("content", "problem"),
    [
        (b"this is not an OBJ file\n", "no triangle faces"),
        (b"", "no triangle faces"),
        (b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no triangle faces"),
        (b"v a b c\nf x y z\n", "line 2 ('f x y z'): index 'x' is not an integer"),
        (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "line 4 ('f 1 2 9'): index 9 refers past"),
        (b"\x00\x01\xff\xfe garbage", "not UTF-8 text"),
    ],
)
def test_load_obj_bad_file_names_path(tmp_path: Path, content: bytes, problem: str) -> None:
    bad = tmp_path / "bad.obj"
    bad.write_bytes(content)
    with pytest.raises(ValueError) as info:
        load_obj(bad)
    assert str(bad) in str(info.value)
    assert problem in str(info.value)
