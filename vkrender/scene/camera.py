"""A camera: where it is, what it looks at, and its Vulkan projection (perspective or
orthographic).

The matrices follow :mod:`vkrender.scene.transforms`: right-handed view space
looking down -Z, Vulkan clip space with NDC y down and depth in [0, 1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import transforms

MAX_COORDINATE = 1e6
"""Largest absolute coordinate of ``eye`` and ``target``."""
MAX_DEPTH_RATIO = 1e7
"""Largest ``far / near``."""


@dataclass
class Camera:
    """A pinhole camera at ``eye`` looking at ``target`` with vertical field of view ``fov_y_deg``.

    ``ortho_height`` set (a positive number) makes it orthographic instead: the view is that
    many world units tall and as wide as the image's aspect allows (``fov_y_deg`` unused);
    glTF's orthographic cameras load as these (``ortho_height = 2 ymag``). The shaders
    take the view direction from ``eye`` as for a pinhole, so specular highlights of an
    orthographic view are those seen from ``eye``; deferred's tiled light culling assumes
    a perspective frustum, so the renderer refuses it with ranged lights (use the forward
    technique or ``culling="none"``).

    ``eye``, ``target`` and ``up`` are stored as float64 3-vectors. ``near`` and
    ``far`` are view-space distances along the view direction, ``0 < near < far``.
    Invalid fields raise ``ValueError`` naming the field; accepted: coordinates of ``eye``
    and ``target`` within ±MAX_COORDINATE (1e6), ``far / near`` <= MAX_DEPTH_RATIO (1e7).
    """

    eye: ArrayLike
    target: ArrayLike
    up: ArrayLike = (0.0, 1.0, 0.0)
    fov_y_deg: float = 45.0
    near: float = 0.1
    far: float = 100.0
    ortho_height: float | None = None

    def __post_init__(self) -> None:
        self.eye = _field_vector(self.eye, "eye")
        self.target = _field_vector(self.target, "target")
        self.up = _field_vector(self.up, "up")
        if np.array_equal(self.eye, self.target):
            raise ValueError(
                f"Camera.target must differ from Camera.eye, both are {self.eye.tolist()}"
            )
        if not np.any(self.up):
            raise ValueError("Camera.up must be a non-zero vector")
        forward = (self.target - self.eye) / np.linalg.norm(self.target - self.eye)
        if np.linalg.norm(np.cross(forward, self.up / np.linalg.norm(self.up))) < 1e-9:
            raise ValueError(f"Camera.up {self.up.tolist()} is parallel to the view direction")
        for name in ("fov_y_deg", "near", "far"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(
                value, (int, float, np.integer, np.floating)
            ):
                raise ValueError(f"Camera.{name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"Camera.{name} must be finite, got {value!r}")
            setattr(self, name, float(value))
        if not 0.0 < self.fov_y_deg < 180.0:
            raise ValueError(f"Camera.fov_y_deg must be in (0, 180), got {self.fov_y_deg!r}")
        if self.near <= 0.0:
            raise ValueError(f"Camera.near must be positive, got {self.near!r}")
        if self.far <= self.near:
            raise ValueError(
                f"Camera.far must be greater than near ({self.near!r}), got {self.far!r}"
            )
        if self.far / self.near > MAX_DEPTH_RATIO:
            raise ValueError(
                f"Camera.far / near is {self.far / self.near:.6g}; at most {MAX_DEPTH_RATIO:g} "
                "(the float32 depth buffer resolves nothing finer)"
            )
        if self.ortho_height is not None:
            h = self.ortho_height
            if isinstance(h, bool) or not isinstance(h, (int, float, np.integer, np.floating)):
                raise ValueError(f"Camera.ortho_height must be None or a number, got {h!r}")
            if not (math.isfinite(h) and 0.0 < h <= 2.0 * MAX_COORDINATE):
                raise ValueError(
                    f"Camera.ortho_height must be in (0, {2.0 * MAX_COORDINATE:g}], got {h!r}"
                )
            self.ortho_height = float(h)
        for name in ("eye", "target"):
            if np.max(np.abs(getattr(self, name))) > MAX_COORDINATE:
                raise ValueError(
                    f"Camera.{name} {getattr(self, name).tolist()} is beyond "
                    f"±{MAX_COORDINATE:g} (float32 view matrices)"
                )

    def view(self) -> NDArray[np.float64]:
        """World-to-view matrix (4, 4)."""
        return transforms.look_at(self.eye, self.target, self.up)

    def projection(self, aspect: float) -> NDArray[np.float64]:
        """View-to-clip matrix (4, 4) for an image of ``aspect`` = width / height."""
        if self.ortho_height is not None:
            return transforms.orthographic(self.ortho_height, aspect, self.near, self.far)
        return transforms.perspective(math.radians(self.fov_y_deg), aspect, self.near, self.far)

    def view_projection(self, aspect: float) -> NDArray[np.float64]:
        """World-to-clip matrix ``projection(aspect) @ view()``."""
        return self.projection(aspect) @ self.view()

    def linearize_depth(self, depth_ndc: ArrayLike) -> NDArray[np.float64]:
        """View-space distance along -Z for depth-buffer values ``depth_ndc`` in [0, 1].

        Inverts the projection's depth mapping: 0 gives ``near``, 1 gives ``far`` (linear
        in between for an orthographic camera). Works elementwise on arrays (e.g. a whole
        depth image).
        """
        d = np.asarray(depth_ndc, dtype=np.float64)
        if self.ortho_height is not None:
            return self.near + d * (self.far - self.near)
        return self.near * self.far / (self.far - d * (self.far - self.near))


def _field_vector(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """A finite float64 3-vector for a Camera field, or a ValueError naming it."""
    try:
        v = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"Camera.{name} must be a 3-vector of numbers, got {value!r}") from exc
    if v.shape != (3,):
        raise ValueError(f"Camera.{name} must be a 3-vector, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"Camera.{name} must be finite, got {v.tolist()}")
    return v
