"""Textures and samplers as data (SPEC §5): what an image holds and how it is filtered.

Pure numpy (and Pillow for files): a `Texture` is a host array, the device format it is
stored in and how its values are encoded; a `Sampler` is the filtering and wrapping state.
`vkrender.gpu_scene.textures` uploads them (the host layout converted on the GPU) and
`vkrender.textures.sample` probes them; every problem with a file is raised here, before any
GPU work.

Conventions, decided once:

* Rows are stored top row first, as image files store them and as Vulkan addresses them:
  texture coordinate ``(u, v)`` reads ``array[floor(v * height), floor(u * width)]``, so
  ``v = 0`` is the *top* row of the array / file. Meshes use OpenGL's convention (``v``
  grows upwards, `vkrender.scene.geometry`), so the passes flip ``v`` once (``1 - v``) where
  a mesh's coordinates meet a texture: an image file shows upright on a mesh.
  `vkrender.textures.sample` takes Vulkan coordinates as they are (no flip).
* Channels: 1 is grey (l, l, l, 1), 2 grey + alpha (l, l, l, a), 3 RGB (r, g, b, 1), 4 RGBA.
* Values: integer arrays are unsigned normalised (v / 255, v / 65535), float arrays as they
  are. ``srgb=True`` says the colour channels are sRGB-encoded (alpha never is).
* Device formats hold linear values, except ``rgba8_srgb``, which holds sRGB-encoded bytes
  that the sampler decodes. The upload converts between the two where they differ (decode
  on the GPU for an sRGB array into a linear format, encode for a linear one into
  ``rgba8_srgb``).
"""

from __future__ import annotations

import math
import os
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..options import FILTERS, MIPMAP_MODES, WRAP_MODES

DEVICE_FORMATS = ("rgba8", "rgba8_srgb", "rgba16", "rgba16f", "rgba32f")
HOST_DTYPES = (np.uint8, np.uint16, np.float16, np.float32)
# The device format a host dtype is stored in when none is named (sRGB bytes: rgba8_srgb).
_DEFAULT_FORMAT = {"uint8": "rgba8", "uint16": "rgba16", "float16": "rgba16f", "float32": "rgba32f"}


class TextureFileError(ValueError):
    """A texture file is missing, unreadable or of an unsupported kind; names file and reason."""


def mip_count(width: int, height: int) -> int:
    """Levels of a full mip chain: 1 + floor(log2(max(width, height)))."""
    return 1 + int(math.floor(math.log2(max(width, height))))


def mip_size(width: int, height: int, level: int) -> tuple[int, int]:
    """The size of mip ``level``: each axis halved and floored per level, at least 1 (Vulkan)."""
    return max(1, width >> level), max(1, height >> level)


