"""Materials: the BRDF model a surface uses and its parameters, plus the lecture's F0 table.

All colours are linear RGB. ``F0_PRESETS`` is the lecture's table of reflectance at normal
incidence (SPEC §2); `Material.preset` makes a material from one entry and
`Material.metallic_roughness` one in glTF's parametrisation. The model names are those of
`vkrender.brdf.evaluate`; their GPU ids are read from ``glsl/lib/material.glsl``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..glsl_constants import glsl_ids
from .texture import Sampler, Texture

Color = tuple[float, float, float]

# name → id of every BRDF model, as glsl/lib/material.glsl declares them (BRDF_*).
BRDF_MODELS: dict[str, int] = glsl_ids("lib/material.glsl", "BRDF_")
DEFAULT_MODEL = "blinn_phong_normalized"

# The lecture's F0 table (linear), checked entry by entry in tests/techniques/test_color.py.
# Dielectrics are grey; metals are coloured.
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
DIELECTRIC_F0 = 0.04
# A material's texture maps, in the order of their bindings (glsl/lib/material_maps.glsl).
TEXTURE_SLOTS = (
    "albedo_texture",
    "normal_texture",
    "roughness_metallic_texture",
    "emissive_texture",
    "occlusion_texture",
)

MAX_SHININESS = 1e6
"""Largest Blinn-Phong exponent: beyond it the lobe's normalisation (s+2)(s+4)/8π and the
power (n·h)^s leave what float32 evaluates alike on every shading path."""


MAX_EMISSION = 1e6
"""Largest emitted radiance per channel (the lights' MAX_RADIANCE)."""


def _rgb(value: float | tuple[float, ...] | list[float] | np.ndarray, what: str) -> Color:
    arr = (
        np.broadcast_to(np.asarray(value, dtype=np.float64), (3,))
        if np.ndim(value) == 0
        else np.asarray(value, dtype=np.float64)
    )
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be a finite RGB triple, got {value!r}")
    if np.any(arr < 0):
        raise ValueError(f"{what} must be non-negative, got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _in_range(value: float, lo: float, hi: float, what: str) -> float:
    if not (
        isinstance(value, (int, float, np.floating, np.integer))
        and math.isfinite(value)
        and lo <= value <= hi
    ):
        raise ValueError(f"{what} must be a number in [{lo}, {hi}], got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Material:
    """Surface parameters; ``model`` picks the BRDF (see docs/brdf.md for the formulas).

    ==========================  ==========================================================
    model                       fields it uses
    ==========================  ==========================================================
    ``blinn_phong_normalized``  albedo (k_d), f0, shininess — the lecture's model, default
    ``lambert``                 albedo
    ``phong``, ``blinn_phong``  albedo, f0 as the specular colour k_s, shininess
    ``cook_torrance``           albedo, f0, shininess (Blinn-Phong D exponent)
    ``ggx``                     albedo, f0, roughness (α = roughness²)
    ``ggx_anisotropic``         albedo, f0, roughness, anisotropy (α_t = α(1+a),
                                α_b = α(1−a)); tangent from the normal and world +Y
    ``metallic_roughness``      albedo as base colour, metallic, roughness (glTF)
    ==========================  ==========================================================

    ``f0`` is the Fresnel reflectance at normal incidence (0.04 for insulators).

    Texture maps (`vkrender.Texture`, read through ``sampler``, default `vkrender.Sampler()`:
    trilinear, repeat), as glTF defines them, each optional: ``albedo_texture`` multiplies
    ``albedo`` (sRGB colour, decoded); ``normal_texture`` a tangent-space normal map
    (linear, OpenGL's +Y-up convention, unpacked as 2 c - 1); ``roughness_metallic_texture``
    multiplies roughness by its G and metallic by its B channel; ``emissive_texture`` adds
    its colour to the outgoing radiance; ``occlusion_texture`` (linear) scales the indirect
    light only, the ambient term and the environment's (image-based) light, by
    1 + ``occlusion_strength`` (R − 1), R its red channel; direct lights are unaffected.
    ``emission``: the radiance L_e its front faces give off (linear RGB, each channel finite
    and in [0, MAX_EMISSION]); the path tracer (``technique="path"``) makes such surfaces
    area lights, the rasterising techniques do not show it (only ``emissive_texture``).
    ``opacity`` < 1 is a transparent material, blended over what is behind it in linear
    space. ``alpha_cutoff`` (glTF's alphaMode MASK): a fragment whose albedo-map alpha is
    below it is discarded (not drawn, and it casts no shadow); None (default) tests nothing,
    nor does a material without an albedo map (its alpha is 1). The two are glTF's
    exclusive alpha modes: a transparent material has no cutoff.

    Accepted ranges: albedo and f0 in [0, 1] per channel, shininess in [0, MAX_SHININESS]
    (1e6), roughness and metallic in [0, 1], anisotropy in [-1, 1], opacity,
    occlusion_strength and alpha_cutoff (None or a number) in [0, 1]; else ``ValueError``.
    """

    albedo: Color = (0.8, 0.8, 0.8)
    f0: Color | float = DIELECTRIC_F0
    shininess: float = 64.0
    name: str = field(default="", compare=False)
    model: str = DEFAULT_MODEL
    roughness: float = 0.5
    metallic: float = 0.0
    anisotropy: float = 0.0
    albedo_texture: Texture | None = None
    normal_texture: Texture | None = None
    roughness_metallic_texture: Texture | None = None
    emissive_texture: Texture | None = None
    sampler: Sampler | None = None
    opacity: float = 1.0
    occlusion_texture: Texture | None = None
    occlusion_strength: float = 1.0
    alpha_cutoff: float | None = None
    emission: Color = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        what = f"material {self.name!r}"
        for slot in TEXTURE_SLOTS:
            tex = getattr(self, slot)
            if tex is not None and not isinstance(tex, Texture):
                raise TypeError(
                    f"{what} {slot} must be a vkrender.Texture, got {type(tex).__name__}"
                )
        if self.sampler is not None and not isinstance(self.sampler, Sampler):
            raise TypeError(
                f"{what} sampler must be a vkrender.Sampler, got {type(self.sampler).__name__}"
            )
        object.__setattr__(self, "opacity", _in_range(self.opacity, 0.0, 1.0, f"{what} opacity"))
        object.__setattr__(
            self,
            "occlusion_strength",
            _in_range(self.occlusion_strength, 0.0, 1.0, f"{what} occlusion_strength"),
        )
        if self.alpha_cutoff is not None:
            cutoff = _in_range(self.alpha_cutoff, 0.0, 1.0, f"{what} alpha_cutoff")
            object.__setattr__(self, "alpha_cutoff", cutoff)
            if self.opacity < 1.0:
                raise ValueError(
                    f"{what} has alpha_cutoff {cutoff} and opacity {self.opacity}: a material "
                    "is either cut out (alpha_cutoff, glTF's MASK) or transparent (opacity < 1, "
                    "BLEND), not both"
                )
        emission = _rgb(self.emission, f"{what} emission")
        if max(emission) > MAX_EMISSION:
            raise ValueError(f"{what} emission {emission} exceeds {MAX_EMISSION:g} per channel")
        object.__setattr__(self, "emission", emission)
        albedo = _rgb(self.albedo, f"{what} albedo")
        f0 = _rgb(self.f0, f"{what} f0")
        object.__setattr__(self, "albedo", albedo)
        object.__setattr__(self, "f0", f0)
        if max(albedo) > 1.0:
            raise ValueError(f"{what} albedo must be <= 1 (energy), got {albedo}")
        if max(f0) > 1.0:
            raise ValueError(f"{what} f0 must be <= 1, got {f0}")
        object.__setattr__(
            self, "shininess", _in_range(self.shininess, 0.0, MAX_SHININESS, f"{what} shininess")
        )
        if self.model not in BRDF_MODELS:
            raise ValueError(
                f"{what} model must be one of {', '.join(BRDF_MODELS)}, got {self.model!r}"
            )
        object.__setattr__(
            self, "roughness", _in_range(self.roughness, 0.0, 1.0, f"{what} roughness")
        )
        object.__setattr__(self, "metallic", _in_range(self.metallic, 0.0, 1.0, f"{what} metallic"))
        object.__setattr__(
            self, "anisotropy", _in_range(self.anisotropy, -1.0, 1.0, f"{what} anisotropy")
        )

    @property
    def textures(self) -> tuple[Texture | None, ...]:
        """The maps in `TEXTURE_SLOTS` order (None where absent)."""
        return tuple(getattr(self, slot) for slot in TEXTURE_SLOTS)

    @property
    def textured(self) -> bool:
        return any(t is not None for t in self.textures)

    @property
    def cuts_out(self) -> bool:
        """Whether the alpha test can discard: a cutoff above 0 and an albedo map."""
        return bool(self.alpha_cutoff) and self.albedo_texture is not None

    @property
    def emissive(self) -> bool:
        """Whether the material gives off light (``emission`` not black)."""
        return max(self.emission) > 0.0

    @property
    def model_id(self) -> int:
        """The GPU id of ``model`` (``BRDF_*`` in glsl/lib/material.glsl)."""
        return BRDF_MODELS[self.model]

    @classmethod
    def preset(
        cls,
        name: str,
        albedo: Color | None = None,
        shininess: float = 64.0,
        model: str = DEFAULT_MODEL,
        roughness: float = 0.5,
    ) -> Material:
        """A material with F0 from the lecture's table; metals get a black diffuse albedo."""
        key = name.lower()
        if key not in F0_PRESETS:
            raise ValueError(f"unknown material preset {name!r}; known: {', '.join(F0_PRESETS)}")
        if albedo is None:
            albedo = (0.0, 0.0, 0.0) if key in METALS else (0.5, 0.5, 0.5)
        return cls(
            albedo=albedo,
            f0=F0_PRESETS[key],
            shininess=shininess,
            name=key,
            model=model,
            roughness=roughness,
        )

    @classmethod
    def metallic_roughness(
        cls, base_color: Color, metallic: float, roughness: float, name: str = ""
    ) -> Material:
        """glTF's parametrisation: k_d = base·(1−metallic), F0 = mix(0.04, base, metallic).

        ``f0`` is filled in for information; the shader derives both from base and metallic.
        """
        base = _rgb(base_color, f"material {name!r} base_color")
        m = _in_range(metallic, 0.0, 1.0, f"material {name!r} metallic")
        r, g, b = (DIELECTRIC_F0 + (c - DIELECTRIC_F0) * m for c in base)
        return cls(
            albedo=base,
            f0=(r, g, b),
            name=name,
            model="metallic_roughness",
            roughness=roughness,
            metallic=m,
        )
