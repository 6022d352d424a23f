"""The labels of the colour figures (`vkrender.figures`), drawn on the host with Pillow over
the field the GPU (or numpy) computed: axes, ticks in nm, band names, the locus outline,
the sRGB triangle, the D65 and primary marks, legends.

The marks are rings of MARK_SRGB8 (pure black), a colour no field pixel inside the locus
has (there the largest channel is 255) and no other label uses, so a test can find them.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .. import colorimetry as cm
from ..color import encode_srgb8
from ..io.images import label_font
from . import fields as fg

Font = ImageFont.ImageFont | ImageFont.FreeTypeFont

TEXT = (232, 232, 232)
DIM = (150, 150, 158)
OUTLINE = (16, 16, 16)  # text stroke on bright colours; not MARK
MARK_SRGB8 = (0, 0, 0)
TRIANGLE = (64, 64, 64)
GRID = (70, 70, 80)
# Electromagnetic bands by wavelength in metres (the usual rounded borders), short to long.
EM_BANDS = (
    ("gamma", 1e-13, 1e-11),
    ("X-ray", 1e-11, 1e-8),
    ("UV", 1e-8, 380e-9),
    ("", 380e-9, 780e-9),
    ("infrared", 780e-9, 1e-3),
    ("microwave", 1e-3, 1.0),
    ("radio", 1.0, 1e3),
)
EM_DECADES = {-12: "1 pm", -9: "1 nm", -6: "1000 nm", -3: "1 mm", 0: "1 m", 3: "1 km"}
LOCUS_TICKS_NM = (
    460,
    470,
    480,
    490,
    500,
    510,
    520,
    530,
    540,
    550,
    560,
    570,
    580,
    590,
    600,
    620,
    700,
)


def label(name: str, field: np.ndarray, lay: object) -> np.ndarray:
    """``field`` (H, W, 4) uint8 with figure ``name``'s labels drawn over it (a copy)."""
    image = Image.fromarray(np.ascontiguousarray(field[..., :3]), "RGB")
    draw = {"spectrum": _spectrum, "chromaticity": _chromaticity, "response": _response}[name]
    draw(image, lay)  # type: ignore[operator]
    out = np.array(image.convert("RGBA"))
    return out


def _font_px(lay: object, fraction: float) -> int:
    return max(10, round(min(lay.width, lay.height) * fraction))  # type: ignore[attr-defined]


def _em_band(
    image: Image.Image, d: ImageDraw.ImageDraw, lay: fg.SpectrumLayout, small: Font, small_px: int
) -> None:
    """The electromagnetic spectrum on a log wavelength scale, the visible window in the
    strip's colours and lines from it to the strip's ends."""
    span = lay.right - lay.left
    lo, hi = math.log10(EM_BANDS[0][1]), math.log10(EM_BANDS[-1][2])

    def em_x(metres: float) -> float:
        return lay.left + (math.log10(metres) - lo) / (hi - lo) * span

    strip = np.asarray(image)[lay.middle, lay.left : lay.right]
    for k, (band, a, b) in enumerate(EM_BANDS):
        x0, x1 = em_x(a), em_x(b)
        if band:
            shade = (58, 58, 66) if k % 2 else (76, 76, 86)
            d.rectangle((x0, lay.em_top, x1 - 1, lay.em_bottom - 1), fill=shade)
            w = d.textlength(band, font=small)
            d.text(
                ((x0 + x1 - w) / 2, (lay.em_top + lay.em_bottom) / 2 - small_px / 2),
                band,
                fill=TEXT,
                font=small,
            )
        else:  # the visible window, in the strip's own colours
            for col in range(int(x0), max(int(x0) + 1, int(x1))):
                u = (col + 0.5 - x0) / max(x1 - x0, 1.0)
                rgb = strip[min(int(u * len(strip)), len(strip) - 1)]
                d.line((col, lay.em_top, col, lay.em_bottom - 1), fill=tuple(int(c) for c in rgb))
            d.line((x0, lay.em_bottom, lay.left, lay.top - 2), fill=DIM)
            d.line((x1, lay.em_bottom, lay.right - 1, lay.top - 2), fill=DIM)
    for exponent, text in EM_DECADES.items():
        x = em_x(10.0**exponent)
        d.line((x, lay.em_top - 5, x, lay.em_top - 1), fill=DIM)
        d.text(
            (x - d.textlength(text, font=small) / 2, lay.em_top - 6 - small_px),
            text,
            fill=DIM,
            font=small,
        )