@dataclass(frozen=True, eq=False)
class Texture:
    """An image to sample: ``pixels`` (H, W, C) of uint8/uint16/float16/float32, C = 1..4.

    ``format``: the device format (`DEVICE_FORMATS`); ``srgb``: the colour channels of
    ``pixels`` are sRGB-encoded; ``mipmaps``: generate a full mip chain on the GPU (or
    ``max_levels`` levels, at least 1, e.g. for an atlas). ``name`` appears in errors.
    """

    pixels: np.ndarray
    format: str = ""
    srgb: bool = False
    mipmaps: bool = True
    max_levels: int | None = None
    name: str = ""

    def __post_init__(self) -> None:
        what = f"texture {self.name!r}" if self.name else "texture"
        a = np.asarray(self.pixels)
        if a.ndim == 2:
            a = a[:, :, None]
        if a.ndim != 3 or not 1 <= a.shape[2] <= 4:
            raise ValueError(
                f"{what}: pixels must have shape (H, W) or (H, W, 1..4), got {a.shape}"
            )
        if a.shape[0] < 1 or a.shape[1] < 1 or max(a.shape[:2]) > 16384:
            raise ValueError(
                f"{what}: size must be 1..16384 texels a side, got {a.shape[1]}x{a.shape[0]}"
            )
        if a.dtype.name not in _DEFAULT_FORMAT:
            raise ValueError(
                f"{what}: pixels dtype {a.dtype} unsupported; use uint8, uint16, float16 or float32"
            )
        if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            raise ValueError(f"{what}: pixels hold a non-finite value")
        fmt = self.format or ("rgba8_srgb" if self.srgb and a.dtype == np.uint8 else "")
        fmt = fmt or _DEFAULT_FORMAT[a.dtype.name]
        if fmt not in DEVICE_FORMATS:
            raise ValueError(
                f"{what}: format {fmt!r} unknown; choose one of {', '.join(DEVICE_FORMATS)}"
            )
        if self.max_levels is not None and (
            int(self.max_levels) != self.max_levels or self.max_levels < 1
        ):
            raise ValueError(f"{what}: max_levels must be an integer >= 1, got {self.max_levels!r}")
        object.__setattr__(self, "pixels", np.ascontiguousarray(a))
        object.__setattr__(self, "format", fmt)

    @classmethod
    def from_array(
        cls,
        array: np.ndarray,
        format: str = "",
        srgb: bool = False,
        mipmaps: bool = True,
        name: str = "",
    ) -> Texture:
        """A texture of ``array`` (H, W[, C]); ``format`` defaults from the dtype
        (uint8 → rgba8, or rgba8_srgb with ``srgb``; uint16 → rgba16; float16 → rgba16f;
        float32 → rgba32f)."""
        return cls(np.asarray(array), format, srgb, mipmaps, name=name)

    @classmethod
    def from_file(
        cls, path: str | os.PathLike[str], srgb: bool = True, format: str = "", mipmaps: bool = True
    ) -> Texture:
        """A PNG (8 or 16 bit; grey, grey+alpha, RGB, RGBA, palette) or JPEG (8 bit) file.

        ``srgb``: the file's colours are sRGB-encoded (true of colour images; pass False
        for normal maps and other data). 8-bit colour goes to ``rgba8_srgb`` by default,
        16-bit to ``rgba16`` (decoded to linear on the GPU when ``srgb``). Raises
        `TextureFileError` naming the file and the reason, before any GPU work.
        """
        pixels = read_image(path)
        return cls(pixels, format, srgb, mipmaps, name=Path(path).name)

    @property
    def width(self) -> int:
        return int(self.pixels.shape[1])

    @property
    def height(self) -> int:
        return int(self.pixels.shape[0])

    @property
    def channels(self) -> int:
        return int(self.pixels.shape[2])

    @property
    def levels(self) -> int:
        """How many mip levels the device image has."""
        if not self.mipmaps:
            return 1
        full = mip_count(self.width, self.height)
        return full if self.max_levels is None else min(full, int(self.max_levels))


_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
# Pillow modes read through a conversion to one of L / RGB / RGBA (palettes, bilevel, CMYK).
_CONVERT = {"1": "L", "P": "RGB", "PA": "RGBA", "CMYK": "RGB", "YCbCr": "RGB", "LAB": "RGB"}


def read_image(path: str | os.PathLike[str]) -> np.ndarray:
    """Pixels of a PNG or JPEG file as (H, W, C) uint8 or uint16, top row first.

    Pillow reads every kind except 16-bit colour PNGs (it reduces them to 8 bits), which
    pypng reads. Errors name the file and the reason (`TextureFileError`).
    """
    from PIL import Image, UnidentifiedImageError

    file = Path(path)
    if not file.exists():
        raise TextureFileError(f"texture file {str(file)!r} not found")
    if not file.is_file():
        raise TextureFileError(f"texture file {str(file)!r} is not a regular file")
    try:
        with file.open("rb") as f:
            head = f.read(32)
    except OSError as exc:
        raise TextureFileError(
            f"texture file {str(file)!r} cannot be read: {exc.strerror}"
        ) from exc
    if head.startswith(_PNG_SIGNATURE) and len(head) >= 26:
        _check_side(file, *struct.unpack(">II", head[16:24]))  # IHDR, before decoding
        depth, color_type = struct.unpack(">BB", head[24:26])
        if depth == 16 and color_type in (2, 4, 6):
            return _read_png16(file)
    try:
        with Image.open(file) as im:
            if im.format not in ("PNG", "JPEG"):
                raise TextureFileError(
                    f"texture file {str(file)!r} is {im.format}, not PNG or JPEG"
                )
            _check_side(file, *im.size)  # the header's size, before decoding
            im.load()
            mode = im.mode
            if mode in ("I;16", "I;16B", "I;16L", "I"):
                a = np.asarray(im).astype(np.uint16)
            elif mode in _CONVERT:
                target = _CONVERT[mode]
                if mode == "P" and "transparency" in im.info:
                    target = "RGBA"
                a = np.asarray(im.convert(target))
            elif mode in ("L", "LA", "RGB", "RGBA"):
                a = np.asarray(im)
            else:
                raise TextureFileError(f"texture file {str(file)!r}: unsupported image mode {mode}")
    except TextureFileError:
        raise
    except Image.DecompressionBombError as exc:
        raise TextureFileError(f"texture file {str(file)!r}: {exc}") from None
    except UnidentifiedImageError:
        raise TextureFileError(
            f"texture file {str(file)!r} is not an image Pillow can read (PNG or JPEG expected)"
        ) from None
    except (OSError, SyntaxError, ValueError) as exc:
        raise TextureFileError(
            f"texture file {str(file)!r} is damaged or truncated: {exc}"
        ) from exc
    return a if a.ndim == 3 else a[:, :, None]


