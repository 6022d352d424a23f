"""Procedural textures (numpy): what the default and benchmark scenes are textured with, so
neither needs image files. Colour maps come back as sRGB-encoded uint8 RGB (upload with
``srgb=True``), normal maps as linear uint8 RGB (2 c - 1, OpenGL's +Y-up convention)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..color import encode_srgb8
from .materials import Color


def checker(
    size: int = 256,
    cells: int = 8,
    a: Color = (0.80, 0.78, 0.72),
    b: Color = (0.10, 0.12, 0.16),
) -> NDArray[np.uint8]:
    """A ``size``² checkerboard of ``cells``² squares in linear colours ``a`` and ``b``; the
    top-left square (row 0, column 0 of the array) is ``a``."""
    y, x = np.indices((size, size)) * cells // size
    pick = ((x + y) % 2 == 0)[..., None]
    return encode_srgb8(np.where(pick, np.asarray(a), np.asarray(b)))


def hue_bands(size: int = 256, bands: int = 6, saturation: float = 0.6) -> NDArray[np.uint8]:
    """Vertical bands of hues across u (a sphere's longitude), darker towards the top and
    bottom rows, so the orientation of a mapped image is visible."""
    u = (np.arange(size) + 0.5) / size
    v = (np.arange(size) + 0.5) / size
    h = np.floor(u * bands) / bands
    k = (5.0 + h * 6.0) % 6.0, (3.0 + h * 6.0) % 6.0, (1.0 + h * 6.0) % 6.0
    rgb = np.stack([1.0 - saturation * np.clip(np.minimum(c, 4.0 - c), 0, 1) for c in k], -1)
    shade = 0.35 + 0.65 * np.sin(np.pi * v)[:, None, None]
    return encode_srgb8(rgb[None, :, :] * shade * 0.85)


def brick_heights(
    size: int = 256, rows: int = 8, columns: int = 4, mortar: float = 0.1
) -> NDArray[np.float64]:
    """A brick wall's height field in [0, 1]: bricks 1, mortar joints 0, with bevels as wide
    as the joints (``mortar``, in brick heights); every other row offset by half a brick."""
    y, x = (np.indices((size, size)) + 0.5) / size
    ry = y * rows
    row = np.floor(ry)
    rx = x * columns + 0.5 * (row % 2)
    fy, fx = ry - row, rx - np.floor(rx)
    # Distance to the nearest joint, in uv units.
    edge = np.minimum(np.minimum(fy, 1.0 - fy) / rows, np.minimum(fx, 1.0 - fx) / columns)
    return np.clip(edge * rows / mortar - 0.5, 0.0, 1.0)


def normal_map(heights: NDArray[np.float64], depth: float = 0.004) -> NDArray[np.uint8]:
    """A tangent-space normal map of a height field (rows top first, +v up) of relief
    ``depth`` (in uv units per unit of height): n ∝ (-depth ∂h/∂u,
    -depth ∂h/∂v, 1), central differences that wrap; stored as 8-bit (n + 1) / 2."""
    size_v, size_u = heights.shape
    dh_du = (np.roll(heights, -1, axis=1) - np.roll(heights, 1, axis=1)) * size_u / 2.0
    # Row index grows downwards, v upwards: ∂h/∂v = -∂h/∂row.
    dh_dv = -(np.roll(heights, -1, axis=0) - np.roll(heights, 1, axis=0)) * size_v / 2.0
    n = np.stack([-depth * dh_du, -depth * dh_dv, np.ones_like(heights)], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return np.round((n * 0.5 + 0.5) * 255.0).astype(np.uint8)
