"""Colorimetry (the lecture's colour slides): the CIE standard observers' colour-matching
functions, CIE XYZ ↔ linear sRGB, chromaticity, and the gamut mapping the colour figures use.

The tables are the CIE's own 1 nm data, 360–830 nm, shipped in ``vkrender/cie/`` (their
header comments cite the source): the CIE 1931 2° standard observer and the CIE 1964 10°
supplementary observer. The sRGB matrices are those printed in IEC 61966-2-1 (four decimals,
D65 white), not inverses of each other computed here: a round trip differs by up to ~2e-4.
Sources of every number: ``docs/colour.md``.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

Observer = Literal["1931", "1964"]
OBSERVER_FILES: dict[str, str] = {"1931": "cie1931_2deg.csv", "1964": "cie1964_10deg.csv"}
TABLE_DIR = Path(__file__).resolve().parent / "cie"

# IEC 61966-2-1:1999, equations (F.7) and (F.8) as printed: CIE XYZ (Y of white = 1) ↔
# linear sRGB, D65 white (x, y) = (0.3127, 0.3290), primaries R (0.64, 0.33),
# G (0.30, 0.60), B (0.15, 0.06).
XYZ_TO_LINEAR_SRGB = np.array(
    [
        [3.2406, -1.5372, -0.4986],
        [-0.9689, 1.8758, 0.0415],
        [0.0557, -0.2040, 1.0570],
    ]
)
LINEAR_SRGB_TO_XYZ = np.array(
    [
        [0.4124, 0.3576, 0.1805],
        [0.2126, 0.7152, 0.0722],
        [0.0193, 0.1192, 0.9505],
    ]
)
SRGB_LUMINANCE = LINEAR_SRGB_TO_XYZ[1]  # Y of linear sRGB; sums to 1 (white has Y = 1)
D65_XY = (0.3127, 0.3290)
SRGB_PRIMARIES_XY = {"R": (0.64, 0.33), "G": (0.30, 0.60), "B": (0.15, 0.06)}


def _observer(observer: str) -> str:
    if observer not in OBSERVER_FILES:
        raise ValueError(
            f"observer {observer!r}: choose '1931' (CIE 1931 2°) or '1964' (CIE 1964 10°)"
        )
    return observer


@cache
def _table(observer: str) -> tuple[np.ndarray, np.ndarray]:
    data = _read(observer)
    wavelengths, cmf = data[:, 0].copy(), data[:, 1:].copy()
    wavelengths.setflags(write=False)
    cmf.setflags(write=False)
    return wavelengths, cmf


def _read(observer: str) -> np.ndarray:
    """The observer's CSV as an (N, 4) array: nm, x̄, ȳ, z̄ (comment lines and header skipped)."""
    path = TABLE_DIR / OBSERVER_FILES[observer]
    lines = [s for s in path.read_text(encoding="ascii").splitlines() if s and s[0] != "#"]
    if lines[0] != "wavelength_nm,x_bar,y_bar,z_bar":
        raise ValueError(f"{path}: unexpected header {lines[0]!r}")
    return np.array([[float(v) for v in s.split(",")] for s in lines[1:]], dtype=np.float64)


def cmf_table(observer: Observer = "1931") -> tuple[np.ndarray, np.ndarray]:
    """The table as published: wavelengths (N,) in nm (360..830, 1 nm) and x̄ȳz̄ (N, 3).
    Read-only arrays."""
    return _table(_observer(observer))


def wavelength_to_xyz(nm: ArrayLike, observer: Observer = "1931") -> np.ndarray:
    """CIE XYZ of unit radiant power at wavelength ``nm`` (any shape; result shape + (3,)):
    the table's row at an integer nm, linear interpolation between rows. ValueError outside
    the table's 360–830 nm or for non-finite input."""
    wavelengths, cmf = cmf_table(observer)
    lam = np.asarray(nm, dtype=np.float64)
    if not np.isfinite(lam).all():
        raise ValueError("wavelength_to_xyz: wavelengths must be finite")
    lo, hi = wavelengths[0], wavelengths[-1]
    if lam.size and (lam.min() < lo or lam.max() > hi):
        raise ValueError(
            f"wavelength_to_xyz: wavelengths must lie in the table's {lo:g}..{hi:g} nm, "
            f"got {lam.min():g}..{lam.max():g}"
        )
    flat = lam.reshape(-1)
    out = np.stack([np.interp(flat, wavelengths, cmf[:, k]) for k in range(3)], axis=-1)
    return out.reshape(lam.shape + (3,))


