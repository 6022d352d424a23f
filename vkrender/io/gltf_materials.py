"""glTF materials, textures, samplers and images as vkrender `Material`s (metallic-roughness).

What each glTF field becomes is described in `vkrender.io.gltf`'s docstring. The renderer
reads one UV set per material with one texture transform, baked into the mesh's UVs: the
maps that agree with the base colour's (else the first map's) UV set and transform are
kept; a map that disagrees is dropped with a note, never the file.
"""

from __future__ import annotations

import io
import json
import math
import os
import tempfile
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import SceneFileError
from ..options import Filter, MipmapMode, WrapMode
from ..scene.geometry import Mesh
from ..scene.materials import Material
from ..scene.texture import Sampler, Texture, TextureFileError, read_image
from .gltf_accessors import MAX_DECODED_BYTES, GltfDocument

# glTF sampler enums (OpenGL's) → vkrender.Sampler fields.
MAG_FILTERS: dict[int, Filter] = {9728: "nearest", 9729: "linear"}
MIN_FILTERS: dict[int, tuple[Filter, MipmapMode]] = {
    9728: ("nearest", "none"),
    9729: ("linear", "none"),
    9984: ("nearest", "nearest"),
    9985: ("linear", "nearest"),
    9986: ("nearest", "linear"),
    9987: ("linear", "linear"),
}
WRAPS: dict[int, WrapMode] = {33071: "clamp_to_edge", 33648: "mirrored_repeat", 10497: "repeat"}
BLEND_MAP_OPACITY = 0.999
"""Opacity of a BLEND material whose alpha is all in its map (see `vkrender.io.gltf`)."""


@dataclass(frozen=True)
class MeshNeeds:
    """What a material asks of the meshes drawn with it: the UV set its maps read, the
    KHR_texture_transform baked into those UVs (None: none), whether it is double-sided,
    and its alpha mode (a BLEND material follows vertex-colour alpha)."""

    uv_set: int = 0
    uv_transform: dict[str, Any] | None = None
    two_sided: bool = False
    blend: bool = False


