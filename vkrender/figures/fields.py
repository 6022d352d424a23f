"""The colour figures' layouts and fields in numpy: where each part of a slide sits, and
every pixel's colour computed in float64 from the formulas (`vkrender.colorimetry`), apart
from the shaders, so the GPU kernels (`vkrender.figures.kernels`) can be compared with it.
Gamut mapping and sources: ``docs/colour.md``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from .. import colorimetry as cm
from ..color import decode_srgb8, encode_srgb8, srgb_to_linear

FigureName = Literal["spectrum", "chromaticity", "response"]
FIGURES: tuple[str, ...] = get_args(FigureName)
DEFAULT_SIZES: dict[str, tuple[int, int]] = {
    "spectrum": (1200, 520),
    "chromaticity": (800, 820),
    "response": (1000, 760),
}
MIN_SIZE = (200, 200)
MAX_SIZE = 8192
BACKGROUND_SRGB8 = (26, 26, 30)
PLOT_SRGB8 = (44, 44, 50)
LIGHTNESS_SRGB8 = (255, 170, 40)
SRGB_CURVE_SRGB8 = (90, 200, 255)
SPECTRUM_NM = (380.0, 780.0)
LOCUS_NM = (380.0, 700.0)  # beyond 700 nm the 1931 locus stays within 2e-7 of its 700 nm point
LOCUS_MERGE = 5e-4  # locus vertices closer than this (in xy) to the previous one are merged
LOCUS_WINDOW = 8  # the kernel measures the distance to the edges this many either side
XY_RANGE = (0.8, 0.9)  # the diagram shows x in [0, 0.8], y in [0, 0.9]
STEPS = 16


def _linear(srgb8: tuple[int, int, int]) -> np.ndarray:
    return decode_srgb8(np.array(srgb8, dtype=np.float64))


@dataclass(frozen=True)
class SpectrumLayout:
    """Pixel rows and columns of the spectrum slide: the EM context band, the strip (equal
    power rows above, full-brightness rows below) and its wavelength axis."""

    width: int
    height: int
    left: int
    right: int
    em_top: int
    em_bottom: int
    top: int
    middle: int
    bottom: int

    @classmethod
    def of(cls, width: int, height: int) -> SpectrumLayout:
        left, right = round(0.11 * width), width - round(0.04 * width)
        rows = [round(f * height) for f in (0.12, 0.30, 0.47, 0.65, 0.83)]
        return cls(width, height, left, right, *rows)

    def column_nm(self) -> np.ndarray:
        """Wavelength at each strip column's centre."""
        u = (np.arange(self.left, self.right) - self.left + 0.5) / (self.right - self.left)
        return SPECTRUM_NM[0] + u * (SPECTRUM_NM[1] - SPECTRUM_NM[0])


@dataclass(frozen=True)
class ChromaticityLayout:
    """The xy ↔ pixel mapping of the diagram: pixel (i, j) covers x in x0 + [i, i+1) step,
    y in y_top − [j, j+1) step (square pixels, x in [0, 0.8] and y in [0, 0.9] visible)."""

    width: int
    height: int
    x0: float
    y_top: float
    step: float

    @classmethod
    def of(cls, width: int, height: int) -> ChromaticityLayout:
        ml, mr, mt, mb = 0.10 * width, 0.03 * width, 0.05 * height, 0.09 * height
        aw, ah = width - ml - mr, height - mt - mb
        step = max(XY_RANGE[0] / aw, XY_RANGE[1] / ah)
        left = ml + (aw - XY_RANGE[0] / step) / 2.0
        top = mt + (ah - XY_RANGE[1] / step) / 2.0
        return cls(width, height, -left * step, XY_RANGE[1] + top * step, step)

    def to_pixel(self, chromaticity: np.ndarray) -> np.ndarray:
        """xy (..., 2) → continuous image coordinates (..., 2): column, row; pixel (i, j)
        spans [i, i+1) × [j, j+1), its centre at (i + 0.5, j + 0.5)."""
        c = np.asarray(chromaticity, dtype=np.float64)
        return np.stack(
            [(c[..., 0] - self.x0) / self.step, (self.y_top - c[..., 1]) / self.step], -1
        )

    def pixel_xy(self) -> np.ndarray:
        """(H, W, 2): the chromaticity of every pixel centre."""
        i = np.arange(self.width) + 0.5
        j = np.arange(self.height) + 0.5
        x = np.broadcast_to(self.x0 + i * self.step, (self.height, self.width))
        y = np.broadcast_to((self.y_top - j * self.step)[:, None], (self.height, self.width))
        return np.stack([x, y], axis=-1)


