"""Lights in the lecture's convention (SPEC §3).

A light's ``color × intensity`` is its radiance L_i, defined through an ideal white diffuse
surface: facing a point light at distance 1 such a surface shows exactly L_i (L_i = π L_o,
so the π of the Lambert BRDF cancels). Point and spot lights fall off as 1/d², optionally
windowed to zero at ``range``.

Accepted values are those the shaders evaluate in float32 to the same image through every
path (baked and unbaked forward, tiled and brute-force deferred); anything else raises a
``ValueError`` naming the field and the bound:

* ``color × intensity`` (each channel): finite, in [0, MAX_RADIANCE];
* ``position``: each coordinate within ±MAX_COORDINATE; ``direction``: non-zero, finite;
* ``range``: None (unbounded) or in [MIN_RANGE, MAX_RANGE] (a smaller range squares to
  nothing in float32, a larger one reaches as far as no range);
* spot cone: 0 <= inner_deg < outer_deg <= 90 with outer_deg - inner_deg >= MIN_CONE_GAP_DEG
  (a narrower soft edge divides by a cosine difference below float32's resolution).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

Vec3 = tuple[float, float, float]

MAX_RADIANCE = 1e6
"""Largest radiance ``color × intensity`` per channel (its products with 1/d², the BRDF's
normalisation and the sum over lights stay finite in float32)."""
MAX_COORDINATE = 1e6
"""Largest absolute coordinate of a light's position (d⁴ must stay finite in float32)."""
MIN_RANGE, MAX_RANGE = 1e-3, 1e6
"""Bounds of a light's ``range``."""
MIN_CONE_GAP_DEG = 0.1
"""Narrowest soft edge of a spot cone, ``outer_deg - inner_deg``."""


def _vec3(value: object, what: str) -> Vec3:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a finite 3-vector, got {value!r}") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be a finite 3-vector, got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _number(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{what} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{what} must be finite, got {value!r}")
    return float(value)


def _check_position(light: PointLight | SpotLight) -> None:
    kind = type(light).__name__
    position = _vec3(light.position, f"{kind} position")
    if max(abs(c) for c in position) > MAX_COORDINATE:
        raise ValueError(
            f"{kind} position {position} is beyond ±{MAX_COORDINATE:g} (float32 falloff)"
        )
    object.__setattr__(light, "position", position)


def _check_range(light: PointLight | SpotLight) -> None:
    if light.range is None:
        return
    kind = type(light).__name__
    value = _number(light.range, f"{kind} range")
    if not MIN_RANGE <= value <= MAX_RANGE:
        raise ValueError(
            f"{kind} range must be None (unbounded) or in [{MIN_RANGE:g}, {MAX_RANGE:g}], "
            f"got {light.range!r}"
        )
    object.__setattr__(light, "range", value)


def _check_common(light: PointLight | SpotLight | DirectionalLight) -> None:
    kind = type(light).__name__
    object.__setattr__(light, "color", _vec3(light.color, f"{kind} color"))
    intensity = _number(light.intensity, f"{kind} intensity")
    if min(light.color) < 0 or intensity < 0:
        raise ValueError(f"{kind}: color and intensity must be >= 0")
    object.__setattr__(light, "intensity", intensity)
    peak = max(light.color) * intensity
    if peak > MAX_RADIANCE:
        raise ValueError(
            f"{kind}: color × intensity reaches {peak:.6g}; the largest radiance is "
            f"{MAX_RADIANCE:g} per channel (float32 shading)"
        )


@dataclass(frozen=True)
class PointLight:
    """An isotropic point light at ``position``; ``range`` (if set) bounds its reach;
    ``shadows``: it casts omnidirectional shadows (a distance cube map, rendered each
    frame, `vkrender.gpu_scene.shadows`)."""

    position: Vec3
    color: Vec3 = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    range: float | None = None
    shadows: bool = False

    def __post_init__(self) -> None:
        _check_position(self)
        _check_common(self)
        _check_range(self)

    @property
    def radiance(self) -> np.ndarray:
        return np.asarray(self.color) * self.intensity


@dataclass(frozen=True)
class SpotLight:
    """A point light limited to a cone around ``direction`` (inner/outer half-angles, deg);
    ``shadows``: it casts shadows (the point lights' distance cube, bias and filtering)."""

    position: Vec3
    direction: Vec3
    color: Vec3 = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    inner_deg: float = 20.0
    outer_deg: float = 30.0
    range: float | None = None
    shadows: bool = False

    def __post_init__(self) -> None:
        _check_position(self)
        object.__setattr__(self, "direction", _vec3(self.direction, "SpotLight direction"))
        _check_common(self)
        if np.linalg.norm(self.direction) == 0:
            raise ValueError("SpotLight direction must be non-zero")
        inner = _number(self.inner_deg, "SpotLight inner_deg")
        outer = _number(self.outer_deg, "SpotLight outer_deg")
        if not 0 <= inner < outer <= 90:
            raise ValueError(
                f"SpotLight needs 0 <= inner_deg < outer_deg <= 90, got "
                f"{self.inner_deg}, {self.outer_deg}"
            )
        if outer - inner < MIN_CONE_GAP_DEG:
            raise ValueError(
                f"SpotLight outer_deg - inner_deg must be >= {MIN_CONE_GAP_DEG:g} degrees "
                f"(float32 cone edge), got {outer} - {inner}"
            )
        _check_range(self)

    @property
    def radiance(self) -> np.ndarray:
        return np.asarray(self.color) * self.intensity


@dataclass(frozen=True)
class DirectionalLight:
    """A light infinitely far away, travelling along ``direction``; no falloff;
    ``shadows``: it casts shadows (an orthographic distance map fitted to the scene's
    bounds, with the point lights' slope-scaled bias and filtering)."""

    direction: Vec3
    color: Vec3 = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    shadows: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "direction", _vec3(self.direction, "DirectionalLight direction"))
        _check_common(self)
        if np.linalg.norm(self.direction) == 0:
            raise ValueError("DirectionalLight direction must be non-zero")

    @property
    def radiance(self) -> np.ndarray:
        return np.asarray(self.color) * self.intensity


Light = PointLight | SpotLight | DirectionalLight
