"""Camera intrinsics K and poses: round trips, projection of points against the pinhole
formulas written here, and the errors of bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vkrender.scene import Camera, rotate, transform_points, translate

W, H = 64, 48
K = np.array([[70.0, 0.0, 37.25], [0.0, 55.0, 20.5], [0.0, 0.0, 1.0]])  # fx ≠ fy, off centre


def _pose_cv() -> np.ndarray:
    """A rigid OpenCV-axes camera-to-world pose: rotated about a tilted axis, moved."""
    return translate((0.3, 1.2, 4.0)) @ rotate((0.2, 1.0, 0.1), 0.4) @ np.diag([1, -1, -1, 1.0])


def _pinhole(k: np.ndarray, pose_cv: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Pixel coordinates (OpenCV: top-left pixel centre at 0, 0) of world points."""
    cam = transform_points(np.linalg.inv(pose_cv), points)
    return np.stack(
        [k[0, 0] * cam[:, 0] / cam[:, 2] + k[0, 2], k[1, 1] * cam[:, 1] / cam[:, 2] + k[1, 2]],
        axis=1,
    )


@pytest.mark.parametrize("convention", ["opencv", "opengl"])
def test_round_trip_is_exact(convention: str) -> None:
    pose = _pose_cv() if convention == "opencv" else _pose_cv() @ np.diag([1, -1, -1, 1.0])
    cam = Camera.from_intrinsics(K, W, H, pose, convention=convention)
    np.testing.assert_allclose(cam.intrinsics(W, H), K, rtol=0, atol=1e-9)
    np.testing.assert_allclose(cam.pose(convention), pose, rtol=0, atol=1e-9)
    other = "opengl" if convention == "opencv" else "opencv"
    np.testing.assert_allclose(cam.pose(other), pose @ np.diag([1, -1, -1, 1.0]), rtol=0, atol=1e-9)


def test_projection_matches_the_pinhole() -> None:
    """NDC of the camera's view-projection, mapped to OpenCV pixels, equals K's pixels."""
    cam = Camera.from_intrinsics(K, W, H, _pose_cv())
    rng = np.random.default_rng(3)
    points = transform_points(_pose_cv(), rng.uniform([-1, -1, 2], [1, 1, 6], (50, 3)))
    ndc = transform_points(cam.view_projection(W / H), points)
    pixels = np.stack([(ndc[:, 0] + 1) * W / 2 - 0.5, (ndc[:, 1] + 1) * H / 2 - 0.5], axis=1)
    np.testing.assert_allclose(pixels, _pinhole(K, _pose_cv(), points), atol=1e-9)
    # depth is the usual 0..1 of the view distance (the principal point leaves z alone)
    z = -transform_points(cam.view(), points)[:, 2]
    np.testing.assert_allclose(cam.linearize_depth(ndc[:, 2]), z, rtol=1e-9)


def test_plain_camera_intrinsics() -> None:
    """A centred camera: fx = fy = (H/2) / tan(fov/2), principal point at the centre."""
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), fov_y_deg=50.0)
    f = 0.5 * H / math.tan(math.radians(25.0))
    np.testing.assert_allclose(
        cam.intrinsics(W, H), [[f, 0, (W - 1) / 2], [0, f, (H - 1) / 2], [0, 0, 1]], atol=1e-12
    )
    np.testing.assert_allclose(cam.pose("opengl"), translate((0, 0, 5)), atol=1e-15)


@pytest.mark.parametrize(
    ("k", "message"),
    [
        (np.eye(4), "3x3"),
        ([[0.0, 0, 1], [0, 50, 1], [0, 0, 1]], "singular"),
        ([[50.0, 1, 1], [0, 50, 1], [0, 0, 1]], "skew"),
        ([[50.0, 0, 1], [0, 50, 1], [0, 1, 1]], "last row"),
    ],
)
def test_bad_intrinsics(k: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        Camera.from_intrinsics(k, W, H, np.eye(4))


def test_bad_pose_and_convention() -> None:
    with pytest.raises(ValueError, match="not rigid"):
        Camera.from_intrinsics(K, W, H, np.diag([2.0, 1, 1, 1]))
    with pytest.raises(ValueError, match="not rigid"):
        Camera.from_intrinsics(K, W, H, np.diag([1.0, 1, -1, 1]))  # a mirror
    with pytest.raises(ValueError, match="4x4"):
        Camera.from_intrinsics(K, W, H, np.eye(3))
    with pytest.raises(ValueError, match="pose convention"):
        Camera.from_intrinsics(K, W, H, np.eye(4), convention="blender")
    with pytest.raises(ValueError, match="orthographic"):
        Camera(eye=(0, 0, 1), target=(0, 0, 0), ortho_height=2.0).intrinsics(W, H)
    with pytest.raises(ValueError, match="width"):
        Camera(eye=(0, 0, 1), target=(0, 0, 0)).intrinsics(0, H)