class MaterialReader:
    """The materials of one document, each made once."""

    def __init__(self, doc: GltfDocument) -> None:
        self.doc = doc
        self._images: dict[int, np.ndarray] = {}
        # Images being decoded (`prefetch`): the file or bytes and the decode's future.
        self._decoding: dict[int, tuple[Path | bytes, Future[np.ndarray]]] = {}
        self._prefetched = False
        self._materials: dict[int, tuple[Material, MeshNeeds]] = {}

    def material(self, index: int | None) -> tuple[Material, MeshNeeds]:
        """The material and what its meshes need (`MeshNeeds`)."""
        if not self._prefetched:  # the first material the load asks for: decode ahead
            self._prefetched = True
            self.prefetch()
        if index is None:
            default = Material.metallic_roughness((1.0, 1.0, 1.0), 1.0, 1.0, "glTF default")
            return default, MeshNeeds()
        if index not in self._materials:
            materials = self.doc.gltf.materials or []
            if not isinstance(index, int) or not 0 <= index < len(materials):
                raise self.doc.fail(f"material {index} does not exist ({len(materials)} materials)")
            self._materials[index] = self._make(index, materials[index])
        return self._materials[index]

    def _make(self, index: int, gm: Any) -> tuple[Material, MeshNeeds]:
        name = gm.name or f"material {index}"
        what = f"material {index} ({name!r})"
        pbr = gm.pbrMetallicRoughness
        factor = self._factors(pbr, what)
        metallic = 1.0 if pbr is None or pbr.metallicFactor is None else pbr.metallicFactor
        roughness = 1.0 if pbr is None or pbr.roughnessFactor is None else pbr.roughnessFactor
        mat = Material.metallic_roughness(
            _vec3(factor[:3]), float(metallic), float(roughness), name
        )
        infos, uv_set, uv_transform = self._agreeing_maps(gm, what)
        mode = gm.alphaMode or "OPAQUE"
        maps: dict[str, Any]
        maps, sampler, base_alpha, occlusion_strength = self._maps(gm, infos, factor, mode, what)
        if gm.emissiveTexture is None:
            emission = self._emission(gm)
            if np.any(emission > 0):
                maps["emissive_texture"] = Texture.from_array(
                    np.array([[[*emission, 1.0]]], dtype=np.float32), name=f"{name} emissive"
                )
        opacity, cutoff = self._alpha(gm, mode, factor, base_alpha, maps, what)
        if maps and sampler is None:
            sampler = Sampler()
        mat = replace(
            mat,
            opacity=opacity,
            alpha_cutoff=cutoff,
            occlusion_strength=occlusion_strength,
            sampler=sampler if maps else None,
            **maps,
        )
        return mat, MeshNeeds(uv_set, uv_transform, bool(gm.doubleSided), mode == "BLEND")

    def _factors(self, pbr: Any, what: str) -> list[float]:
        """baseColorFactor (checked) and the metallic / roughness factors' range checks."""
        factor = list(pbr.baseColorFactor) if pbr and pbr.baseColorFactor else [1.0, 1.0, 1.0, 1.0]
        if len(factor) != 4 or not all(0.0 <= float(c) <= 1.0 for c in factor):
            raise self.doc.fail(
                f"{what}: baseColorFactor must be 4 numbers in [0, 1], got {factor}"
            )
        for label in ("metallicFactor", "roughnessFactor"):
            v = None if pbr is None else getattr(pbr, label)
            if v is not None and not 0.0 <= float(v) <= 1.0:
                raise self.doc.fail(f"{what}: {label} must be in [0, 1], got {v}")
        return [float(c) for c in factor]

    def _agreeing_maps(
        self, gm: Any, what: str
    ) -> tuple[list[tuple[str, Any]], int, dict[str, Any] | None]:
        """The material's maps that share the first map's UV set and texture transform
        (the others dropped with a note), that UV set and that transform."""
        pbr = gm.pbrMetallicRoughness
        infos: list[tuple[str, Any]] = []
        for role, info in (
            ("base", pbr.baseColorTexture if pbr else None),
            ("mr", pbr.metallicRoughnessTexture if pbr else None),
            ("normal", gm.normalTexture),
            ("emissive", gm.emissiveTexture),
            ("occlusion", gm.occlusionTexture),
        ):
            if info is not None:
                infos.append((role, info))
        if not infos:
            return [], 0, None

        def uv_of(info: Any) -> tuple[int, str]:
            transform = (info.extensions or {}).get("KHR_texture_transform")
            uv_set = info.texCoord or 0
            if isinstance(transform, dict) and "texCoord" in transform:
                uv_set = int(transform["texCoord"])
            return uv_set, json.dumps(transform, sort_keys=True)

        chosen = uv_of(infos[0][1])
        kept = [(role, info) for role, info in infos if uv_of(info) == chosen]
        for role, info in infos:
            if uv_of(info) != chosen:
                self.doc.note(
                    f"{what}: its {ROLE_NAMES[role]} uses another UV set or texture transform "
                    f"than its {ROLE_NAMES[infos[0][0]]}; vkrender reads one per material, "
                    "so that map is not applied"
                )
        return kept, chosen[0], json.loads(chosen[1])

    def _maps(
        self, gm: Any, infos: list[tuple[str, Any]], factor: list[float], mode: str, what: str
    ) -> tuple[dict[str, Any], Sampler | None, bool, float]:
        """The material's texture maps by Material field, the sampler (the first map's),
        whether the base colour map has alpha below 1, and the occlusion strength."""
        name = gm.name or what
        sampler = None
        maps: dict[str, Any] = {}
        linear: dict[Any, Texture] = {}  # image → its linear Texture (metallicRoughness, AO)
        base_alpha = False
        occlusion_strength = 1.0
        textures = self.doc.gltf.textures or []
        for role, info in infos:
            tex_index = info.index
            if not isinstance(tex_index, int) or not 0 <= tex_index < len(textures):
                raise self.doc.fail(f"{what}: texture {tex_index} does not exist")
            gtex = textures[tex_index]
            if sampler is None:
                sampler = self.sampler(gtex.sampler)
            pixels = self.image(gtex.source, f"{what} texture {tex_index}")
            label = f"{name} {role}"
            if role == "base":
                full = 255 if pixels.dtype == np.uint8 else 65535
                base_alpha = pixels.shape[2] in (2, 4) and int(pixels[..., -1].min()) < full
                if mode == "MASK" and factor[3] < 1.0:
                    pixels = _alpha_scaled(pixels, factor[3])
                maps["albedo_texture"] = Texture.from_array(pixels, srgb=True, name=label)
            elif role in ("mr", "occlusion"):
                if gtex.source not in linear:
                    linear[gtex.source] = Texture.from_array(pixels, name=label)
                slot = "roughness_metallic_texture" if role == "mr" else "occlusion_texture"
                maps[slot] = linear[gtex.source]
                if role == "occlusion":
                    occlusion_strength = 1.0 if info.strength is None else float(info.strength)
                    if not 0.0 <= occlusion_strength <= 1.0:
                        raise self.doc.fail(
                            f"{what}: occlusionTexture strength must be in [0, 1], "
                            f"got {info.strength}"
                        )
            elif role == "normal":
                scale = 1.0 if info.scale is None else float(info.scale)
                maps["normal_texture"] = Texture.from_array(
                    _scaled_normals(pixels, scale), name=label
                )
            else:
                maps["emissive_texture"] = self._emissive(gm, pixels, label)
        return maps, sampler, base_alpha, occlusion_strength

    def _alpha(
        self,
        gm: Any,
        mode: str,
        factor: list[float],
        base_alpha: bool,
        maps: dict[str, Any],
        what: str,
    ) -> tuple[float, float | None]:
        """Opacity and alpha cutoff of the alpha mode (a MASK factor without a map becomes
        a 1×1 map, see `vkrender.io.gltf`)."""
        if mode == "OPAQUE":
            return 1.0, None
        if mode == "BLEND":
            opacity = factor[3]
            return (BLEND_MAP_OPACITY if opacity >= 1.0 and base_alpha else opacity), None
        if mode != "MASK":
            raise self.doc.fail(f"{what}: alphaMode {mode!r} is not OPAQUE, MASK or BLEND")
        cutoff = 0.5 if gm.alphaCutoff is None else gm.alphaCutoff
        if not isinstance(cutoff, (int, float)) or not 0.0 <= cutoff <= 1.0:
            raise self.doc.fail(f"{what}: alphaCutoff must be a number in [0, 1], got {cutoff}")
        if "albedo_texture" not in maps and factor[3] < cutoff:
            maps["albedo_texture"] = Texture.from_array(
                np.array([[[1.0, 1.0, 1.0, factor[3]]]], dtype=np.float32),
                name=f"{gm.name or what} alpha",
            )
        return 1.0, float(cutoff)

    def _emission(self, gm: Any) -> NDArray[np.float64]:
        e = np.asarray(gm.emissiveFactor or (0.0, 0.0, 0.0), dtype=np.float64)
        strength = ((gm.extensions or {}).get("KHR_materials_emissive_strength") or {}).get(
            "emissiveStrength", 1.0
        )
        e = e * float(strength)
        if e.shape != (3,) or not np.all(np.isfinite(e)) or np.any(e < 0):
            raise self.doc.fail(f"material {gm.name!r}: emissiveFactor must be 3 numbers >= 0")
        return e

    def _emissive(self, gm: Any, pixels: np.ndarray, label: str) -> Texture:
        """The emissive map, its factor multiplied in (in linear space) unless it is white."""
        from ..color import srgb_to_linear

        e = self._emission(gm)
        if np.array_equal(e, (1.0, 1.0, 1.0)):
            return Texture.from_array(pixels, srgb=True, name=label)
        rgba = _rgba(pixels)
        scale = 255.0 if rgba.dtype == np.uint8 else 65535.0
        linear = srgb_to_linear(rgba[..., :3].astype(np.float64) / scale) * e
        out = np.concatenate([linear, np.ones(linear.shape[:2] + (1,))], axis=2)
        return Texture.from_array(out.astype(np.float32), name=label)

    def sampler(self, index: int | None) -> Sampler:
        if index is None:
            return Sampler()
        samplers = self.doc.gltf.samplers or []
        if not isinstance(index, int) or not 0 <= index < len(samplers):
            raise self.doc.fail(f"sampler {index} does not exist ({len(samplers)} samplers)")
        s = samplers[index]
        try:
            mag: Filter = MAG_FILTERS[s.magFilter] if s.magFilter is not None else "linear"
            min_, mip = (
                MIN_FILTERS[s.minFilter] if s.minFilter is not None else ("linear", "linear")
            )
            wrap_u = WRAPS[s.wrapS if s.wrapS is not None else 10497]
            wrap_v = WRAPS[s.wrapT if s.wrapT is not None else 10497]
        except KeyError as exc:
            raise self.doc.fail(
                f"sampler {index}: unknown filter or wrap enum {exc.args[0]}"
            ) from None
        return Sampler(mag=mag, min=min_, mipmap=mip, wrap_u=wrap_u, wrap_v=wrap_v)

    def image(self, index: Any, what: str) -> np.ndarray:
        images = self.doc.gltf.images or []
        if not isinstance(index, int) or not 0 <= index < len(images):
            raise self.doc.fail(f"{what}: image {index} does not exist ({len(images)} images)")
        if index not in self._images:
            label = f"image {index}"
            early = self._decoding.pop(index, None)
            source, decoded = early if early is not None else (self._source(index), None)
            try:
                pixels = decoded.result() if decoded is not None else _decode(source)
            except TextureFileError as exc:
                if isinstance(source, Path):
                    raise self.doc.fail(f"{label}: {exc}") from None
                reason = str(exc).split(":", 1)[-1].strip() if ":" in str(exc) else str(exc)
                raise self.doc.fail(f"{label} (embedded): {reason}") from None
            self.doc.charge(pixels.nbytes, label)  # its side was checked before
            self._images[index] = pixels
        return self._images[index]

    def _source(self, index: int) -> Path | bytes:
        """Image ``index``'s file (checked by the policy) or its embedded bytes."""
        img, label = (self.doc.gltf.images or [])[index], f"image {index}"
        if img.uri is not None and not img.uri.startswith("data:"):
            return self.doc.uri_file(img.uri, label, image=True)
        if img.uri is not None:
            return self.doc.uri_bytes(img.uri, label)
        if img.bufferView is not None:
            return self.doc.view_bytes(img.bufferView, label)
        raise self.doc.fail(f"{label} has neither uri nor bufferView")

    def prefetch(self) -> None:
        """Decode every image the materials of the document's meshes read (called with the
        first `material` the load asks for) in threads, up to one a core: Pillow releases
        the GIL while it decodes PNG and JPEG, so the decodes share the cores. `image`
        takes the pixels. An image whose bytes cannot be had is left to `image`, which
        reports it then, so errors come in the same order as without."""
        try:
            listed = _material_images(self.doc.gltf)
        except (TypeError, AttributeError, ValueError):
            return  # a malformed material: the load reports it where it reads it
        wanted = [i for i in listed if i not in self._images]
        sources: dict[int, Path | bytes] = {}
        budget = MAX_DECODED_BYTES - self.doc.decoded  # no more decoded ahead than allowed
        for index in wanted:
            try:
                source = self._source(index)
            except SceneFileError:
                continue
            budget -= _decoded_size(source)
            if budget < 0:
                break
            sources[index] = source
        if len(sources) < 2:
            return
        with ThreadPoolExecutor(min(len(sources), os.cpu_count() or 1)) as pool:
            for index, source in sources.items():
                self._decoding[index] = (source, pool.submit(_decode, source))
            # Leaving the block waits for the decodes: the document's load needs them all.


