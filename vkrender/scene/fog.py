"""Air scattering over large distances (the lecture's "light and matter" slides): an
exponential height fog lit by the scene's directional light, single scattering.

The medium. Extinction is grey and falls off with height,

    σ_t(y) = density · exp(-height_falloff · (y - height)),

and scatters the fraction ``albedo`` (per channel) of what it extinguishes, σ_s = albedo σ_t,
with the Henyey–Greenstein phase function of anisotropy g,

    p(cos θ) = (1 - g²) / (4π (1 + g² - 2 g cos θ)^{3/2}),

θ the angle between the light's direction of travel and the scattered ray's (toward the eye).

Along a view ray x(t) = e + t v (|v| = 1) from the eye e to the surface at distance D:

* optical depth, in closed form (y(t) = e_y + t v_y, k = height_falloff):

      τ(D) = ∫₀^D σ_t(y(t)) dt = σ_t(e_y) · D · φ(k v_y D),   φ(x) = (1 - e^{-x}) / x, φ(0) = 1;

* transmittance T = exp(-τ(D)) (Beer–Lambert);
* in-scattering of the directional light (irradiance E = π L_i in the lecture's convention,
  assumed to reach every point of the fog unattenuated) and of the ambient level A
  (isotropic radiance):

      S = ∫₀^D σ_s(t) (p(cos θ) E + A) T(t) dt = albedo (p(cos θ) E + A) (1 - T),

  because σ_s = albedo σ_t and ∫₀^D σ_t(t) e^{-τ(t)} dt = 1 - e^{-τ(D)} exactly.

A surface of radiance L is seen as L T + S (glsl/lib/fog.glsl, in the forward pass and both
deferred lighting paths). The background (no surface) is not fogged. A scene without fog
compiles the code out (the FOG specialisation constant): its frames are unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .lights import DirectionalLight, Light
from .materials import Color, _rgb

MAX_DENSITY = 1e3
"""Largest extinction coefficient (per unit length) a fog may have at its reference height."""
MAX_FALLOFF = 1e3
"""Largest height falloff (per unit height)."""


def _finite(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{what} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{what} must be finite, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Fog:
    """Exponential height fog: extinction ``density`` (per unit length) at y = ``height``,
    falling off as exp(-``height_falloff`` · (y - height)); ``albedo`` (linear RGB, each in
    [0, 1]) the scattered fraction; ``anisotropy`` the Henyey–Greenstein g in (-1, 1)."""

    density: float = 0.05
    height_falloff: float = 0.0
    albedo: Color = (0.8, 0.85, 0.9)
    anisotropy: float = 0.0
    height: float = 0.0

    def __post_init__(self) -> None:
        density = _finite(self.density, "Fog density")
        if not 0.0 <= density <= MAX_DENSITY:
            raise ValueError(f"Fog density must be in [0, {MAX_DENSITY:g}], got {density!r}")
        falloff = _finite(self.height_falloff, "Fog height_falloff")
        if not 0.0 <= falloff <= MAX_FALLOFF:
            raise ValueError(f"Fog height_falloff must be in [0, {MAX_FALLOFF:g}], got {falloff!r}")
        albedo = _rgb(self.albedo, "Fog albedo")
        if max(albedo) > 1.0:
            raise ValueError(f"Fog albedo must be in [0, 1] per channel, got {self.albedo!r}")
        g = _finite(self.anisotropy, "Fog anisotropy")
        if not -1.0 < g < 1.0:
            raise ValueError(f"Fog anisotropy (Henyey-Greenstein g) must be in (-1, 1), got {g!r}")
        height = _finite(self.height, "Fog height")
        if abs(height) > 1e6:
            raise ValueError(f"Fog height must be within ±1e6, got {height!r}")
        for name, value in (
            ("density", density),
            ("height_falloff", falloff),
            ("albedo", albedo),
            ("anisotropy", g),
            ("height", height),
        ):
            object.__setattr__(self, name, value)


def sun_of(lights: list[Light]) -> DirectionalLight | None:
    """The directional light the fog scatters: the scene's first, or None."""
    return next((light for light in lights if isinstance(light, DirectionalLight)), None)


def fog_constants(fog: Fog | None, lights: list[Light]) -> dict[str, int | float]:
    """The specialisation constants of glsl/lib/fog.glsl for ``fog`` lit by ``lights``
    (empty without fog: the code is compiled out and frames stay as they were)."""
    if fog is None:
        return {}
    sun = sun_of(lights)
    direction = np.zeros(3) if sun is None else np.asarray(sun.direction, dtype=np.float64)
    if sun is not None:
        direction = direction / np.linalg.norm(direction)
    irradiance = np.zeros(3) if sun is None else math.pi * sun.radiance
    out: dict[str, int | float] = {
        "FOG": 1,
        "FOG_DENSITY": fog.density,
        "FOG_FALLOFF": fog.height_falloff,
        "FOG_HEIGHT": fog.height,
        "FOG_G": fog.anisotropy,
    }
    for k, axis in enumerate("RGB"):
        out[f"FOG_ALBEDO_{axis}"] = fog.albedo[k]
        out[f"FOG_SUN_E_{axis}"] = float(irradiance[k])
    for k, axis in enumerate("XYZ"):
        out[f"FOG_SUN_{axis}"] = float(direction[k])
    return out
