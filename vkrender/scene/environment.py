"""An environment: the radiance arriving from every direction, for image-based lighting.

Pure data, checked at construction; `vkrender.gpu_scene.environment` turns it into a cube map
on the GPU and prefilters it there (specular per roughness level, diffuse irradiance as
nine spherical-harmonic coefficients, the split-sum BRDF table). Radiance is linear RGB in
the units of `Scene.background`: a white diffuse surface (k_d = 1) under an environment of
constant radiance 1 shows radiance 1.

Three sources:

- `Environment.constant(radiance)`: the same radiance from every direction (the white
  furnace).
- `Environment.sky(...)`: an analytic sky. With y the up component of the unit direction d,
  above the horizon (y ≥ 0) ``L = horizon + (zenith − horizon) √y``; below it
  ``L = horizon + (ground − horizon) √(−y)``; plus ``sun`` inside the disc of angular radius
  ``sun_radius_deg`` around ``sun_direction`` (``d · s ≥ cos radius``).
- `Environment.cube(faces)`: six square float faces, (6, S, S, 3 or 4), in the order
  +X, −X, +Y, −Y, +Z, −Z and Vulkan's face orientation (`vkrender.scene.cubemap`), e.g. the
  linear radiance of `Renderer.prepare_cubemap` (the scene rendered from a point with the
  layered pass): uploaded as they are.
- `Environment.equirect(image)`: an equirectangular (latitude-longitude) float image,
  (H, W, 3 or 4), converted to a cube on the GPU. Row 0 is straight up (+Y), the last row
  straight down; column u ∈ [0, 1) looks along azimuth φ = 2π u − π measured from −Z toward
  +X: ``d = (sin θ sin φ, cos θ, −sin θ cos φ)`` with θ = π (v) the polar angle, v the row
  coordinate in [0, 1] (texel centres at (row + ½) / H). The centre column looks along −Z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .materials import Color, _rgb

KINDS = ("constant", "sky", "equirect", "cube")
MAX_SIZE = 1024  # cube face size
MAX_ENV_RADIANCE = 65504.0  # the largest RGBA16F value: the cube maps' format


@dataclass(frozen=True, eq=False)
class Environment:
    """Where the light of image-based lighting comes from (see the module docstring); make
    one with `constant`, `sky` or `equirect`. ``size``: the cube's face size in texels (a
    power of two, 8..1024), also the size of the prefiltered cube's level 0.
    ``background``: the environment is what the camera sees where there is no geometry."""

    kind: str
    size: int = 128
    radiance: Color = (1.0, 1.0, 1.0)
    zenith: Color = (0.0, 0.0, 0.0)
    horizon: Color = (0.0, 0.0, 0.0)
    ground: Color = (0.0, 0.0, 0.0)
    sun: Color = (0.0, 0.0, 0.0)
    sun_direction: tuple[float, float, float] = (0.0, 1.0, 0.0)
    sun_radius_deg: float = 0.0
    image: np.ndarray | None = None
    background: bool = True

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(
                f"environment kind must be one of {', '.join(KINDS)}, got {self.kind!r}"
            )
        size = self.size
        if not (
            isinstance(size, (int, np.integer)) and 8 <= size <= MAX_SIZE and size & (size - 1) == 0
        ):
            raise ValueError(
                f"environment size must be a power of two in 8..{MAX_SIZE}, got {size!r}"
            )
        object.__setattr__(self, "size", int(size))
        for name in ("radiance", "zenith", "horizon", "ground", "sun"):
            rgb = _rgb(getattr(self, name), f"environment {name}")
            if max(rgb) > MAX_ENV_RADIANCE:
                raise ValueError(
                    f"environment {name} {rgb} exceeds {MAX_ENV_RADIANCE:g} per channel "
                    "(the largest value of its RGBA16F cube)"
                )
            object.__setattr__(self, name, rgb)
        d = np.asarray(self.sun_direction, dtype=np.float64)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-12:
            raise ValueError(
                f"environment sun_direction must be a finite non-zero 3-vector, "
                f"got {self.sun_direction!r}"
            )
        d = d / np.linalg.norm(d)
        object.__setattr__(self, "sun_direction", (float(d[0]), float(d[1]), float(d[2])))
        r = float(self.sun_radius_deg)
        if not 0.0 <= r <= 90.0:
            raise ValueError(f"environment sun_radius_deg must be in 0..90, got {r!r}")
        object.__setattr__(self, "sun_radius_deg", r)
        if self.kind == "equirect":
            object.__setattr__(self, "image", _check_image(self.image))
        elif self.kind == "cube":
            faces = _check_faces(self.image)
            if faces.shape[1] != self.size:
                raise ValueError(
                    f"environment cube faces are {faces.shape[1]}² texels but size is "
                    f"{self.size}; leave size out"
                )
            object.__setattr__(self, "image", faces)
        elif self.image is not None:
            raise ValueError(f"environment kind {self.kind!r} takes no image")

    @classmethod
    def constant(cls, radiance: Color | float = 1.0, size: int = 8) -> Environment:
        """The same ``radiance`` from every direction."""
        return cls("constant", size=size, radiance=_rgb(radiance, "environment radiance"))

    @classmethod
    def sky(
        cls,
        zenith: Color = (0.08, 0.16, 0.40),
        horizon: Color = (0.50, 0.55, 0.62),
        ground: Color = (0.12, 0.11, 0.10),
        sun: Color = (60.0, 55.0, 45.0),
        sun_direction: tuple[float, float, float] = (-0.5, 0.6, 0.6),
        sun_radius_deg: float = 2.0,
        size: int = 128,
    ) -> Environment:
        """The analytic gradient sky with a sun disc of the module docstring."""
        return cls(
            "sky",
            size=size,
            zenith=zenith,
            horizon=horizon,
            ground=ground,
            sun=sun,
            sun_direction=sun_direction,
            sun_radius_deg=sun_radius_deg,
        )

    @classmethod
    def equirect(cls, image: np.ndarray, size: int = 128) -> Environment:
        """An equirectangular float image (H, W, 3 or 4; linear radiance), see the module
        docstring for its orientation."""
        return cls("equirect", size=size, image=image)

    @classmethod
    def cube(cls, faces: np.ndarray) -> Environment:
        """Six float faces (6, S, S, 3 or 4; linear radiance), +X, −X, +Y, −Y, +Z, −Z in
        Vulkan's orientation; S, a power of two in 8..1024, is the size."""
        if not isinstance(faces, np.ndarray):
            raise TypeError(
                f"environment cube faces must be a numpy array, got {type(faces).__name__}"
            )
        size = faces.shape[1] if faces.ndim == 4 else 0
        return cls("cube", size=size if size >= 8 else 8, image=faces)

    @property
    def levels(self) -> int:
        """Mip levels of the prefiltered specular cube, one per roughness level: roughness
        k / (levels − 1) at level k (at least 4 texels on the last level's face)."""
        return min(6, int(np.log2(self.size)) - 1)


