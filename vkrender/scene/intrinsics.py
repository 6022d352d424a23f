"""Pinhole intrinsics K and camera poses: the vision conventions a `Camera` is given in and
read back as.

K (3×3) maps a point in camera coordinates (OpenCV axes: x right, y down, z forward) to
pixels: ``u = fx x / z + cx``, ``v = fy y / z + cy``, in OpenCV's pixel convention, the
centre of the top-left pixel at (0, 0) (so a centred camera of a W × H image has
``cx = (W − 1) / 2``). The same K serves both conventions; ``convention`` says only how a
pose's axes are read: ``"opencv"`` (x right, y down, looking down +z) or ``"opengl"``
(x right, y up, looking down −z, vkrender's view space). A pose is camera-to-world, 4×4.

In NDC (`vkrender.scene.transforms`) pixel x's centre is ``(x + 0.5) / W · 2 − 1``, so the
principal point (cx, cy) is NDC ``((2 cx + 1) / W − 1, (2 cy + 1) / H − 1)``.
Pure numpy.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..options import POSE_CONVENTIONS, check_choice

RIGID_TOLERANCE = 1e-6
"""Largest deviation of a pose's rotation from orthonormal (|RᵀR − I|, |det R − 1|)."""
OPENCV_FROM_OPENGL = np.diag([1.0, -1.0, -1.0, 1.0])
"""Flips y and z: an OpenGL-axes pose times this is the OpenCV-axes pose (its own inverse)."""


def check_intrinsics(k: ArrayLike) -> NDArray[np.float64]:
    """K as float64 (3, 3), or a ValueError: not 3×3, not finite, skewed, a last row other
    than (0, 0, 1), or a focal length that is not positive (singular or mirrored)."""
    try:
        m = np.array(k, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"intrinsics K must be a 3x3 matrix of numbers, got {k!r}") from exc
    if m.shape != (3, 3):
        raise ValueError(f"intrinsics K must be a 3x3 matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError("intrinsics K must be finite")
    if not (m[0, 0] > 0.0 and m[1, 1] > 0.0):
        raise ValueError(
            f"intrinsics K is singular or mirrored: fx = {m[0, 0]!r}, fy = {m[1, 1]!r} "
            "must both be positive"
        )
    if m[0, 1] != 0.0 or m[1, 0] != 0.0:
        raise ValueError(f"intrinsics K has skew ({m[0, 1]!r}, {m[1, 0]!r}); only 0 is supported")
    if not np.array_equal(m[2], [0.0, 0.0, 1.0]):
        raise ValueError(f"intrinsics K's last row must be (0, 0, 1), got {m[2].tolist()}")
    return m


def check_pose(pose: ArrayLike, convention: str) -> NDArray[np.float64]:
    """A rigid camera-to-world pose in OpenGL axes (float64 4×4), from one in ``convention``;
    a ValueError for a pose that is not 4×4, finite, a rotation and a translation."""
    check_choice(convention, POSE_CONVENTIONS, "pose convention")
    try:
        m = np.array(pose, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"pose must be a 4x4 matrix of numbers, got {pose!r}") from exc
    if m.shape != (4, 4):
        raise ValueError(f"pose must be a 4x4 matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError("pose must be finite")
    if not np.array_equal(m[3], [0.0, 0.0, 0.0, 1.0]):
        raise ValueError(f"pose is not rigid: its last row is {m[3].tolist()}, not (0, 0, 0, 1)")
    r = m[:3, :3]
    off = float(np.max(np.abs(r.T @ r - np.eye(3))))
    det = float(np.linalg.det(r))
    if off > RIGID_TOLERANCE or abs(det - 1.0) > RIGID_TOLERANCE:
        raise ValueError(
            f"pose is not rigid: its rotation is off orthonormal by {off:.3g} and has "
            f"determinant {det:.6g} (a rotation within {RIGID_TOLERANCE:g} is needed)"
        )
    return m @ OPENCV_FROM_OPENGL if convention == "opencv" else m


def principal_ndc(cx: float, cy: float, width: int, height: int) -> tuple[float, float]:
    """The NDC point of pixel coordinates (cx, cy) of a ``width`` × ``height`` image."""
    return (2.0 * cx + 1.0) / width - 1.0, (2.0 * cy + 1.0) / height - 1.0


def principal_pixels(ndc: ArrayLike, width: int, height: int) -> tuple[float, float]:
    """Pixel coordinates (cx, cy) of the NDC point ``ndc``: `principal_ndc`'s inverse."""
    x, y = np.asarray(ndc, dtype=np.float64)
    return ((x + 1.0) * width - 1.0) / 2.0, ((y + 1.0) * height - 1.0) / 2.0


def check_size(width: object, height: object) -> tuple[int, int]:
    """Two positive image dimensions, or a ValueError."""
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
            raise ValueError(f"image {name} must be a positive integer, got {value!r}")
    return int(width), int(height)  # type: ignore[call-overload]