def _decode(source: Path | bytes) -> np.ndarray:
    """An image file, or embedded image bytes, through the texture file reader (the same
    formats and checks); raises `TextureFileError`."""
    if isinstance(source, Path):
        return read_image(source)
    with tempfile.TemporaryDirectory() as tmp:
        file = Path(tmp) / "embedded"
        file.write_bytes(source)
        return read_image(file)


def _decoded_size(source: Path | bytes) -> int:
    """The bytes an image decodes to, from its header (a bound for 8-bit data read as 16
    bits); an image Pillow cannot open counts as nothing (its decode reports it)."""
    from PIL import Image

    try:
        with Image.open(source if isinstance(source, Path) else io.BytesIO(source)) as im:
            return im.width * im.height * 4 * 2
    except Exception:  # whatever it is, the decode says it
        return 0


def _material_images(gltf: Any) -> list[int]:
    """The images (by index) that the materials of the document's mesh primitives read."""
    materials, textures = gltf.materials or [], gltf.textures or []
    used = sorted(
        {
            p.material
            for mesh in gltf.meshes or []
            for p in mesh.primitives or []
            if isinstance(p.material, int) and 0 <= p.material < len(materials)
        }
    )
    out: list[int] = []
    for index in used:
        gm = materials[index]
        pbr = gm.pbrMetallicRoughness
        infos = [pbr.baseColorTexture, pbr.metallicRoughnessTexture] if pbr else []
        for info in [*infos, gm.normalTexture, gm.emissiveTexture, gm.occlusionTexture]:
            tex = getattr(info, "index", None)
            if isinstance(tex, int) and 0 <= tex < len(textures):
                source = textures[tex].source
                if isinstance(source, int) and source not in out:
                    out.append(source)
    return out


