"""Exact sRGB transfer functions (IEC 61966-2-1), float64 reference."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def linear_to_srgb(c: ArrayLike) -> NDArray[np.float64]:
    """sRGB encoding: 12.92 c for c <= 0.0031308, else 1.055 c^(1/2.4) - 0.055."""
    c = np.asarray(c, dtype=np.float64)
    high = 1.055 * np.power(np.maximum(c, 0.0031308), 1.0 / 2.4) - 0.055
    return np.where(c <= 0.0031308, 12.92 * c, high)


def srgb_to_linear(c: ArrayLike) -> NDArray[np.float64]:
    """sRGB decoding: c / 12.92 for c <= 0.04045, else ((c + 0.055) / 1.055)^2.4."""
    c = np.asarray(c, dtype=np.float64)
    high = np.power((np.maximum(c, 0.04045) + 0.055) / 1.055, 2.4)
    return np.where(c <= 0.04045, c / 12.92, high)


def encode_srgb8(linear: ArrayLike) -> NDArray[np.uint8]:
    """8-bit sRGB: floor(clip(linear_to_srgb(clip(c, 0, 1)), 0, 1) * 255 + 0.5); inputs must not be
    NaN."""
    encoded = np.clip(
        linear_to_srgb(np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)), 0.0, 1.0
    )
    return np.floor(encoded * 255.0 + 0.5).astype(np.uint8)


def tone_reinhard(x: ArrayLike) -> NDArray[np.float64]:
    """Reinhard et al. 2002, "Photographic Tone Reproduction for Digital Images", eq. 3:
    L_d = L / (1 + L), per channel here."""
    x = np.asarray(x, dtype=np.float64)
    return x / (1.0 + x)


def tone_aces(x: ArrayLike) -> NDArray[np.float64]:
    """Narkowicz 2015, "ACES Filmic Tone Mapping Curve": (x(ax + b)) / (x(cx + d) + e) with
    a = 2.51, b = 0.03, c = 2.43, d = 0.59, e = 0.14, saturated to [0, 1]."""
    x = np.asarray(x, dtype=np.float64)
    a, b, c, d, e = 2.51, 0.03, 2.43, 0.59, 0.14
    return np.clip((x * (a * x + b)) / (x * (c * x + d) + e), 0.0, 1.0)