def _last3(values: ArrayLike, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name}: expected an array of shape (..., 3), got {arr.shape}")
    return arr


def xyz_to_linear_srgb(xyz: ArrayLike) -> np.ndarray:
    """CIE XYZ (..., 3) → linear sRGB (..., 3), IEC 61966-2-1 matrix; not clipped."""
    return _last3(xyz, "xyz_to_linear_srgb") @ XYZ_TO_LINEAR_SRGB.T


def linear_srgb_to_xyz(rgb: ArrayLike) -> np.ndarray:
    """Linear sRGB (..., 3) → CIE XYZ (..., 3), IEC 61966-2-1 matrix."""
    return _last3(rgb, "linear_srgb_to_xyz") @ LINEAR_SRGB_TO_XYZ.T


def xy(xyz: ArrayLike) -> np.ndarray:
    """Chromaticity (x, y) = (X, Y) / (X + Y + Z): (..., 3) → (..., 2); NaN where the
    sum is 0 (black has no chromaticity)."""
    arr = _last3(xyz, "xy")
    total = arr.sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total != 0.0, arr[..., :2] / np.where(total != 0.0, total, 1.0), np.nan)


def xy_to_xyz(chromaticity: ArrayLike, luminance: ArrayLike = 1.0) -> np.ndarray:
    """(x, y) (..., 2) at luminance Y → XYZ (..., 3): (xY/y, Y, (1 − x − y)Y/y)."""
    c = np.asarray(chromaticity, dtype=np.float64)
    if c.ndim == 0 or c.shape[-1] != 2 or np.any(c[..., 1] <= 0):
        raise ValueError(f"xy_to_xyz: expected (..., 2) chromaticities with y > 0, got {c.shape}")
    x, y = c[..., 0], c[..., 1]
    big_y = np.broadcast_to(np.asarray(luminance, dtype=np.float64), x.shape)
    return np.stack([x * big_y / y, big_y, (1.0 - x - y) * big_y / y], axis=-1)


def desaturate_to_gamut(rgb: ArrayLike) -> np.ndarray:
    """The colour figures' gamut mapping: move a linear sRGB colour straight toward the
    grey of its own luminance Y (D65 white, the same Y) until no channel is negative:
    c' = Y + t (c − Y), t = min(1, min over c_i < 0 of Y / (Y − c_i)). An additive mixture,
    so its chromaticity moves along the line to D65 (dominant wavelength kept) at constant
    luminance; in-gamut colours are unchanged; Y <= 0 gives black. Channels may exceed 1:
    the figures normalise afterwards."""
    c = _last3(rgb, "desaturate_to_gamut")
    big_y = (c @ SRGB_LUMINANCE)[..., None]
    low = np.minimum(c.min(axis=-1, keepdims=True), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(low < 0.0, big_y / (big_y - low), 1.0)
    mapped = big_y + np.clip(t, 0.0, 1.0) * (c - big_y)
    return np.where(big_y > 0.0, np.maximum(mapped, 0.0), 0.0)


def spectral_locus_xy(
    first_nm: float = 380.0, last_nm: float = 700.0, observer: Observer = "1931"
) -> tuple[np.ndarray, np.ndarray]:
    """Wavelengths (1 nm steps from the table) and their chromaticities (N, 2)."""
    wavelengths, cmf = cmf_table(observer)
    keep = (wavelengths >= first_nm) & (wavelengths <= last_nm)
    return wavelengths[keep].copy(), xy(cmf[keep])


def cie_lightness(luminance: ArrayLike) -> np.ndarray:
    """CIE 1976 L* of relative luminance Y/Y_n (CIE 015): 116 f(Y) − 16, f = cube root
    above (6/29)³, else the linear segment (29/3)³ Y / 116 + 16/116."""
    y = np.asarray(luminance, dtype=np.float64)
    eps = (6.0 / 29.0) ** 3
    return np.where(y > eps, 116.0 * np.cbrt(np.maximum(y, eps)) - 16.0, (29.0 / 3.0) ** 3 * y)