@dataclass(frozen=True)
class ResponseLayout:
    """Rows and columns of the response slide: the two ramps and the plot."""

    width: int
    height: int
    left: int
    right: int
    linear_top: int
    linear_bottom: int
    srgb_top: int
    srgb_bottom: int
    plot_left: int
    plot_right: int
    plot_top: int
    plot_bottom: int
    half_width: float

    @classmethod
    def of(cls, width: int, height: int) -> ResponseLayout:
        left, right = round(0.16 * width), width - round(0.03 * width)
        lt, lb, st, sb = (round(f * height) for f in (0.08, 0.20, 0.27, 0.39))
        plot_top, plot_bottom = round(0.47 * height), round(0.92 * height)
        side = min(plot_bottom - plot_top, round(0.55 * width))
        plot_left = left + round(0.04 * width)
        return cls(
            width,
            height,
            left,
            right,
            lt,
            lb,
            st,
            sb,
            plot_left,
            plot_left + side,
            plot_top,
            plot_top + side,
            max(1.0, min(width, height) / 400.0),
        )


def layout(
    name: str, width: int, height: int
) -> SpectrumLayout | ChromaticityLayout | ResponseLayout:
    """The figure's layout at ``width`` × ``height`` (checked)."""
    check(name, width, height)
    if name == "spectrum":
        return SpectrumLayout.of(int(width), int(height))
    if name == "chromaticity":
        return ChromaticityLayout.of(int(width), int(height))
    return ResponseLayout.of(int(width), int(height))


def check(name: str, width: object, height: object) -> None:
    """ValueError naming the bad figure name or size, before any GPU work."""
    if name not in FIGURES:
        raise ValueError(f"figure name {name!r}: choose one of {', '.join(FIGURES)}")
    for what, value, low in (("width", width, MIN_SIZE[0]), ("height", height, MIN_SIZE[1])):
        if not isinstance(value, (int, np.integer)) or isinstance(value, bool):
            raise ValueError(f"figure {name}: {what} must be an integer, got {value!r}")
        if not low <= int(value) <= MAX_SIZE:
            raise ValueError(f"figure {name}: {what} must lie in {low}..{MAX_SIZE}, got {value}")


def spectrum_power_scale() -> float:
    """1 / the brightest channel of the desaturated spectrum over 380–780 nm (1 nm rows):
    the one factor of the strip's equal-power rows, so their brightness follows ȳ."""
    wavelengths, cmf = cm.cmf_table("1931")
    keep = (wavelengths >= SPECTRUM_NM[0]) & (wavelengths <= SPECTRUM_NM[1])
    return float(1.0 / cm.desaturate_to_gamut(cm.xyz_to_linear_srgb(cmf[keep])).max())


def locus_polygon() -> np.ndarray:
    """The spectral locus 380–700 nm as polygon vertices (N, 2): the table's 1 nm points,
    less those within LOCUS_MERGE of the last kept one (the locus barely moves at its ends:
    699 and 700 nm lie 3e-8 apart), so every edge is at least that long and the angle
    around D65 falls strictly vertex by vertex. The closing edge 700 → 380 nm is the line of
    purples."""
    points = cm.spectral_locus_xy(*LOCUS_NM)[1]
    keep = [0]
    for i in range(1, len(points)):
        if np.hypot(*(points[i] - points[keep[-1]])) >= LOCUS_MERGE:
            keep.append(i)
    if keep[-1] != len(points) - 1:
        keep[-1] = len(points) - 1  # end at 700 nm; the point it replaces is < LOCUS_MERGE off
    return points[keep]


