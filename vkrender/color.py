"""sRGB transfer functions (IEC 61966-2-1), exact, in numpy (SPEC §1); the colorimetry
of `vkrender.colorimetry` (CIE observers, XYZ ↔ linear sRGB, xy) re-exported.

The same curves live in ``glsl/lib/color.glsl`` for the shaders; the hardware path is an
``_SRGB`` attachment or texture format.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

# Colorimetry (CIE observers, XYZ ↔ linear sRGB, chromaticity) lives in its own module.
from .colorimetry import (
    cmf_table,
    linear_srgb_to_xyz,
    wavelength_to_xyz,
    xy,
    xyz_to_linear_srgb,
)


def linear_to_srgb(c: ArrayLike) -> np.ndarray:
    """Encode: 12.92 c for c <= 0.0031308, else 1.055 c^(1/2.4) - 0.055."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(
        c <= 0.0031308, 12.92 * c, 1.055 * np.power(np.maximum(c, 0.0031308), 1.0 / 2.4) - 0.055
    )


def srgb_to_linear(c: ArrayLike) -> np.ndarray:
    """Decode, the exact inverse: c/12.92 for c <= 0.04045, else ((c+0.055)/1.055)^2.4."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(
        c <= 0.04045, c / 12.92, np.power((np.maximum(c, 0.04045) + 0.055) / 1.055, 2.4)
    )


def encode_srgb8(linear: ArrayLike) -> np.ndarray:
    """Linear [0,1] (clamped) → 8-bit sRGB codes, rounded to nearest."""
    s = linear_to_srgb(np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0))
    return np.floor(s * 255.0 + 0.5).astype(np.uint8)


def decode_srgb8(codes: ArrayLike) -> np.ndarray:
    """8-bit sRGB codes → linear floats."""
    return srgb_to_linear(np.asarray(codes, dtype=np.float64) / 255.0)


__all__ = [
    "cmf_table",
    "decode_srgb8",
    "encode_srgb8",
    "linear_srgb_to_xyz",
    "linear_to_srgb",
    "srgb_to_linear",
    "wavelength_to_xyz",
    "xy",
    "xyz_to_linear_srgb",
]
