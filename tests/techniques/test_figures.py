"""The colour slides (vkrender.figures): the chromaticity diagram shows each point's own
chromaticity, the spectrum keeps each wavelength's hue, the response ramps and curves are the
formulas', and the GPU field equals the numpy twin. Every reference here (dominant
wavelength, inside the locus, the sRGB triangle, L*) is computed in the test from the
CIE table and the standards' formulas."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from vkrender import colorimetry as cm
from vkrender import figures as fg
from vkrender.app.cli import main
from vkrender.color import decode_srgb8, encode_srgb8, linear_srgb_to_xyz, xy
from vkrender.figures import fields
from vkrender.figures.labels import MARK_SRGB8
from vkrender.gpu.device import Device

SIZES = {"spectrum": (300, 200), "chromaticity": (240, 240), "response": (500, 480)}


@pytest.fixture(scope="module")
def device() -> Iterator[Device]:
    with Device(validation=True) as dev:
        yield dev


def decoded_xy(rgba: np.ndarray) -> np.ndarray:
    """8-bit sRGB pixels → chromaticity (exact decode, IEC 61966-2-1 matrix)."""
    return xy(linear_srgb_to_xyz(decode_srgb8(rgba[..., :3])))


def raw_locus() -> tuple[np.ndarray, np.ndarray]:
    """The 1931 locus from the table, 380–700 nm at 1 nm: wavelengths, xy."""
    wavelengths, cmf = cm.cmf_table("1931")
    keep = (wavelengths >= 380) & (wavelengths <= 700)
    s = cmf[keep].sum(axis=1, keepdims=True)
    return wavelengths[keep], cmf[keep, :2] / s


def dominant_wavelength(points: np.ndarray) -> np.ndarray:
    """Where the ray from D65 through each point (N, 2) meets the spectral locus, in nm
    (NaN if it meets the line of purples): the ray–segment intersection, segment by segment."""
    wavelengths, locus = raw_locus()
    white = np.array(cm.D65_XY)
    r = points - white
    out = np.full(len(points), np.nan)
    for k in range(len(locus) - 1):
        a, e = locus[k], locus[k + 1] - locus[k]
        det = r[:, 0] * (-e[1]) - r[:, 1] * (-e[0])
        q = a - white
        s = (q[0] * (-e[1]) - q[1] * (-e[0])) / det
        t = (r[:, 0] * q[1] - r[:, 1] * q[0]) / det
        hit = (s > 0) & (t >= 0) & (t <= 1)
        out[hit] = wavelengths[k] + t[hit]
    return out


def distance_outside_locus(points: np.ndarray) -> np.ndarray:
    """Distance of each point (..., 2) to the closed 1 nm locus polygon where it is outside
    (crossing number), 0 inside."""
    _, poly = raw_locus()
    p = points.reshape(-1, 2)
    inside = np.zeros(len(p), bool)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        if a[1] != b[1]:
            crosses = (a[1] > p[:, 1]) != (b[1] > p[:, 1])
            inside ^= crosses & (p[:, 0] < a[0] + (p[:, 1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]))
    out = p[~inside]
    best = np.full(len(out), np.inf)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        ab = b - a
        t = np.clip((out - a) @ ab / (ab @ ab), 0, 1)
        e = out - a - t[:, None] * ab
        best = np.minimum(best, np.einsum("ij,ij->i", e, e))
    distance = np.zeros(len(p))
    distance[~inside] = np.sqrt(best)
    return distance.reshape(points.shape[:-1])


def srgb_barycentric(points: np.ndarray) -> np.ndarray:
    """Barycentric coordinates (..., 3) of points in the sRGB primaries' triangle."""
    r, g, b = (np.array(cm.SRGB_PRIMARIES_XY[k]) for k in "RGB")
    m = np.array([r - b, g - b]).T
    uv = np.einsum("ij,...j->...i", np.linalg.inv(m), points - b)
    return np.concatenate([uv, 1 - uv.sum(axis=-1, keepdims=True)], axis=-1)