ROLE_NAMES = {
    "base": "baseColorTexture",
    "mr": "metallicRoughnessTexture",
    "normal": "normalTexture",
    "emissive": "emissiveTexture",
    "occlusion": "occlusionTexture",
}


def _vec3(values: Any) -> tuple[float, float, float]:
    """Three floats (a TypeError / ValueError for anything else)."""
    x, y, z = (float(c) for c in values)
    return (x, y, z)


def _rgba(pixels: np.ndarray) -> np.ndarray:
    """(H, W, 4) of a 1-4 channel image, by the texture channel convention."""
    c = pixels.shape[2]
    full = np.iinfo(pixels.dtype).max
    if c == 4:
        return pixels
    if c == 3:
        return np.concatenate([pixels, np.full(pixels.shape[:2] + (1,), full, pixels.dtype)], 2)
    grey = np.repeat(pixels[..., :1], 3, axis=2)
    alpha = pixels[..., 1:2] if c == 2 else np.full(pixels.shape[:2] + (1,), full, pixels.dtype)
    return np.concatenate([grey, alpha], axis=2)


def _alpha_scaled(pixels: np.ndarray, factor: float) -> np.ndarray:
    """RGBA ``pixels`` with alpha × ``factor`` (rounded to the array's integer steps)."""
    rgba = _rgba(pixels).copy()
    rgba[..., 3] = np.round(rgba[..., 3].astype(np.float64) * factor).astype(rgba.dtype)
    return rgba


