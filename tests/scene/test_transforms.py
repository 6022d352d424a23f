"""Tests of vkrender.scene.transforms and vkrender.scene.camera against analytic values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vkrender.scene import (
    Camera,
    look_at,
    normal_matrix,
    perspective,
    rotate,
    rotate_x,
    rotate_y,
    rotate_z,
    scale,
    transform_normals,
    transform_points,
    translate,
)


def test_translate_and_scale() -> None:
    np.testing.assert_allclose(transform_points(translate((1, -2, 3)), [[1, 1, 1]]), [[2, -1, 4]])
    np.testing.assert_allclose(scale(2.0), np.diag([2.0, 2.0, 2.0, 1.0]))
    np.testing.assert_allclose(scale((1, 3, 0.2)), np.diag([1.0, 3.0, 0.2, 1.0]))
    np.testing.assert_allclose(transform_points(scale((1, 3, 0.2)), [1, 1, 10]), [1, 3, 2])


def test_rotations_are_right_handed() -> None:
    quarter = math.pi / 2
    np.testing.assert_allclose(
        transform_points(rotate_x(quarter), [0, 1, 0]), [0, 0, 1], atol=1e-12
    )
    np.testing.assert_allclose(
        transform_points(rotate_y(quarter), [0, 0, 1]), [1, 0, 0], atol=1e-12
    )
    np.testing.assert_allclose(
        transform_points(rotate_z(quarter), [1, 0, 0]), [0, 1, 0], atol=1e-12
    )
    cyclic = rotate((2, 2, 2), 2 * math.pi / 3)
    np.testing.assert_allclose(cyclic[:3, :3], [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-12)
    r = rotate((0.3, -1.0, 2.0), 1.1)[:3, :3]
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="axis"):
        rotate((0, 0, 0), 1.0)


def test_composition_applies_right_factor_first() -> None:
    m = translate((5, 0, 0)) @ rotate_z(math.pi / 2)
    np.testing.assert_allclose(transform_points(m, [1, 0, 0]), [5, 1, 0], atol=1e-12)


def random_surface(rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Random unit normals with a random tangent perpendicular to each."""
    normals = rng.normal(size=(count, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    tangents = rng.normal(size=(count, 3))
    tangents -= np.sum(tangents * normals, axis=1, keepdims=True) * normals
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    return normals, tangents


def test_normal_matrix_keeps_normals_perpendicular_under_nonuniform_scale() -> None:
    rng = np.random.default_rng(7)
    normals, tangents = random_surface(rng, 500)
    m = translate((4, -1, 2)) @ scale((1, 3, 0.2)) @ rotate((0.2, 1.0, -0.5), 0.9)
    moved_tangents = tangents @ m[:3, :3].T
    moved_tangents /= np.linalg.norm(moved_tangents, axis=1, keepdims=True)
    moved_normals = transform_normals(m, normals)
    np.testing.assert_allclose(np.linalg.norm(moved_normals, axis=1), 1.0, atol=1e-12)
    assert np.max(np.abs(np.sum(moved_tangents * moved_normals, axis=1))) < 1e-6
    naive = normals @ m[:3, :3].T
    naive /= np.linalg.norm(naive, axis=1, keepdims=True)
    assert np.max(np.abs(np.sum(moved_tangents * naive, axis=1))) > 0.5


def test_normal_matrix_analytic_cases() -> None:
    np.testing.assert_allclose(normal_matrix(scale((1, 3, 0.2))), np.diag([1.0, 1 / 3, 5.0]))
    r = rotate((1, 2, 3), 0.7)
    np.testing.assert_allclose(normal_matrix(translate((9, 9, 9)) @ r), r[:3, :3], atol=1e-12)
    with pytest.raises(ValueError, match="singular"):
        normal_matrix(scale((1, 0, 1)))


def test_look_at_maps_eye_to_origin_and_target_to_minus_z() -> None:
    eye, target = np.array([3.0, 2.0, 5.0]), np.array([-1.0, 0.5, 1.0])
    view = look_at(eye, target)
    np.testing.assert_allclose(transform_points(view, eye), [0, 0, 0], atol=1e-12)
    distance = np.linalg.norm(target - eye)
    np.testing.assert_allclose(transform_points(view, target), [0, 0, -distance], atol=1e-12)
    np.testing.assert_allclose(view[:3, :3] @ view[:3, :3].T, np.eye(3), atol=1e-12)
    assert transform_points(view, eye + [0, 1, 0])[1] > 0

    front = look_at((0, 0, 5), (0, 0, 0))
    np.testing.assert_allclose(transform_points(front, [1, 2, 0]), [1, 2, -5], atol=1e-12)
    side = look_at((5, 0, 0), (0, 0, 0))
    np.testing.assert_allclose(transform_points(side, [0, 0, -1]), [1, 0, -5], atol=1e-12)


def test_look_at_rejects_degenerate_setups() -> None:
    with pytest.raises(ValueError, match="differ"):
        look_at((1, 2, 3), (1, 2, 3))
    with pytest.raises(ValueError, match="parallel"):
        look_at((0, 5, 0), (0, 0, 0))
    with pytest.raises(ValueError, match="up"):
        look_at((0, 0, 5), (0, 0, 0), up=(0, 0, 0))
    with pytest.raises(ValueError, match="eye"):
        look_at((0, 0), (0, 0, 0))


def test_perspective_is_vulkan_clip_space() -> None:
    near, far = 0.5, 40.0
    proj = perspective(math.pi / 2, 2.0, near, far)
    assert transform_points(proj, [0, 0, -near])[2] == pytest.approx(0.0, abs=1e-12)
    assert transform_points(proj, [0, 0, -far])[2] == pytest.approx(1.0)
    for d in (1.0, 3.0, 17.0):
        expected = far * (d - near) / (d * (far - near))
        assert transform_points(proj, [0, 0, -d])[2] == pytest.approx(expected)
    up_point = transform_points(proj, [0, 1, -4])
    right_point = transform_points(proj, [1, 0, -4])
    assert up_point[1] < 0 and right_point[0] > 0
    np.testing.assert_allclose(transform_points(proj, [2, 1, -4])[:2], [0.25, -0.25])
    top_left = transform_points(proj, [-2 * 3.0, 3.0, -3.0])
    np.testing.assert_allclose(top_left[:2], [-1, -1])
    clip = proj @ np.array([2.0, 1.0, -4.0, 1.0])
    assert clip[3] == pytest.approx(4.0)


@pytest.mark.parametrize(
    ("args", "name"),
    [
        ((0.0, 1.0, 0.1, 10.0), "fov_y_rad"),
        ((math.pi, 1.0, 0.1, 10.0), "fov_y_rad"),
        ((1.0, 0.0, 0.1, 10.0), "aspect"),
        ((1.0, -2.0, 0.1, 10.0), "aspect"),
        ((1.0, 1.0, 0.0, 10.0), "near"),
        ((1.0, 1.0, -1.0, 10.0), "near"),
        ((1.0, 1.0, 1.0, 1.0), "far"),
        ((1.0, 1.0, 1.0, 0.5), "far"),
        ((1.0, 1.0, 0.1, math.inf), "far"),
    ],
)
def test_perspective_validation_names_argument(
    args: tuple[float, float, float, float], name: str
) -> None:
    with pytest.raises(ValueError, match=name):
        perspective(*args)


def test_transform_points_shapes_and_w() -> None:
    m = np.eye(4)
    m[3] = [0, 0, 0, 2]
    np.testing.assert_allclose(
        transform_points(m, [[2, 4, 6], [1, 1, 1]]), [[1, 2, 3], [0.5, 0.5, 0.5]]
    )
    assert transform_points(m, [2, 4, 6]).shape == (3,)
    with pytest.raises(ValueError, match="w = 0"):
        transform_points(perspective(1.0, 1.0, 0.1, 10.0), [1, 1, 0])
    with pytest.raises(ValueError, match="shape"):
        transform_points(np.eye(4), [[1, 2]])
    np.testing.assert_array_equal(transform_normals(np.eye(4), [[0, 0, 0]]), [[0, 0, 0]])


def test_camera_matrices_and_depth_linearization() -> None:
    cam = Camera(eye=(0, 1, 6), target=(0, 1, 0), fov_y_deg=60.0, near=0.25, far=50.0)
    np.testing.assert_allclose(cam.view(), look_at((0, 1, 6), (0, 1, 0)))
    np.testing.assert_allclose(
        cam.projection(1.5), perspective(math.radians(60.0), 1.5, 0.25, 50.0)
    )
    np.testing.assert_allclose(cam.view_projection(1.5), cam.projection(1.5) @ cam.view())
    assert cam.linearize_depth(0.0) == pytest.approx(0.25)
    assert cam.linearize_depth(1.0) == pytest.approx(50.0)
    distances = np.array([0.25, 0.7, 6.0, 31.0, 50.0])
    depths = 50.0 * (distances - 0.25) / (distances * (50.0 - 0.25))
    np.testing.assert_allclose(cam.linearize_depth(depths), distances)
    image = np.full((2, 3), depths[2])
    np.testing.assert_allclose(cam.linearize_depth(image), np.full((2, 3), 6.0))
    world = np.array([[0.0, 1.0, 0.0], [0.3, 1.2, -10.0]])
    ndc = transform_points(cam.view_projection(1.5), world)
    np.testing.assert_allclose(cam.linearize_depth(ndc[:, 2]), [6.0, 16.0])


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(eye=(0, 0, 0), target=(0, 0, 0)), "target"),
        (dict(eye=(0, 0), target=(0, 0, -1)), "eye"),
        (dict(eye=(0, 0, 0), target=(0, math.nan, -1)), "target"),
        (dict(eye=(0, 0, 0), target=(0, 0, -1), up=(0, 0, 0)), "up"),
        (dict(eye=(0, 0, 0), target=(0, 3, 0)), "up"),
        (dict(eye=(0, 0, 0), target=(0, 0, -1), fov_y_deg=180.0), "fov_y_deg"),
        (dict(eye=(0, 0, 0), target=(0, 0, -1), fov_y_deg="wide"), "fov_y_deg"),
        (dict(eye=(0, 0, 0), target=(0, 0, -1), near=0.0), "near"),
        (dict(eye=(0, 0, 0), target=(0, 0, -1), near=2.0, far=1.0), "far"),
    ],
)
def test_camera_validation_names_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ValueError, match=f"Camera.{field}"):
        Camera(**kwargs)


