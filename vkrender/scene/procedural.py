"""Procedural textures (numpy): what the default and benchmark scenes are textured with, so
neither needs image files. Colour maps come back as sRGB-encoded uint8 RGB (upload with
``srgb=True``), normal maps as linear uint8 RGB (2 c - 1, OpenGL's +Y-up convention)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..color import encode_srgb8
from .materials import Color

_ROWS = 256
"""Rows computed at once where a texel needs float temporaries: a large texture's peak
memory is then its own bytes and a few of its row blocks, not several float copies."""


def checker(
    size: int = 256,
    cells: int = 8,
    a: Color = (0.80, 0.78, 0.72),
    b: Color = (0.10, 0.12, 0.16),
) -> NDArray[np.uint8]:
    """A ``size``² checkerboard of ``cells``² squares in linear colours ``a`` and ``b``; the
    top-left square (row 0, column 0 of the array) is ``a``."""
    parity = (np.arange(size) * cells // size % 2).astype(np.uint8)  # of each row's cell
    odd = parity[:, None] ^ parity[None, :]
    # Two colours encoded once and looked up: one byte per texel channel, no float image.
    return encode_srgb8(np.stack([np.asarray(a), np.asarray(b)]))[odd]


def hue_bands(size: int = 256, bands: int = 6, saturation: float = 0.6) -> NDArray[np.uint8]:
    """Vertical bands of hues across u (a sphere's longitude), darker towards the top and
    bottom rows, so the orientation of a mapped image is visible."""
    u = (np.arange(size) + 0.5) / size
    v = (np.arange(size) + 0.5) / size
    h = np.floor(u * bands) / bands
    k = (5.0 + h * 6.0) % 6.0, (3.0 + h * 6.0) % 6.0, (1.0 + h * 6.0) % 6.0
    rgb = np.stack([1.0 - saturation * np.clip(np.minimum(c, 4.0 - c), 0, 1) for c in k], -1)
    shade = 0.35 + 0.65 * np.sin(np.pi * v)[:, None, None]
    out = np.empty((size, size, 3), np.uint8)
    for start in range(0, size, _ROWS):  # encoded a block of rows at a time
        out[start : start + _ROWS] = encode_srgb8(
            rgb[None, :, :] * shade[start : start + _ROWS] * 0.85
        )
    return out


def brick_heights(
    size: int = 256, rows: int = 8, columns: int = 4, mortar: float = 0.1
) -> NDArray[np.float64]:
    """A brick wall's height field in [0, 1]: bricks 1, mortar joints 0, with bevels as wide
    as the joints (``mortar``, in brick heights); every other row offset by half a brick."""
    centres = (np.arange(size) + 0.5) / size
    heights = np.empty((size, size))
    for start in range(0, size, _ROWS):  # a block of rows at a time
        ry = centres[start : start + _ROWS, None] * rows
        row = np.floor(ry)
        rx = centres[None, :] * columns + 0.5 * (row % 2)
        fy, fx = ry - row, rx - np.floor(rx)
        # Distance to the nearest joint, in uv units.
        edge = np.minimum(np.minimum(fy, 1.0 - fy) / rows, np.minimum(fx, 1.0 - fx) / columns)
        heights[start : start + _ROWS] = np.clip(edge * rows / mortar - 0.5, 0.0, 1.0)
    return heights


def normal_map(heights: NDArray[np.float64], depth: float = 0.004) -> NDArray[np.uint8]:
    """A tangent-space normal map of a height field (rows top first, +v up) of relief
    ``depth`` (in uv units per unit of height): n ∝ (-depth ∂h/∂u,
    -depth ∂h/∂v, 1), central differences that wrap; stored as 8-bit (n + 1) / 2."""
    size_v, size_u = heights.shape
    out = np.empty((size_v, size_u, 3), np.uint8)
    for start in range(0, size_v, _ROWS):  # a block of rows at a time
        index = np.arange(start, min(start + _ROWS, size_v))
        h = heights[index]
        dh_du = (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1)) * size_u / 2.0
        # Row index grows downwards, v upwards: ∂h/∂v = -∂h/∂row.
        below, above = heights[(index + 1) % size_v], heights[(index - 1) % size_v]
        dh_dv = -(below - above) * size_v / 2.0
        n = np.stack([-depth * dh_du, -depth * dh_dv, np.ones_like(h)], -1)
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        out[index] = np.round((n * 0.5 + 0.5) * 255.0)
    return out