def _check_faces(faces: object) -> np.ndarray:
    if not isinstance(faces, np.ndarray):
        raise TypeError(f"environment cube faces must be a numpy array, got {type(faces).__name__}")
    if (
        faces.ndim != 4
        or faces.shape[0] != 6
        or faces.shape[1] != faces.shape[2]
        or faces.shape[3] not in (3, 4)
    ):
        raise ValueError(
            f"environment cube faces must be (6, S, S, 3 or 4), got shape {faces.shape}"
        )
    return _radiance_rgba(faces, "cube faces")


def _check_image(image: object) -> np.ndarray:
    if not isinstance(image, np.ndarray):
        raise TypeError(f"environment image must be a numpy array, got {type(image).__name__}")
    if image.ndim != 3 or image.shape[2] not in (3, 4) or image.shape[0] < 2 or image.shape[1] < 2:
        raise ValueError(
            f"environment image must be (H, W, 3 or 4) with H, W >= 2, got shape {image.shape}"
        )
    if image.shape[0] > 8192 or image.shape[1] > 16384:
        raise ValueError(f"environment image of {image.shape[1]}x{image.shape[0]} is too large")
    return _radiance_rgba(image, "image")


def _radiance_rgba(array: np.ndarray, what: str) -> np.ndarray:
    """``array``'s RGB as float32 RGBA (alpha 1), checked: float, finite, in range."""
    if array.dtype.kind != "f":
        raise ValueError(f"environment {what} must be float (linear radiance), got {array.dtype}")
    px = array[..., :3]
    if not np.all(np.isfinite(px)) or np.any(px < 0) or np.any(px > MAX_ENV_RADIANCE):
        raise ValueError(
            f"environment {what} radiance must be finite and in [0, {MAX_ENV_RADIANCE:g}] (RGBA16F)"
        )
    rgba = np.ones((*array.shape[:-1], 4), np.float32)
    rgba[..., :3] = px
    return rgba