def locus_angles(polygon: np.ndarray) -> np.ndarray:
    """Angle of each vertex around D65 (radians, unwrapped: falling from the first vertex)
    and one more, the first vertex's angle − 2π, which closes the line of purples."""
    d = polygon - np.array(cm.D65_XY)
    angles = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    if not np.all(np.diff(angles) < 0) or angles[0] - angles[-1] >= 2 * np.pi:
        raise ValueError("the locus polygon is not star-shaped around D65")
    return np.append(angles, angles[0] - 2 * np.pi)


# --- the numpy twin: the fields from the formulas, in float64 ------------------------------


def _normalise_peak(rgb: np.ndarray) -> np.ndarray:
    peak = rgb.max(axis=-1, keepdims=True)
    return np.where(peak > 0, rgb / np.where(peak > 0, peak, 1.0), 0.0)


def _pack(linear: np.ndarray) -> np.ndarray:
    rgb = encode_srgb8(linear)
    alpha = np.full(rgb.shape[:-1] + (1,), 255, np.uint8)
    return np.concatenate([rgb, alpha], axis=-1)


def _spectrum_numpy(lay: SpectrumLayout) -> np.ndarray:
    img = np.broadcast_to(_linear(BACKGROUND_SRGB8), (lay.height, lay.width, 3)).copy()
    rgb = cm.desaturate_to_gamut(cm.xyz_to_linear_srgb(cm.wavelength_to_xyz(lay.column_nm())))
    img[lay.top : lay.middle, lay.left : lay.right] = rgb * spectrum_power_scale()
    img[lay.middle : lay.bottom, lay.left : lay.right] = _normalise_peak(rgb)
    return _pack(img)