def _spectrum(image: Image.Image, lay: fg.SpectrumLayout) -> None:
    d = ImageDraw.Draw(image)
    small_px = _font_px(lay, 0.026)
    small = label_font(small_px)
    font_px = _font_px(lay, 0.032)
    font = label_font(font_px)
    d.text(
        (lay.left, 4),
        "The visible spectrum in its electromagnetic context (CIE 1931 2°)",
        fill=TEXT,
        font=font,
    )
    span = lay.right - lay.left
    _em_band(image, d, lay, small, small_px)
    for text, top, bottom in (
        ("equal power", lay.top, lay.middle),
        ("full hue", lay.middle, lay.bottom),
    ):
        d.text((6, (top + bottom) / 2 - small_px / 2), text, fill=TEXT, font=small)
    nm0, nm1 = fg.SPECTRUM_NM
    for nm in range(int(nm0), int(nm1) + 1, 10):
        x = lay.left + (nm - nm0) / (nm1 - nm0) * span
        major = nm % 50 == 0
        d.line((x, lay.bottom, x, lay.bottom + (8 if major else 4)), fill=TEXT)
        if major:
            text = f"{nm}"
            d.text(
                (x - d.textlength(text, font=small) / 2, lay.bottom + 10),
                text,
                fill=TEXT,
                font=small,
            )
    y = lay.bottom + 12 + small_px
    d.text(
        (lay.left + span / 2 - d.textlength("wavelength (nm)", font=small) / 2, y),
        "wavelength (nm)",
        fill=TEXT,
        font=small,
    )
    d.text(
        (lay.left, y + small_px + 6),
        "XYZ of each wavelength -> linear sRGB; out of gamut (all of them): desaturated "
        "toward D65 at constant luminance, then scaled",
        fill=DIM,
        font=small,
    )


def _locus_ticks(
    d: ImageDraw.ImageDraw,
    px: Callable[[np.ndarray], tuple[float, float]],
    small: Font,
    small_px: int,
) -> None:
    """Ticks across the spectral locus (outward, normal to it) at LOCUS_TICKS_NM, labelled."""
    wavelengths, points = cm.spectral_locus_xy(*fg.LOCUS_NM)
    tick = 0.012
    for nm in LOCUS_TICKS_NM:
        i = int(np.searchsorted(wavelengths, nm))
        p = points[i]
        t = points[min(i + 1, len(points) - 1)] - points[max(i - 1, 0)]
        normal = np.array([t[1], -t[0]]) / np.hypot(*t)
        if normal @ (p - np.array(cm.D65_XY)) < 0:
            normal = -normal
        a, b, c = px(p), px(p + tick * normal), px(p + 2.6 * tick * normal)
        d.line((a, b), fill=TEXT)
        text = f"{nm}"
        d.text(
            (c[0] - d.textlength(text, font=small) / 2, c[1] - small_px / 2),
            text,
            fill=TEXT,
            font=small,
        )


def _chromaticity(image: Image.Image, lay: fg.ChromaticityLayout) -> None:
    d = ImageDraw.Draw(image)
    small_px = _font_px(lay, 0.022)
    small = label_font(small_px)
    font_px = _font_px(lay, 0.03)
    font = label_font(font_px)

    def px(chromaticity: tuple[float, float] | np.ndarray) -> tuple[float, float]:
        c = lay.to_pixel(np.asarray(chromaticity, dtype=np.float64)) - 0.5  # Pillow's centres
        return float(c[0]), float(c[1])

    (ox, oy), (ex, _), (_, ey) = px((0, 0)), px((fg.XY_RANGE[0], 0)), px((0, fg.XY_RANGE[1]))
    d.line((ox, oy, ex, oy), fill=DIM)
    d.line((ox, oy, ox, ey), fill=DIM)
    for k in range(9):
        v = k / 10
        if v <= fg.XY_RANGE[0]:
            x, _ = px((v, 0))
            d.line((x, oy, x, oy + 5), fill=DIM)
            d.text((x - 8, oy + 7), f"{v:.1f}", fill=TEXT, font=small)
        _, y = px((0, v))
        d.line((ox - 5, y, ox, y), fill=DIM)
        d.text(
            (ox - 8 - d.textlength(f"{v:.1f}", font=small), y - small_px / 2),
            f"{v:.1f}",
            fill=TEXT,
            font=small,
        )
    d.text((ex - 10, oy + 9 + small_px), "x", fill=TEXT, font=font)
    d.text((ox - 8 - font_px, ey - font_px), "y", fill=TEXT, font=font)
    d.text((ox + 0.35 * (ex - ox), 4), "CIE 1931 xy chromaticity diagram", fill=TEXT, font=font)
    polygon = fg.locus_polygon()
    d.line([px(p) for p in np.vstack([polygon, polygon[:1]])], fill=TEXT, width=1)
    _locus_ticks(d, px, small, small_px)
    primaries = [px(cm.SRGB_PRIMARIES_XY[k]) for k in "RGB"]
    d.line(primaries + primaries[:1], fill=TRIANGLE, width=2)
    r = max(3.0, min(lay.width, lay.height) / 160)
    marks = (*zip("RGB", primaries, strict=True), ("D65", px(cm.D65_XY)))
    for text, c in marks:
        d.text(
            (c[0] + r + 4, c[1] - r - small_px),
            text,
            fill=TEXT,
            font=small,
            stroke_width=2,
            stroke_fill=OUTLINE,
        )
    ring = round(r)
    for _, c in marks:  # last, so nothing covers a ring; centred on the nearest pixel
        x, y = round(c[0]), round(c[1])
        d.ellipse((x - ring, y - ring, x + ring, y + ring), outline=MARK_SRGB8, width=2)
    legend = (
        "inside the sRGB triangle:",
        "each point's own chromaticity,",
        "brightest in gamut; outside it:",
        "desaturated toward D65",
        "at constant luminance",
    )
    lx, ly = px((0.50, 0.148))
    for k, text in enumerate(legend):
        d.text((lx, ly + k * (small_px + 4)), text, fill=DIM, font=small)


