"""Materials: albedo k_d, Fresnel F0 and Blinn-Phong shininess, plus the lecture's F0 table.

All colours are linear RGB. ``F0_PRESETS`` is the lecture's table of reflectance at normal
incidence (SPEC §2); `Material.preset` makes a material from one entry.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

Color = tuple[float, float, float]

# The lecture's F0 table (linear). Dielectrics are grey; metals are coloured.
F0_PRESETS: dict[str, Color] = {
    "water": (0.02, 0.02, 0.02),
    "plastic": (0.03, 0.03, 0.03),
    "glass": (0.03, 0.03, 0.03),
    "plastic_high": (0.05, 0.05, 0.05),
    "glass_high": (0.08, 0.08, 0.08),
    "ruby": (0.08, 0.08, 0.08),
    "diamond": (0.17, 0.17, 0.17),
    "iron": (0.56, 0.57, 0.58),
    "copper": (0.95, 0.64, 0.54),
    "gold": (1.00, 0.71, 0.29),
    "aluminium": (0.91, 0.92, 0.92),
    "silver": (0.95, 0.93, 0.88),
}
METALS = frozenset({"iron", "copper", "gold", "aluminium", "silver"})


def _rgb(value: float | tuple[float, ...] | list[float] | np.ndarray, what: str) -> Color:
    arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (3,)) if np.ndim(value) == 0 \
        else np.asarray(value, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be a finite RGB triple, got {value!r}")
    if np.any(arr < 0):
        raise ValueError(f"{what} must be non-negative, got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class Material:
    """Surface parameters of the lecture's model (Lambert + normalised Blinn-Phong).

    ``albedo`` is k_d, ``f0`` the Fresnel reflectance at normal incidence (0.04 for
    insulators), ``shininess`` the Blinn-Phong exponent s.
    """

    albedo: Color = (0.8, 0.8, 0.8)
    f0: Color | float = 0.04
    shininess: float = 64.0
    name: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "albedo", _rgb(self.albedo, f"material {self.name!r} albedo"))
        object.__setattr__(self, "f0", _rgb(self.f0, f"material {self.name!r} f0"))
        if max(self.albedo) > 1.0:
            raise ValueError(f"material {self.name!r} albedo must be <= 1 (energy), "
                             f"got {self.albedo}")
        if max(self.f0) > 1.0:
            raise ValueError(f"material {self.name!r} f0 must be <= 1, got {self.f0}")
        if not (np.isfinite(self.shininess) and self.shininess >= 0):
            raise ValueError(f"material {self.name!r} shininess must be >= 0, "
                             f"got {self.shininess!r}")

    @classmethod
    def preset(cls, name: str, albedo: Color | None = None, shininess: float = 64.0
               ) -> "Material":
        """A material with F0 from the lecture's table; metals get a black diffuse albedo."""
        key = name.lower()
        if key not in F0_PRESETS:
            raise ValueError(f"unknown material preset {name!r}; known: "
                             f"{', '.join(F0_PRESETS)}")
        if albedo is None:
            albedo = (0.0, 0.0, 0.0) if key in METALS else (0.5, 0.5, 0.5)
        return cls(albedo=albedo, f0=F0_PRESETS[key], shininess=shininess, name=key)