@pytest.mark.parametrize("name", fg.FIGURES)
def test_gpu_field_equals_the_numpy_twin_within_1_lsb(name: str, device: Device) -> None:
    """The unlabelled fields (labels are drawn afterwards by the same host code for both):
    the GPU kernel's float32 against the numpy float64 formulas, at a size and an odd one."""
    for width, height in (SIZES[name], (SIZES[name][0] + 37, SIZES[name][1] + 13)):
        gpu = fg.render_figure(name, width, height, labels=False, device=device)  # type: ignore[arg-type]
        ref = fg.figure_numpy(name, width, height, labels=False)  # type: ignore[arg-type]
        assert gpu.shape == ref.shape == (height, width, 4) and gpu.dtype == np.uint8
        diff = np.abs(gpu.astype(int) - ref.astype(int))
        assert diff.max() <= 1, (name, width, height, int(diff.max()), int((diff > 1).sum()))


def test_chromaticity_pixels_show_their_own_chromaticity(device: Device) -> None:
    """Inside the sRGB triangle (and the locus) every pixel decodes to its own xy within
    0.003 (measured: 0.0010 at 240²; the in-gamut colours have their largest channel at 255,
    above the 8-bit floor); outside the triangle the colour lies on the gamut's edge (a zero
    channel) on the line from D65 through its xy; beyond a pixel outside the locus, the
    background."""
    width, height = SIZES["chromaticity"]
    field = fg.render_figure("chromaticity", width, height, labels=False, device=device)
    lay = fields.ChromaticityLayout.of(width, height)
    centre = lay.pixel_xy()
    got = decoded_xy(field)
    outside = distance_outside_locus(centre)
    in_locus = outside == 0
    bary = srgb_barycentric(centre)
    in_gamut = (bary.min(axis=-1) > 0) & in_locus
    assert in_gamut.sum() > 0.08 * width * height
    err = np.hypot(*(got - centre)[in_gamut].T)
    assert err.max() < 0.003, err.max()
    # Out of gamut, well inside the locus: hue kept (collinear with D65), pushed to the edge.
    far_inside = in_locus & (bary.min(axis=-1) < -0.05)
    for dy in (-2, 0, 2):  # and 2 pixels from the locus edge: the mask eroded
        for dx in (-2, 0, 2):
            far_inside &= np.roll(in_locus, (dy, dx), axis=(0, 1))
    white = np.array(cm.D65_XY)
    a, b = got[far_inside] - white, centre[far_inside] - white
    sine = (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) / np.hypot(*a.T) / np.hypot(*b.T)
    assert far_inside.sum() > 1000 and np.abs(sine).max() < 0.02, np.abs(sine).max()
    assert np.all(np.sum(a * b, axis=1) > 0)
    assert np.all(field[far_inside][:, :3].min(axis=1) == 0)
    assert np.all(field[far_inside][:, :3].max(axis=1) == 255)
    background = np.array([*fields.BACKGROUND_SRGB8, 255], np.uint8)
    beyond = outside > lay.step
    assert beyond.sum() > 0.2 * width * height
    assert np.all(field[beyond] == background)


def test_chromaticity_marks_sit_on_their_xy(device: Device) -> None:
    """The D65 and primary rings (MARK colour, which no field pixel inside the locus has):
    the centroid of each ring's pixels is within one pixel of its xy."""
    width, height = SIZES["chromaticity"]
    image = fg.render_figure("chromaticity", width, height, device=device)
    lay = fields.ChromaticityLayout.of(width, height)
    mark = np.all(image[..., :3] == np.array(MARK_SRGB8, np.uint8), axis=-1)
    rows, cols = np.nonzero(mark)
    for name, target in (*cm.SRGB_PRIMARIES_XY.items(), ("D65", cm.D65_XY)):
        cx, cy = lay.to_pixel(np.array(target)) - 0.5  # the pixel index at that xy
        near = np.hypot(cols - cx, rows - cy) < 8
        assert near.sum() >= 8, name
        off = np.hypot(cols[near].mean() - cx, rows[near].mean() - cy)
        assert off <= 1.0, (name, off)


