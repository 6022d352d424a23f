"""4x4 transforms for the renderer, and the one place the Vulkan clip-space convention lives.

Conventions:

* Column vectors: a point transforms as ``p' = M @ p``, so ``A @ B`` applies ``B``
  first. Matrices are (4, 4) float64 numpy arrays; convert to float32 (and to
  column-major if a shader expects it) only when uploading.
* Right-handed world, +Y up; rotations by a positive angle are counter-clockwise
  when looking down the axis towards the origin.
* View space (from :func:`look_at`): camera at the origin looking down -Z, +Y up,
  +X right.
* Clip space (from :func:`perspective` and :func:`orthographic`) is Vulkan's: NDC ``x``
  in [-1, 1] grows to the right, NDC ``y`` in [-1, 1] grows DOWNWARDS, so world +Y appears
  at the top of the image and row 0 is the top row; depth ``z_ndc`` is in [0, 1], 0 at the near
  plane and 1 at the far plane. The flip of ``y`` and the 0..1 depth remap are done
  in the projection matrices only, never in shaders or viewports.
* Pixel ``(x, y)`` of a W x H image (``x`` the column, ``y`` the row from the top)
  has its centre at NDC ``((x + 0.5) / W * 2 - 1, (y + 0.5) / H * 2 - 1)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Matrix = NDArray[np.float64]


def _vector3(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """A finite 3-vector as float64, or a ValueError naming the argument."""
    try:
        v = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a 3-vector of numbers, got {value!r}") from exc
    if v.shape != (3,):
        raise ValueError(f"{name} must be a 3-vector, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {v.tolist()}")
    return v


def _matrix(m: ArrayLike, name: str = "m") -> Matrix:
    """A finite 4x4 matrix as float64, or a ValueError naming the argument."""
    a = np.asarray(m, dtype=np.float64)
    if a.shape != (4, 4):
        raise ValueError(f"{name} must be a 4x4 matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def translate(t: ArrayLike) -> Matrix:
    """Translation by the 3-vector ``t``."""
    m = np.eye(4)
    m[:3, 3] = _vector3(t, "t")
    return m


def scale(s: float | ArrayLike) -> Matrix:
    """Scale by a scalar (uniform) or per-axis 3-vector ``s``."""
    values = np.asarray(s, dtype=np.float64)
    if values.shape == ():
        values = np.full(3, float(values))
    factors = _vector3(values, "s")
    return np.diag([*factors, 1.0])


def rotate(axis: ArrayLike, angle_rad: float) -> Matrix:
    """Right-handed rotation by ``angle_rad`` about ``axis`` through the origin (Rodrigues).

    ``axis`` need not be unit length but must not be zero.
    """
    k = _vector3(axis, "axis")
    length = np.linalg.norm(k)
    if length == 0.0:
        raise ValueError("axis must be a non-zero vector")
    if not np.isfinite(angle_rad):
        raise ValueError(f"angle_rad must be finite, got {angle_rad!r}")
    x, y, z = k / length
    cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    m = np.eye(4)
    m[:3, :3] = np.eye(3) + np.sin(angle_rad) * cross + (1.0 - np.cos(angle_rad)) * (cross @ cross)
    return m


def rotate_x(angle_rad: float) -> Matrix:
    """Right-handed rotation about +X (takes +Y towards +Z)."""
    return rotate((1.0, 0.0, 0.0), angle_rad)


def rotate_y(angle_rad: float) -> Matrix:
    """Right-handed rotation about +Y (takes +Z towards +X)."""
    return rotate((0.0, 1.0, 0.0), angle_rad)


def rotate_z(angle_rad: float) -> Matrix:
    """Right-handed rotation about +Z (takes +X towards +Y)."""
    return rotate((0.0, 0.0, 1.0), angle_rad)


def look_at(eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, 1.0, 0.0)) -> Matrix:
    """World-to-view matrix of a camera at ``eye`` looking at ``target``.

    In view space the camera sits at the origin looking down -Z, with +X to its
    right and +Y the component of ``up`` perpendicular to the view direction.
    Raises ``ValueError`` when ``eye == target`` or ``up`` is zero or parallel to
    the view direction (the roll would be undefined).
    """
    e = _vector3(eye, "eye")
    forward = _vector3(target, "target") - e
    u = _vector3(up, "up")
    distance = np.linalg.norm(forward)
    if distance == 0.0:
        raise ValueError(f"eye and target must differ, both are {e.tolist()}")
    up_length = np.linalg.norm(u)
    if up_length == 0.0:
        raise ValueError("up must be a non-zero vector")
    forward = forward / distance
    right = np.cross(forward, u / up_length)
    right_length = np.linalg.norm(right)
    if right_length < 1e-9:
        raise ValueError(f"up {u.tolist()} is parallel to the view direction {forward.tolist()}")
    right = right / right_length
    true_up = np.cross(right, forward)
    m = np.eye(4)
    m[0, :3] = right
    m[1, :3] = true_up
    m[2, :3] = -forward
    m[:3, 3] = -m[:3, :3] @ e
    return m


def perspective(
    fov_y_rad: float,
    aspect: float,
    near: float,
    far: float,
    *,
    pixel_aspect: float = 1.0,
    principal: tuple[float, float] = (0.0, 0.0),
) -> Matrix:
    """Perspective projection from view space (looking down -Z) to Vulkan clip space.

    It is the OpenGL matrix with row 1 negated (NDC y points down, so world +Y is
    at the top of the image) and z remapped so that ``z_ndc = 0`` at ``-near`` and
    1 at ``-far``. ``fov_y_rad`` is the full vertical field of view, ``aspect`` is
    width / height.

    Off-centre and anisotropic projections (a camera from intrinsics, fx ≠ fy and a
    principal point off the image centre): ``pixel_aspect`` = fx / fy scales x, and
    ``principal`` is where the view axis meets the image, in NDC (x right, y down, ±1 the
    image's edges): a view-space point on the axis lands there.
    """
    if not (np.isfinite(fov_y_rad) and 0.0 < fov_y_rad < np.pi):
        raise ValueError(f"fov_y_rad must be in (0, pi), got {fov_y_rad!r}")
    if not (np.isfinite(aspect) and aspect > 0.0):
        raise ValueError(f"aspect must be a positive finite number, got {aspect!r}")
    if not (np.isfinite(near) and near > 0.0):
        raise ValueError(f"near must be a positive finite number, got {near!r}")
    if not (np.isfinite(far) and far > near):
        raise ValueError(f"far must be finite and greater than near ({near!r}), got {far!r}")
    if not (np.isfinite(pixel_aspect) and pixel_aspect > 0.0):
        raise ValueError(f"pixel_aspect must be a positive finite number, got {pixel_aspect!r}")
    px, py = _principal(principal)
    f = 1.0 / np.tan(0.5 * fov_y_rad)
    m = np.zeros((4, 4))
    m[0, 0] = pixel_aspect * f / aspect
    m[1, 1] = -f
    # x_ndc = m00 x / -z + px: the column multiplies z, whose w is -z.
    m[0, 2] = -px
    m[1, 2] = -py
    m[2, 2] = far / (near - far)
    m[2, 3] = near * far / (near - far)
    m[3, 2] = -1.0
    return m


def _principal(principal: ArrayLike) -> tuple[float, float]:
    """A finite NDC point (x, y) as two floats, or a ValueError."""
    p = np.asarray(principal, dtype=np.float64)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise ValueError(f"principal must be two finite NDC coordinates, got {principal!r}")
    return float(p[0]), float(p[1])


def orthographic(height: float, aspect: float, near: float, far: float) -> Matrix:
    """Orthographic projection from view space (looking down -Z) to Vulkan clip space.

    The view is ``height`` tall and ``height × aspect`` wide, centred on the view axis; as
    in `perspective`, NDC y points down and ``z_ndc`` runs from 0 at ``-near`` to 1 at
    ``-far`` (here linearly).
    """
    if not (np.isfinite(height) and height > 0.0):
        raise ValueError(f"height must be a positive finite number, got {height!r}")
    if not (np.isfinite(aspect) and aspect > 0.0):
        raise ValueError(f"aspect must be a positive finite number, got {aspect!r}")
    if not (np.isfinite(near) and near > 0.0):
        raise ValueError(f"near must be a positive finite number, got {near!r}")
    if not (np.isfinite(far) and far > near):
        raise ValueError(f"far must be finite and greater than near ({near!r}), got {far!r}")
    m = np.zeros((4, 4))
    m[0, 0] = 2.0 / (height * aspect)
    m[1, 1] = -2.0 / height
    m[2, 2] = 1.0 / (near - far)
    m[2, 3] = near / (near - far)
    m[3, 3] = 1.0
    return m


def normal_matrix(m: ArrayLike) -> NDArray[np.float64]:
    """The 3x3 matrix ``(M3^T)^-1`` that maps normals when ``m`` maps points.

    ``M3`` is the upper-left 3x3 of ``m`` (a 4x4 or 3x3 matrix); for a model-view
    matrix this is the usual ``(ModelView^T)^-1``. It keeps normals perpendicular
    to surfaces under non-uniform scale, where ``M3`` itself would not. The
    result is not normalised; renormalise the transformed normals.
    """
    a = np.asarray(m, dtype=np.float64)
    if a.shape not in ((4, 4), (3, 3)):
        raise ValueError(f"m must be a 4x4 or 3x3 matrix, got shape {a.shape}")
    upper = a[:3, :3]
    if not np.all(np.isfinite(upper)):
        raise ValueError("m must be finite")
    try:
        inverse = np.linalg.inv(upper)
    except np.linalg.LinAlgError as exc:
        raise ValueError(
            "m's upper-left 3x3 is singular, so normals cannot be transformed"
        ) from exc
    return inverse.T


def transform_points(m: ArrayLike, p: ArrayLike) -> NDArray[np.float64]:
    """Apply ``m`` to points ``p`` ((N, 3) or (3,)), dividing by w when it is not 1.

    Raises ``ValueError`` where a point ends up with ``w == 0`` (on the camera
    plane of a projection), which has no finite image.
    """
    a = _matrix(m)
    points = np.asarray(p, dtype=np.float64)
    if points.shape[-1:] != (3,) or points.ndim not in (1, 2):
        raise ValueError(f"p must have shape (N, 3) or (3,), got {points.shape}")
    flat = points.reshape(-1, 3)
    result = flat @ a[:3, :3].T + a[:3, 3]
    w = flat @ a[3, :3] + a[3, 3]
    if np.any(w == 0.0):
        raise ValueError(
            f"{int(np.count_nonzero(w == 0.0))} point(s) map to w = 0 and have no finite image"
        )
    divide = w != 1.0
    result[divide] /= w[divide, None]
    return result.reshape(points.shape)


def transform_normals(m: ArrayLike, n: ArrayLike) -> NDArray[np.float64]:
    """Apply :func:`normal_matrix` of ``m`` to normals ``n`` ((N, 3) or (3,)) and renormalise.

    Zero normals stay zero.
    """
    normals = np.asarray(n, dtype=np.float64)
    if normals.shape[-1:] != (3,) or normals.ndim not in (1, 2):
        raise ValueError(f"n must have shape (N, 3) or (3,), got {normals.shape}")
    flat = normals.reshape(-1, 3) @ normal_matrix(m).T
    length = np.linalg.norm(flat, axis=1)
    nonzero = length > 0.0
    flat[nonzero] /= length[nonzero, None]
    return flat.reshape(normals.shape)
