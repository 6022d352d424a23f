"""Water as the classic framebuffer technique (the lecture's render-to-texture use): a flat
square surface at y = ``height`` mixing a reflection and a refraction by the exact
dielectric Fresnel.

For a pixel of the surface at x, seen from the eye e along v = (e - x)/|e - x| with the
surface normal n = +y (cos θ = n·v):

* reflection L_r: the scene seen by the camera reflected about the plane y = height
  (clipped below it), at the same pixel;
* refraction L_t: the frame without the surface at the same pixel (what lies under the
  water along the straight ray: the depth buffer's point b), attenuated by Beer–Lambert
  over the path length d = |b - x| through the water and lit by in-scattering of a
  constant radiance S (``scattering``): L_bottom e^{-σ d} + S (1 - e^{-σ d}), σ =
  ``absorption`` per channel and per unit length; no surface behind (the background):
  d = ∞, L_t = S;
* the mix F L_r + (1 - F) L_t, F = the unpolarised Fresnel reflectance for η = ``ior``
  (glsl/lib/fresnel.glsl; water's F0 = ((η-1)/(η+1))² = 0.02) or Schlick's approximation
  with the same F0 (``fresnel="schlick"``).

The surface is flat (no waves yet) and seen from above; rays are not bent (the
displacement of the classic technique is a waves' effect).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .materials import Color, _rgb

MAX_SIZE = 1e6
"""Largest side of the water's square."""
FRESNEL = ("exact", "schlick")


def _number(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Water:
    """A square of water ``size`` wide centred on (``centre``, ``height``): its index of
    refraction ``ior`` (> 0; 1.33 for water), ``absorption`` σ (per unit length, linear
    RGB, each >= 0), ``scattering`` the in-scattered radiance (linear RGB, >= 0) and the
    ``fresnel`` of the mix, "exact" or "schlick"."""

    height: float = 0.0
    size: float = 10.0
    ior: float = 1.33
    absorption: Color = (0.45, 0.09, 0.06)
    scattering: Color = (0.0, 0.01, 0.015)
    centre: tuple[float, float] = (0.0, 0.0)
    fresnel: str = "exact"

    def __post_init__(self) -> None:
        ior = _number(self.ior, "Water ior")
        if ior <= 0.0:
            raise ValueError(f"Water ior must be > 0 (1.33 for water), got {ior!r}")
        size = _number(self.size, "Water size")
        if not 0.0 < size <= MAX_SIZE:
            raise ValueError(f"Water size must be in (0, {MAX_SIZE:g}], got {size!r}")
        height = _number(self.height, "Water height")
        if abs(height) > MAX_SIZE:
            raise ValueError(f"Water height must be within ±{MAX_SIZE:g}, got {height!r}")
        if self.fresnel not in FRESNEL:
            raise ValueError(f"Water fresnel must be one of {FRESNEL}, got {self.fresnel!r}")
        cx, cz = (_number(c, "Water centre") for c in self.centre)
        object.__setattr__(self, "absorption", _rgb(self.absorption, "Water absorption"))
        object.__setattr__(self, "scattering", _rgb(self.scattering, "Water scattering"))
        for name, value in (("ior", ior), ("size", size), ("height", height)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "centre", (cx, cz))

    @property
    def f0(self) -> float:
        """Normal-incidence reflectance ((η-1)/(η+1))²."""
        return ((self.ior - 1.0) / (self.ior + 1.0)) ** 2
