"""The [textures] and [materials] tables of a scene file (`vkrender.io.scene_file`): their
schema and how they become `Texture` and `Material` objects, each failure naming the key.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ..errors import SceneFileError
from ..options import Filter, MipmapMode, WrapMode
from ..scene.materials import DIELECTRIC_F0, TEXTURE_SLOTS, Material
from ..scene.texture import Sampler, Texture, TextureFileError
from .toml_schema import Vec3

TEXTURE_SOURCES = ("file", "checker", "hue_bands", "brick_normals")
MAX_PROCEDURAL = 4096
"""The largest procedural texture side (and cell, band, row or column count) a scene file
may ask for: a 4096² texture is made in under 400 MB; 16384² (the device limit) would
take gigabytes of host memory from an untrusted file before any check of the device."""


@dataclass
class CheckerTable:
    size: int = 256
    cells: int = 8
    a: Vec3 = (0.80, 0.78, 0.72)
    b: Vec3 = (0.10, 0.12, 0.16)


@dataclass
class HueBandsTable:
    size: int = 256
    bands: int = 6
    saturation: float = 0.6


@dataclass
class BrickNormalsTable:
    size: int = 256
    rows: int = 8
    columns: int = 4
    mortar: float = 0.1
    depth: float = 0.004


@dataclass
class TextureTable:
    file: str | None = None
    checker: CheckerTable | None = None
    hue_bands: HueBandsTable | None = None
    brick_normals: BrickNormalsTable | None = None
    srgb: bool | None = None
    mipmaps: bool = True


@dataclass
class SamplerTable:
    mag: Filter = "linear"
    min: Filter = "linear"
    mipmap: MipmapMode = "linear"
    wrap_u: WrapMode = "repeat"
    wrap_v: WrapMode | None = None  # as wrap_u
    anisotropy: float = 1.0
    lod_bias: float = 0.0


@dataclass
class MaterialTable:
    preset: str | None = None
    albedo: Vec3 | None = None
    f0: float | Vec3 | None = None
    shininess: float = 64.0
    model: str | None = None
    roughness: float = 0.5
    metallic: float = 0.0
    anisotropy: float = 0.0
    opacity: float = 1.0
    alpha_cutoff: float | None = None
    albedo_texture: str | None = None
    normal_texture: str | None = None
    roughness_metallic_texture: str | None = None
    emissive_texture: str | None = None
    occlusion_texture: str | None = None
    occlusion_strength: float = 1.0
    sampler: SamplerTable | None = None


class MaterialTables:
    """What the scene builder does with [textures] and [materials]; it provides ``fail``
    (the error naming the file) and ``file`` (a path relative to the file)."""

    def fail(self, problem: str) -> SceneFileError:
        raise NotImplementedError

    def file(self, relative: str, where: str) -> Path:
        raise NotImplementedError

    def texture(self, t: TextureTable, where: str) -> Texture:
        from ..scene import procedural

        given = [s for s in TEXTURE_SOURCES if getattr(t, s) is not None]
        if len(given) != 1:
            raise self.fail(
                f"{where}: expected exactly one of {', '.join(TEXTURE_SOURCES)}, got "
                f"{', '.join(given) or 'none'}"
            )
        source = given[0]
        table = getattr(t, source)
        for key in ("size", "cells", "bands", "rows", "columns"):
            value = getattr(table, key, None)
            if value is not None and not 1 <= value <= MAX_PROCEDURAL:
                raise self.fail(
                    f"{where}.{source}.{key}: expected an integer in 1..{MAX_PROCEDURAL}, "
                    f"got {value}"
                )
        # The procedural textures' real-valued parameters: a zero mortar divided by zero
        # (found by fuzzing), an enormous depth overflowed the normals to NaN.
        for key, low, high, open_low in (
            ("saturation", 0.0, 1.0, False),
            ("mortar", 0.0, 1.0, True),
            ("depth", 0.0, 1.0, False),
        ):
            value = getattr(table, key, None)
            if value is not None and not (
                low < value <= high if open_low else low <= value <= high
            ):
                bounds = f"({low}, {high}]" if open_low else f"[{low}, {high}]"
                raise self.fail(
                    f"{where}.{source}.{key}: expected a number in {bounds}, got {value}"
                )
        for key in ("a", "b"):
            value = getattr(table, key, None)
            if value is not None and not all(0.0 <= c <= 1.0 for c in value):
                raise self.fail(
                    f"{where}.{source}.{key}: expected a linear RGB colour in [0, 1], got "
                    f"{list(value)}"
                )
        srgb = t.srgb if t.srgb is not None else source != "brick_normals"
        name = where.split(".", 1)[1]
        file = None if t.file is None else self.file(t.file, f"{where}.file")
        try:
            if file is not None:
                return Texture.from_file(file, srgb=srgb, mipmaps=t.mipmaps)
            if t.checker is not None:
                c = t.checker
                pixels = procedural.checker(c.size, c.cells, c.a, c.b)
            elif t.hue_bands is not None:
                h = t.hue_bands
                pixels = procedural.hue_bands(h.size, h.bands, h.saturation)
            else:
                b = t.brick_normals
                assert b is not None
                heights = procedural.brick_heights(b.size, b.rows, b.columns, b.mortar)
                pixels = procedural.normal_map(heights, b.depth)
            return Texture.from_array(pixels, srgb=srgb, mipmaps=t.mipmaps, name=name)
        except (TextureFileError, ValueError) as exc:
            raise self.fail(f"{where}.{source}: {exc}") from None

    def material(self, m: MaterialTable, where: str, textures: dict[str, Texture]) -> Material:
        maps: dict[str, Any] = {}
        for slot in TEXTURE_SLOTS:
            ref = getattr(m, slot)
            if ref is not None:
                if ref not in textures:
                    known = ", ".join(textures) or "none defined"
                    raise self.fail(
                        f"{where}.{slot}: no texture {ref!r} in [textures] (known: {known})"
                    )
                maps[slot] = textures[ref]
        name = where.split(".", 1)[1]
        alpha: dict[str, Any] = {
            "opacity": m.opacity,
            "alpha_cutoff": m.alpha_cutoff,
            "occlusion_strength": m.occlusion_strength,
        }
        try:
            sampler = None
            if m.sampler is not None:
                s = m.sampler
                sampler = Sampler(
                    s.mag, s.min, s.mipmap, s.wrap_u, s.wrap_v or "",
                    anisotropy=s.anisotropy, lod_bias=s.lod_bias,
                )  # fmt: skip
            if m.preset is not None:
                base = Material.preset(
                    m.preset,
                    albedo=m.albedo,
                    shininess=m.shininess,
                    model=m.model or "blinn_phong_normalized",
                    roughness=m.roughness,
                )
                return _replace(base, sampler=sampler, **alpha, **maps)
            if m.model == "metallic_roughness" and m.f0 is None:
                base = Material.metallic_roughness(
                    m.albedo or (0.8, 0.8, 0.8), m.metallic, m.roughness, name
                )
                return _replace(base, sampler=sampler, **alpha, **maps)
            return Material(
                albedo=m.albedo or (0.8, 0.8, 0.8),
                f0=DIELECTRIC_F0 if m.f0 is None else m.f0,
                shininess=m.shininess,
                name=name,
                model=m.model or "blinn_phong_normalized",
                roughness=m.roughness,
                metallic=m.metallic,
                anisotropy=m.anisotropy,
                sampler=sampler,
                **alpha,
                **maps,
            )
        except (ValueError, TypeError) as exc:
            raise self.fail(f"{where}: {exc}") from None


def _replace(material: Material, **changes: Any) -> Material:
    return replace(material, **{k: v for k, v in changes.items() if v is not None})
