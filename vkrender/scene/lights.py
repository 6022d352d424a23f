"""Lights in the lecture's convention (SPEC §3).

A light's ``color × intensity`` is its radiance L_i, defined through an ideal white diffuse
surface: facing a point light at distance 1 such a surface shows exactly L_i (L_i = π L_o,
so the π of the Lambert BRDF cancels). Point and spot lights fall off as 1/d², optionally
windowed to zero at ``range``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

Vec3 = tuple[float, float, float]


def _vec3(value: object, what: str) -> Vec3:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be a finite 3-vector, got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _check_common(light: PointLight | SpotLight | DirectionalLight) -> None:
    object.__setattr__(light, "color", _vec3(light.color, f"{type(light).__name__} color"))
    if min(light.color) < 0 or not (math.isfinite(light.intensity) and light.intensity >= 0):
        raise ValueError(f"{type(light).__name__}: color and intensity must be >= 0")


@dataclass(frozen=True)
class PointLight:
    """An isotropic point light at ``position``; ``range`` (if set) bounds its reach;
    ``shadows``: it casts omnidirectional shadows (a distance cube map, rendered each
    frame, `vkrender.passes.shadows`)."""

    position: Vec3
    color: Vec3 = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    range: float | None = None
    shadows: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec3(self.position, "PointLight position"))
        _check_common(self)
        if self.range is not None and not self.range > 0:
            raise ValueError(f"PointLight range must be > 0 or None, got {self.range!r}")

    @property
    def radiance(self) -> np.ndarray:
        return np.asarray(self.color) * self.intensity


@dataclass(frozen=True)
class SpotLight:
    """A point light limited to a cone around ``direction`` (inner/outer half-angles, deg)."""

    position: Vec3
    direction: Vec3
    color: Vec3 = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    inner_deg: float = 20.0
    outer_deg: float = 30.0
    range: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec3(self.position, "SpotLight position"))
        object.__setattr__(self, "direction", _vec3(self.direction, "SpotLight direction"))
        _check_common(self)
        if np.linalg.norm(self.direction) == 0:
            raise ValueError("SpotLight direction must be non-zero")
        if not 0 <= self.inner_deg < self.outer_deg <= 90:
            raise ValueError(
                f"SpotLight needs 0 <= inner_deg < outer_deg <= 90, got "
                f"{self.inner_deg}, {self.outer_deg}"
            )
        if self.range is not None and not self.range > 0:
            raise ValueError(f"SpotLight range must be > 0 or None, got {self.range!r}")

    @property
    def radiance(self) -> np.ndarray:
        return np.asarray(self.color) * self.intensity


@dataclass(frozen=True)
class DirectionalLight:
    """A light infinitely far away, travelling along ``direction``; no falloff."""

    direction: Vec3
    color: Vec3 = (1.0, 1.0, 1.0)
    intensity: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "direction", _vec3(self.direction, "DirectionalLight direction"))
        _check_common(self)
        if np.linalg.norm(self.direction) == 0:
            raise ValueError("DirectionalLight direction must be non-zero")

    @property
    def radiance(self) -> np.ndarray:
        return np.asarray(self.color) * self.intensity


Light = PointLight | SpotLight | DirectionalLight