def test_spectrum_keeps_hue_and_equal_power(device: Device) -> None:
    """Each strip column between 450 and 620 nm decodes, in both bands, to a dominant
    wavelength within 3 nm of its own: the mapping moved colours toward white, never
    sideways. The equal-power rows' luminance follows ȳ (one scale for the strip)."""
    width, height = SIZES["spectrum"]
    field = fg.render_figure("spectrum", width, height, labels=False, device=device)
    lay = fields.SpectrumLayout.of(width, height)
    nm = lay.column_nm()
    cols = (nm >= 450) & (nm <= 620)
    for row in (lay.top, lay.middle - 1, lay.middle, lay.bottom - 1):
        pixels = field[row, lay.left : lay.right][cols]
        found = dominant_wavelength(decoded_xy(pixels))
        err = np.abs(found - nm[cols])
        assert np.all(np.isfinite(found)) and err.max() <= 3.0, (row, err.max())
    luminance = decode_srgb8(field[lay.top, lay.left : lay.right, :3]) @ cm.SRGB_LUMINANCE
    y_bar = cm.wavelength_to_xyz(nm)[:, 1]
    bright = (nm >= 480) & (nm <= 640)
    ratio = luminance[bright] / y_bar[bright]
    assert np.ptp(ratio) / ratio.mean() < 0.03, np.ptp(ratio) / ratio.mean()
    background = np.array([*fields.BACKGROUND_SRGB8, 255], np.uint8)
    assert np.all(field[: lay.top] == background) and np.all(field[lay.bottom :] == background)


def test_response_ramps_and_curves(device: Device) -> None:
    """Ramp patch k: linear k/15 (encoded) above, sRGB code 17k below; in the plot the pixel
    nearest each curve, L*/100 (CIE 015) and the sRGB encode, has the curve's colour."""
    width, height = SIZES["response"]
    field = fg.render_figure("response", width, height, labels=False, device=device)
    lay = fields.ResponseLayout.of(width, height)
    span = lay.right - lay.left
    for k in range(16):
        x = lay.left + (2 * k + 1) * span // 32
        assert field[lay.linear_top, x, 0] == encode_srgb8(k / 15)
        assert field[lay.srgb_bottom - 1, x, 0] == 17 * k
    u_px, v_px = lay.plot_right - lay.plot_left, lay.plot_bottom - lay.plot_top
    u = (np.arange(u_px) + 0.5) / u_px
    lstar = np.where(u > (6 / 29) ** 3, 1.16 * np.cbrt(u) - 0.16, (29 / 3) ** 3 * u / 100)
    srgb = np.where(u <= 0.0031308, 12.92 * u, 1.055 * u ** (1 / 2.4) - 0.055)
    apart = np.abs(lstar - srgb) * v_px > 2 * lay.half_width + 3  # the other curve's cover 0
    columns = np.nonzero(apart & (u > 0.1) & (u < 0.9))[0]
    assert len(columns) > u_px // 3
    for curve, colour in ((lstar, fields.LIGHTNESS_SRGB8), (srgb, fields.SRGB_CURVE_SRGB8)):
        rows = lay.plot_bottom - 1 - np.floor(curve[columns] * v_px).astype(int)
        got = field[rows, lay.plot_left + columns, :3].astype(int)
        assert np.abs(got - np.array(colour)).max() <= 1


def test_bad_figure_requests_are_refused_before_gpu_work() -> None:
    with pytest.raises(ValueError, match="figure name 'rainbow'"):
        fg.render_figure("rainbow", 300, 300)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="width must lie in 200..8192, got 10"):
        fg.render_figure("spectrum", 10, 300)
    with pytest.raises(ValueError, match="height must be an integer"):
        fg.figure_numpy("response", 300, 2.5)  # type: ignore[arg-type]


def test_cli_writes_the_labelled_figure(tmp_path: Path, device: Device) -> None:
    out = tmp_path / "sub" / "chromaticity.png"
    assert (
        main(["figure", "chromaticity", "-o", str(out), "--width", "240", "--height", "240"]) == 0
    )
    written = np.asarray(Image.open(out).convert("RGBA"))
    same = fg.render_figure("chromaticity", 240, 240, device=device)
    assert written.shape == same.shape and np.abs(written.astype(int) - same).max() <= 1
    assert main(["figure", "spectrum", "-o", str(out), "--width", "5"]) == 2