def inside_locus(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Whether each point (..., 2) lies inside the polygon, which is star-shaped around D65
    (`locus_angles`): the edge the ray from D65 through the point crosses, and the side of
    it the point is on."""
    angles = locus_angles(polygon)
    white = np.array(cm.D65_XY)
    d = points - white
    theta = angles[0] - np.mod(angles[0] - np.arctan2(d[..., 1], d[..., 0]), 2 * np.pi)
    k = np.clip(np.searchsorted(-angles, -theta, side="right") - 1, 0, len(polygon) - 1)
    a, b = polygon[k], polygon[(k + 1) % len(polygon)]
    ab = b - a

    def side(q: np.ndarray) -> np.ndarray:
        return ab[..., 0] * (q[..., 1] - a[..., 1]) - ab[..., 1] * (q[..., 0] - a[..., 0])

    return side(points) * side(white) > 0


def _grid_edge_distance(lay: ChromaticityLayout, polygon: np.ndarray, limit: float) -> np.ndarray:
    """(H, W): each pixel centre's distance to the nearest polygon edge, or ``limit`` where
    that is farther (each edge measured only over the pixels of its bounding box ± limit)."""
    xy = lay.pixel_xy()
    dist2 = np.full((lay.height, lay.width), limit * limit)
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        (c0, r0), (c1, r1) = lay.to_pixel(
            np.array([np.minimum(a, b) - limit, np.maximum(a, b) + limit])
        )
        cols = slice(max(int(np.floor(c0)), 0), max(int(np.ceil(c1)), 0))
        rows = slice(max(int(np.floor(r1)), 0), max(int(np.ceil(r0)), 0))
        p = xy[rows, cols]
        if p.size == 0:
            continue
        ab = b - a
        t = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
        e = p - (a + t[..., None] * ab)
        dist2[rows, cols] = np.minimum(dist2[rows, cols], np.einsum("...i,...i->...", e, e))
    return np.sqrt(dist2)


def chromaticity_colour(chromaticity: np.ndarray) -> np.ndarray:
    """The diagram's colour of chromaticities (..., 2) inside the locus: XYZ at Y = 1 →
    linear sRGB, desaturated into gamut, divided by its largest channel."""
    c = np.asarray(chromaticity, dtype=np.float64).copy()
    c[..., 1] = np.maximum(c[..., 1], 1e-4)
    rgb = cm.desaturate_to_gamut(cm.xyz_to_linear_srgb(cm.xy_to_xyz(c)))
    return _normalise_peak(rgb)


def _chromaticity_numpy(lay: ChromaticityLayout) -> np.ndarray:
    xy = lay.pixel_xy()
    polygon = locus_polygon()
    distance = _grid_edge_distance(lay, polygon, lay.step)
    signed = np.where(inside_locus(xy, polygon), distance, -distance)
    coverage = np.clip(0.5 + signed / lay.step, 0.0, 1.0)
    background = _linear(BACKGROUND_SRGB8)
    img = np.broadcast_to(background, xy.shape[:-1] + (3,)).copy()
    hit = coverage > 0
    img[hit] = background + (chromaticity_colour(xy[hit]) - background) * coverage[hit, None]
    return _pack(img)


def _curve_coverage(
    f: np.ndarray, slope: np.ndarray, v: np.ndarray, lay: ResponseLayout
) -> np.ndarray:
    u_px, v_px = lay.plot_right - lay.plot_left, lay.plot_bottom - lay.plot_top
    d = np.abs(f - v) * v_px / np.sqrt(1.0 + (slope * v_px / u_px) ** 2)
    return np.clip(lay.half_width + 0.5 - d, 0.0, 1.0)


def response_curves(y: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """L*/100 and the sRGB encode of luminance ``y``, each with its derivative."""
    eps, kappa = (6.0 / 29.0) ** 3, (29.0 / 3.0) ** 3
    r = np.cbrt(np.maximum(y, eps))
    lightness = (cm.cie_lightness(y) / 100.0, np.where(y <= eps, kappa, 116.0 / (3 * r * r)) / 100)
    s = np.power(np.maximum(y, 0.0031308), 1 / 2.4)
    srgb = (
        np.where(y <= 0.0031308, 12.92 * y, 1.055 * s - 0.055),
        np.where(y <= 0.0031308, 12.92, 1.055 / 2.4 * s / np.maximum(y, 0.0031308)),
    )
    return {"lightness": lightness, "srgb": srgb}


def _response_numpy(lay: ResponseLayout) -> np.ndarray:
    img = np.broadcast_to(_linear(BACKGROUND_SRGB8), (lay.height, lay.width, 3)).copy()
    k = ((np.arange(lay.left, lay.right) - lay.left) * STEPS) // (lay.right - lay.left)
    level = (k / (STEPS - 1))[:, None]
    img[lay.linear_top : lay.linear_bottom, lay.left : lay.right] = level
    img[lay.srgb_top : lay.srgb_bottom, lay.left : lay.right] = srgb_to_linear(level)
    u_px, v_px = lay.plot_right - lay.plot_left, lay.plot_bottom - lay.plot_top
    u = (np.arange(u_px) + 0.5) / u_px
    v = ((lay.plot_bottom - np.arange(lay.plot_top, lay.plot_bottom)) - 0.5) / v_px
    plot = np.broadcast_to(_linear(PLOT_SRGB8), (v_px, u_px, 3)).copy()
    curves = response_curves(u)
    for name, colour in (("srgb", SRGB_CURVE_SRGB8), ("lightness", LIGHTNESS_SRGB8)):
        f, slope = curves[name]
        a = _curve_coverage(f[None, :], slope[None, :], v[:, None], lay)[..., None]
        plot = plot + (_linear(colour) - plot) * a
    img[lay.plot_top : lay.plot_bottom, lay.plot_left : lay.plot_right] = plot
    return _pack(img)


def figure_size(name: str, width: int | None, height: int | None) -> tuple[int, int]:
    if name not in FIGURES:
        raise ValueError(f"figure name {name!r}: choose one of {', '.join(FIGURES)}")
    w, h = DEFAULT_SIZES[name]
    return (w if width is None else width), (h if height is None else height)