def _scaled_normals(pixels: np.ndarray, scale: float) -> np.ndarray:
    """A normal map with glTF's ``scale`` baked in: normalize((2c − 1) · (s, s, 1))."""
    if scale == 1.0:
        return pixels
    rgba = _rgba(pixels)
    full = float(np.iinfo(rgba.dtype).max)
    n = rgba[..., :3].astype(np.float64) / full * 2.0 - 1.0
    n[..., :2] *= scale
    n /= np.maximum(np.linalg.norm(n, axis=2, keepdims=True), 1e-12)
    out = np.round((n * 0.5 + 0.5) * full).astype(rgba.dtype)
    return np.concatenate([out, rgba[..., 3:]], axis=2)


def transformed_uvs(mesh: Mesh, spec: dict[str, Any]) -> Mesh:
    """``mesh`` with KHR_texture_transform applied to its UVs (in glTF's v-down space)."""
    ox, oy = (float(c) for c in spec.get("offset", (0.0, 0.0)))
    r = float(spec.get("rotation", 0.0))
    sx, sy = (float(c) for c in spec.get("scale", (1.0, 1.0)))
    m = (
        np.array([[1.0, 0.0, ox], [0.0, 1.0, oy], [0.0, 0.0, 1.0]])
        @ np.array([[math.cos(r), math.sin(r), 0.0], [-math.sin(r), math.cos(r), 0.0], [0, 0, 1]])
        @ np.diag([sx, sy, 1.0])
    )
    gltf_uv = np.stack([mesh.uvs[:, 0], 1.0 - mesh.uvs[:, 1], np.ones(mesh.vertex_count)], axis=1)
    out = gltf_uv.astype(np.float64) @ m.T
    uvs = np.stack([out[:, 0], 1.0 - out[:, 1]], axis=1)
    return replace(mesh, uvs=uvs)