def _masked_overlay(image: Image.Image, lay: fg.ResponseLayout, lines: list) -> None:
    """Draw ``lines`` ((points, colour)) only where the field shows the plot background."""
    field = np.asarray(image).copy()
    layer = Image.new("RGB", image.size, (0, 0, 0))
    mask = Image.new("L", image.size, 0)
    dl, dm = ImageDraw.Draw(layer), ImageDraw.Draw(mask)
    for points, colour in lines:
        dl.line(points, fill=colour)
        dm.line(points, fill=255)
    plot = np.all(field == np.array(fg.PLOT_SRGB8, np.uint8), axis=-1)
    m = (np.asarray(mask) > 0) & plot
    field[m] = np.asarray(layer)[m]
    image.paste(Image.fromarray(field, "RGB"))


def _response(image: Image.Image, lay: fg.ResponseLayout) -> None:
    pl, pr, pt, pb = lay.plot_left, lay.plot_right, lay.plot_top, lay.plot_bottom

    def px(u: float, v: float) -> tuple[float, float]:
        return pl + u * (pr - pl) - 0.5, pb - v * (pb - pt) - 0.5

    grid = [([px(k / 5, 0), px(k / 5, 1)], GRID) for k in range(1, 5)]
    grid += [([px(0, k / 5), px(1, k / 5)], GRID) for k in range(1, 5)]
    _masked_overlay(image, lay, [*grid, ([px(0, 0), px(1, 1)], DIM)])
    d = ImageDraw.Draw(image)
    small_px = _font_px(lay, 0.024)
    small = label_font(small_px)
    font_px = _font_px(lay, 0.03)
    font = label_font(font_px)
    d.text(
        (lay.left, 4),
        "The eye's response is roughly logarithmic: CIE L* and sRGB",
        fill=TEXT,
        font=font,
    )
    for text, sub, top, bottom in (
        ("linear light:", "16 equal steps", lay.linear_top, lay.linear_bottom),
        ("sRGB codes:", "16 equal steps", lay.srgb_top, lay.srgb_bottom),
    ):
        d.text((6, (top + bottom) / 2 - small_px), text, fill=TEXT, font=small)
        d.text((6, (top + bottom) / 2 + 2), sub, fill=DIM, font=small)
    for k in range(6):
        v = k / 5
        x, y0 = px(v, 0)
        d.line((x, pb, x, pb + 5), fill=DIM)
        d.text((x - 8, pb + 7), f"{v:.1f}", fill=TEXT, font=small)
        _, y = px(0, v)
        d.line((pl - 5, y, pl - 1, y), fill=DIM)
        d.text(
            (pl - 10 - d.textlength(f"{v:.1f}", font=small), y - small_px / 2),
            f"{v:.1f}",
            fill=TEXT,
            font=small,
        )
    d.text(
        (pl + (pr - pl) / 2 - 60, pb + 9 + small_px), "linear luminance Y", fill=TEXT, font=small
    )
    x = pr + 16
    encoded_18 = int(encode_srgb8(0.18))
    entries = (
        (fg.LIGHTNESS_SRGB8, "CIE L* / 100 (CIE 1976)"),
        (fg.SRGB_CURVE_SRGB8, "sRGB encode (IEC 61966-2-1)"),
        (DIM, "linear (no encoding)"),
    )
    for k, (colour, text) in enumerate(entries):
        y = pt + 10 + k * (small_px + 10)
        d.line((x, y + small_px / 2, x + 24, y + small_px / 2), fill=colour, width=3)
        d.text((x + 30, y), text, fill=TEXT, font=small)
    notes = (
        f"18% grey: L* = {float(cm.cie_lightness(0.18)):.1f},",
        f"sRGB code {encoded_18} of 255",
    )
    for k, text in enumerate(notes):
        d.text((x, pt + 20 + 3 * (small_px + 10) + k * (small_px + 4)), text, fill=DIM, font=small)
