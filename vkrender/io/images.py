"""Display images as files and sheets: RGBA8 conversion, PNG/JPEG, the cube-map cross."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image as PILImage
from PIL import ImageDraw, ImageFont

from ..color import encode_srgb8
from ..options import OutputFormat
from .files import image_type, write_atomic


def to_rgba8(image: np.ndarray) -> np.ndarray:
    """An image of any supported output layout as 8-bit RGBA, for PNG and viewing."""
    img = np.asarray(image)
    if img.ndim == 2:
        img = img[:, :, None]
    if img.dtype == np.uint8 and img.shape[2] == 4:
        return img
    if img.dtype == np.uint8:
        channels = [img[:, :, min(i, img.shape[2] - 1)] for i in range(3)]
        return np.dstack(channels + [np.full(img.shape[:2], 255, np.uint8)])
    if img.dtype == np.uint16 and img.shape[2] == 4:
        return ((img.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)
    if img.dtype.kind == "f":
        rgb = np.clip(np.nan_to_num(img[:, :, :3].astype(np.float64)), 0, 1)
        out = np.dstack([rgb[:, :, min(i, rgb.shape[2] - 1)] for i in range(3)])
        return np.dstack([np.floor(out * 255 + 0.5).astype(np.uint8), _alpha8(img)])
    raise ValueError(f"cannot convert an image of dtype {img.dtype} and shape {img.shape} to RGBA8")


def display_rgba8(image: np.ndarray, output_format: OutputFormat) -> np.ndarray:
    """The display image of a render in ``output_format`` as 8-bit sRGB RGBA: rgb565 texels
    unpacked (R in bits 15-11, G 10-5, B 4-0, each scaled to 0..255 rounded), float formats
    (which hold the clamped linear radiance) encoded with the exact sRGB curve."""
    img = np.asarray(image)
    if output_format == "rgb565":
        texel = (img[:, :, 0] if img.ndim == 3 else img).astype(np.uint32)
        channels = [(texel >> 11) & 31, (texel >> 5) & 63, texel & 31]
        rgb = [(c * 255 + m // 2) // m for c, m in zip(channels, (31, 63, 31), strict=True)]
        return np.dstack([*(c.astype(np.uint8) for c in rgb), np.full(texel.shape, 255, np.uint8)])
    if img.dtype.kind == "f":
        return np.dstack(
            [encode_srgb8(np.nan_to_num(img[:, :, :3].astype(np.float64))), _alpha8(img)]
        )
    return to_rgba8(img)


def _alpha8(img: np.ndarray) -> np.ndarray:
    """The alpha of a float RGBA image in 8 bits (coverage, 0..1 rounded), or 255 for RGB."""
    if img.shape[2] < 4:
        return np.full(img.shape[:2], 255, np.uint8)
    a = np.clip(np.nan_to_num(img[:, :, 3].astype(np.float64)), 0, 1)
    return np.floor(a * 255 + 0.5).astype(np.uint8)


def save_image(rgba8: np.ndarray, path: str | Path) -> Path:
    """Write an 8-bit RGBA image as PNG, or JPEG without alpha (quality 95), by extension."""
    from PIL import Image as PILImage

    kind = image_type(path)
    image = PILImage.fromarray(to_rgba8(rgba8), "RGBA")
    if kind == "JPEG":
        image = image.convert("RGB")
        return write_atomic(path, lambda f: image.save(f, format=kind, quality=95))
    return write_atomic(path, lambda f: image.save(f, format=kind))


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write ``image`` (any output layout, see `to_rgba8`) as an 8-bit RGBA PNG."""
    from PIL import Image as PILImage

    rgba = PILImage.fromarray(to_rgba8(image), "RGBA")
    return write_atomic(path, lambda f: rgba.save(f, format="PNG"))


def label_font(size: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    """Pillow's default font at ``size`` pixels (its fixed bitmap font before Pillow 10.1)."""
    try:
        return ImageFont.load_default(size=size)
    except TypeError:
        return ImageFont.load_default()


# Where each face (FACES order: +X, −X, +Y, −Y, +Z, −Z) sits in the cross, (row, column):
# −X +Z +X −Z across the middle, +Y above and −Y below +Z, so every seam joins the edges
# that meet on the cube (in the face convention of vkrender.scene.cubemap).
CROSS_CELLS = ((1, 2), (1, 0), (0, 1), (2, 1), (1, 1), (1, 3))


def cube_cross(faces: np.ndarray, labels: bool = True) -> np.ndarray:
    """(3S, 4S, 4) RGBA8: the six (6, S, S, …) faces of a cube map unfolded into a cross,
    each labelled with its name unless ``labels`` is False; the rest transparent."""
    from ..scene.cubemap import FACES

    faces = np.asarray(faces)
    if faces.ndim < 3 or faces.shape[0] != 6 or faces.shape[1] != faces.shape[2]:
        raise ValueError(f"cube_cross needs (6, S, S[, C]) faces, got shape {faces.shape}")
    size = faces.shape[1]
    sheet = np.zeros((3 * size, 4 * size, 4), np.uint8)
    for face, (row, col) in zip(faces, CROSS_CELLS, strict=True):
        sheet[row * size : (row + 1) * size, col * size : (col + 1) * size] = to_rgba8(face)
    if not labels:
        return sheet
    img = PILImage.fromarray(sheet, "RGBA")
    draw = ImageDraw.Draw(img)
    font = label_font(max(10, size // 10))
    for name, (row, col) in zip(FACES, CROSS_CELLS, strict=True):
        draw.text((col * size + 4, row * size + 2), name, fill=(255, 255, 255, 255), font=font)
    return np.asarray(img)