MAX_TEXTURE_SIDE = 16384  # pixels along an image file's side (lavapipe's image limit)


def _check_side(file: Path, width: int, height: int) -> None:
    """A TextureFileError for an image file whose header declares a side beyond
    `MAX_TEXTURE_SIDE`: refused before its pixels are decoded (a small file may declare
    100000² pixels)."""
    if not (0 < width <= MAX_TEXTURE_SIDE and 0 < height <= MAX_TEXTURE_SIDE):
        raise TextureFileError(
            f"texture file {str(file)!r} declares {width}x{height} pixels; vkrender reads "
            f"images up to {MAX_TEXTURE_SIDE} pixels a side"
        )


def _read_png16(file: Path) -> np.ndarray:
    import png

    try:
        width, height, rows, info = png.Reader(filename=str(file)).asDirect()
        a = np.vstack([np.asarray(r, dtype=np.uint16) for r in rows])
    except (png.Error, OSError, ValueError) as exc:
        raise TextureFileError(
            f"texture file {str(file)!r} is damaged or truncated: {exc}"
        ) from exc
    return a.reshape(height, width, info["planes"])


@dataclass(frozen=True)
class Sampler:
    """How a texture is read (Vulkan's VkSamplerCreateInfo, OpenGL's texture parameters).

    ``mag`` / ``min``: the filter within a level when magnified / minified; ``mipmap``:
    ``none`` (level 0 only), ``nearest`` or ``linear`` between levels; ``wrap_u`` /
    ``wrap_v`` per axis (`WRAP_MODES`; ``mirror_clamp_to_edge`` where the device has
    ``samplerMirrorClampToEdge``); ``border``: the RGBA colour of ``clamp_to_border``
    (a custom border colour where it is not one of Vulkan's three); ``anisotropy`` > 1
    needs ``samplerAnisotropy``; ``lod_bias`` is added to every level of detail.
    """

    mag: str = "linear"
    min: str = "linear"
    mipmap: str = "linear"
    wrap_u: str = "repeat"
    wrap_v: str = ""  # "": as wrap_u
    border: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    anisotropy: float = 1.0
    lod_bias: float = 0.0
    name: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for what, value, table in (
            ("mag", self.mag, FILTERS),
            ("min", self.min, FILTERS),
            ("mipmap", self.mipmap, MIPMAP_MODES),
            ("wrap_u", self.wrap_u, WRAP_MODES),
            ("wrap_v", self.wrap_v or self.wrap_u, WRAP_MODES),
        ):
            if value not in table:
                raise ValueError(
                    f"sampler {what} {value!r} unknown; choose one of {', '.join(table)}"
                )
        object.__setattr__(self, "wrap_v", self.wrap_v or self.wrap_u)
        border = np.asarray(self.border, dtype=np.float64)
        if border.shape != (4,) or not np.all(np.isfinite(border)):
            raise ValueError(f"sampler border must be a finite RGBA 4-tuple, got {self.border!r}")
        object.__setattr__(self, "border", tuple(float(c) for c in border))
        if not (math.isfinite(self.anisotropy) and self.anisotropy >= 1.0):
            raise ValueError(f"sampler anisotropy must be a number >= 1, got {self.anisotropy!r}")
        if not math.isfinite(self.lod_bias):
            raise ValueError(f"sampler lod_bias must be finite, got {self.lod_bias!r}")
