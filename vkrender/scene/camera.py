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

from ..options import POSE_CONVENTIONS, PoseConvention, check_choice
from . import intrinsics as intr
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

    ``pixel_aspect`` (fx / fy) and ``principal`` (where the view axis meets the image, in
    NDC: x right, y down, ±1 the edges) give a perspective camera a pinhole's full
    intrinsics: `from_intrinsics` sets them from a K, `intrinsics` reads K back.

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
    pixel_aspect: float = 1.0
    principal: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        self._check_intrinsic_fields()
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

    def _check_intrinsic_fields(self) -> None:
        """ValueError for a ``pixel_aspect`` or ``principal`` that is no finite positive
        number / NDC pair, or that is set on an orthographic camera."""
        a = self.pixel_aspect
        if isinstance(a, bool) or not isinstance(a, (int, float, np.integer, np.floating)):
            raise ValueError(f"Camera.pixel_aspect must be a number, got {a!r}")
        if not (math.isfinite(a) and a > 0.0):
            raise ValueError(f"Camera.pixel_aspect must be positive and finite, got {a!r}")
        self.pixel_aspect = float(a)
        try:
            p = np.array(self.principal, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"Camera.principal must be two numbers, got {self.principal!r}"
            ) from exc
        if p.shape != (2,) or not np.all(np.isfinite(p)) or np.max(np.abs(p)) > MAX_COORDINATE:
            raise ValueError(
                f"Camera.principal must be two finite NDC numbers, got {self.principal!r}"
            )
        self.principal = (float(p[0]), float(p[1]))
        if self.ortho_height is not None and (self.pixel_aspect != 1.0 or any(self.principal)):
            raise ValueError(
                "Camera.pixel_aspect and Camera.principal describe a pinhole; an orthographic "
                "camera (ortho_height set) takes neither"
            )

    @property
    def centred(self) -> bool:
        """The view axis meets the image's centre (no principal-point offset)."""
        return not any(self.principal)

    @classmethod
    def from_intrinsics(
        cls,
        k: ArrayLike,
        width: int,
        height: int,
        pose: ArrayLike,
        convention: PoseConvention = "opencv",
        near: float = 0.1,
        far: float = 100.0,
    ) -> Camera:
        """The camera of pinhole intrinsics ``k`` (3×3, pixels of a ``width`` × ``height``
        image, OpenCV's pixel convention) at ``pose`` (4×4 camera-to-world, axes of
        ``convention``: ``"opencv"`` or ``"opengl"``; `vkrender.scene.intrinsics`).
        A K that is not 3×3 or is singular, or a pose that is not rigid, raise ValueError."""
        m = intr.check_intrinsics(k)
        w, h = intr.check_size(width, height)
        gl_pose = intr.check_pose(pose, convention)
        fx, fy, cx, cy = m[0, 0], m[1, 1], m[0, 2], m[1, 2]
        eye = gl_pose[:3, 3]
        return cls(
            eye=eye,
            target=eye - gl_pose[:3, 2],
            up=gl_pose[:3, 1],
            fov_y_deg=math.degrees(2.0 * math.atan(0.5 * h / fy)),
            near=near,
            far=far,
            pixel_aspect=float(fx / fy),
            principal=intr.principal_ndc(cx, cy, w, h),
        )

    def intrinsics(self, width: int, height: int) -> NDArray[np.float64]:
        """K (3×3) of this camera for a ``width`` × ``height`` image, OpenCV's pixel
        convention (`vkrender.scene.intrinsics`); an orthographic camera has none."""
        if self.ortho_height is not None:
            raise ValueError("an orthographic camera has no pinhole intrinsics K")
        w, h = intr.check_size(width, height)
        fy = 0.5 * h / math.tan(0.5 * math.radians(self.fov_y_deg))
        cx, cy = intr.principal_pixels(self.principal, w, h)
        return np.array([[self.pixel_aspect * fy, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])

    def pose(self, convention: PoseConvention = "opencv") -> NDArray[np.float64]:
        """Camera-to-world (4×4, rigid) in the axes of ``convention`` (``"opencv"``: x
        right, y down, looking down +z; ``"opengl"``: x right, y up, looking down −z)."""
        check_choice(convention, POSE_CONVENTIONS, "pose convention")
        view = self.view()
        gl = np.eye(4)
        gl[:3, :3] = view[:3, :3].T
        gl[:3, 3] = self.eye
        return gl @ intr.OPENCV_FROM_OPENGL if convention == "opencv" else gl

    def view(self) -> NDArray[np.float64]:
        """World-to-view matrix (4, 4)."""
        return transforms.look_at(self.eye, self.target, self.up)

    def projection(self, aspect: float) -> NDArray[np.float64]:
        """View-to-clip matrix (4, 4) for an image of ``aspect`` = width / height."""
        if self.ortho_height is not None:
            return transforms.orthographic(self.ortho_height, aspect, self.near, self.far)
        return transforms.perspective(
            math.radians(self.fov_y_deg),
            aspect,
            self.near,
            self.far,
            pixel_aspect=self.pixel_aspect,
            principal=self.principal,
        )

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