def test_orthographic_maps_the_view_box_to_vulkan_clip_space():
    """View-space (x, y, −z) of the box height h × h·aspect, near..far lands at NDC
    (2x / (h·aspect), −2y / h, (z − near) / (far − near)), w = 1, whatever the depth."""
    from vkrender.scene.camera import Camera
    from vkrender.scene.transforms import orthographic

    h, aspect, near, far = 3.0, 1.5, 0.5, 20.0
    m = orthographic(h, aspect, near, far)
    rng = np.random.default_rng(7)
    pts = np.c_[rng.uniform(-3, 3, (50, 2)), -rng.uniform(near, far, 50), np.ones(50)]
    clip = pts @ m.T
    assert np.allclose(clip[:, 3], 1.0)
    want = np.c_[
        2 * pts[:, 0] / (h * aspect), -2 * pts[:, 1] / h, (-pts[:, 2] - near) / (far - near)
    ]
    assert np.allclose(clip[:, :3], want, atol=1e-12)
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), near=near, far=far, ortho_height=h)
    assert np.array_equal(cam.projection(aspect), m)
    assert np.allclose(
        cam.linearize_depth([0.0, 0.25, 1.0]), [near, near + 0.25 * (far - near), far]
    )
    for bad in (0.0, -1.0, float("inf"), "2"):
        with pytest.raises(ValueError, match="ortho_height"):
            Camera(eye=(0, 0, 5), target=(0, 0, 0), ortho_height=bad)
