"""Colorimetry: the CIE tables' own published properties, the interpolation, the IEC
61966-2-1 matrices and the gamut mapping the colour figures use (vkrender.colorimetry)."""

from __future__ import annotations

import numpy as np
import pytest

from vkrender import color
from vkrender import colorimetry as cm

# CIE 015 publishes the 1 nm sum of the 1931 2° y-bar (360–830 nm) as 106.856895; the table
# shipped sums to 106.856917. Its entries carry 6–7 significant figures (y-bar rounded to
# at most 5e-7 each), so the sum of 471 rows may drift by up to 2.4e-4 from the unrounded
# one; the test holds the two within 5e-5.
Y_BAR_SUM_1931 = 106.856895
Y_BAR_SUM_TOLERANCE = 5e-5


@pytest.mark.parametrize("observer", ["1931", "1964"])
def test_table_covers_360_to_830_nm_in_1_nm_steps(observer: str) -> None:
    wavelengths, cmf = cm.cmf_table(observer)  # type: ignore[arg-type]
    np.testing.assert_array_equal(wavelengths, np.arange(360.0, 831.0))
    assert cmf.shape == (471, 3) and np.all(cmf >= 0)
    assert not cmf.flags.writeable


def test_1931_y_bar_peaks_at_555_nm_with_1() -> None:
    wavelengths, cmf = cm.cmf_table("1931")
    assert wavelengths[np.argmax(cmf[:, 1])] == 555.0 and cmf[:, 1].max() == 1.0


@pytest.mark.parametrize("observer", ["1931", "1964"])
def test_wavelength_to_xyz_is_the_table_at_integers_and_linear_between(observer: str) -> None:
    wavelengths, cmf = cm.cmf_table(observer)  # type: ignore[arg-type]
    np.testing.assert_array_equal(color.wavelength_to_xyz(wavelengths, observer), cmf)
    rng = np.random.default_rng(3)
    f = rng.random(470)
    between = color.wavelength_to_xyz(wavelengths[:-1] + f, observer)
    expected = (1 - f)[:, None] * cmf[:-1] + f[:, None] * cmf[1:]
    np.testing.assert_allclose(between, expected, rtol=1e-14, atol=1e-16)
    assert color.wavelength_to_xyz(np.full((2, 5), 500.0), observer).shape == (2, 5, 3)
    assert color.wavelength_to_xyz(555.0, observer).shape == (3,)


def test_y_bar_sums_to_the_published_value() -> None:
    y_sum = cm.cmf_table("1931")[1][:, 1].sum()
    assert abs(y_sum - Y_BAR_SUM_1931) < Y_BAR_SUM_TOLERANCE, y_sum


@pytest.mark.parametrize(("observer", "tolerance"), [("1931", 4e-4), ("1964", 2e-4)])
def test_colour_matching_functions_have_equal_areas(observer: str, tolerance: float) -> None:
    """x̄, ȳ, z̄ are normalised to equal areas, so equal-energy white sits at x = y = 1/3.
    The tables as published meet it to 3.3e-4 (1931 z̄) and 1.1e-4 (1964 x̄) in area, and
    to 4.6e-5 in xy: the tolerance is the table's own rounding, not the mapping's."""
    areas = cm.cmf_table(observer)[1].sum(axis=0)  # type: ignore[arg-type]
    np.testing.assert_allclose(areas / areas[1], 1.0, rtol=0, atol=tolerance)
    np.testing.assert_allclose(color.xy(areas), 1 / 3, rtol=0, atol=1e-4)


def test_srgb_matrices_are_the_standards_inverse_pair() -> None:
    """IEC 61966-2-1's printed matrices: inverse to their four decimals, white at D65 and
    the primaries at their xy."""
    product = cm.XYZ_TO_LINEAR_SRGB @ cm.LINEAR_SRGB_TO_XYZ
    np.testing.assert_allclose(product, np.eye(3), rtol=0, atol=3e-4)
    np.testing.assert_allclose(color.xy(color.linear_srgb_to_xyz([1, 1, 1])), cm.D65_XY, atol=1e-4)
    for k, name in enumerate("RGB"):
        primary = color.xy(color.linear_srgb_to_xyz(np.eye(3)[k]))
        np.testing.assert_allclose(primary, cm.SRGB_PRIMARIES_XY[name], rtol=0, atol=1e-4)
    white = cm.xy_to_xyz(np.array(cm.D65_XY))
    np.testing.assert_allclose(color.xyz_to_linear_srgb(white), 1.0, rtol=0, atol=3e-4)
    rgb = np.random.default_rng(1).random((50, 3))
    np.testing.assert_allclose(
        color.xyz_to_linear_srgb(color.linear_srgb_to_xyz(rgb)), rgb, rtol=0, atol=3e-4
    )


def test_xy_and_its_inverse() -> None:
    xyz = np.array([[0.2, 0.3, 0.5], [0.0, 0.0, 0.0]])
    c = color.xy(xyz)
    np.testing.assert_allclose(c[0], [0.2, 0.3])
    assert np.isnan(c[1]).all()
    np.testing.assert_allclose(cm.xy_to_xyz(c[0], 0.3), xyz[0])
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3\)"):
        color.xy([1.0, 2.0])
    with pytest.raises(ValueError, match="y > 0"):
        cm.xy_to_xyz([0.3, 0.0])


def test_bad_wavelengths_and_observers_are_refused() -> None:
    with pytest.raises(ValueError, match="360..830 nm, got 200..555"):
        color.wavelength_to_xyz([200.0, 555.0])
    with pytest.raises(ValueError, match="finite"):
        color.wavelength_to_xyz([np.nan])
    with pytest.raises(ValueError, match="observer '1976'"):
        color.wavelength_to_xyz(555.0, "1976")  # type: ignore[arg-type]


def test_desaturation_keeps_luminance_and_dominant_wavelength() -> None:
    """Every spectral colour (all outside sRGB) maps onto the gamut's boundary, at its own
    luminance, on the straight xy line from the white through its chromaticity (the white
    of the printed matrices, linear (1, 1, 1): D65 to 1e-4)."""
    xyz = color.wavelength_to_xyz(np.arange(380.0, 781.0))
    rgb = color.xyz_to_linear_srgb(xyz)
    assert np.all(rgb.min(axis=1) < 0)  # none is in gamut
    mapped = cm.desaturate_to_gamut(rgb)
    luminance = np.array([0.2126, 0.7152, 0.0722])
    np.testing.assert_allclose(mapped @ luminance, rgb @ luminance, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(mapped.min(axis=1), 0.0, atol=1e-15)
    white = color.xy(color.linear_srgb_to_xyz([1.0, 1.0, 1.0]))
    before = color.xy(color.linear_srgb_to_xyz(rgb)) - white
    after = color.xy(color.linear_srgb_to_xyz(mapped)) - white
    cross = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0]
    assert np.abs(cross).max() < 1e-12 and np.all(np.sum(before * after, axis=1) > 0)
    inside = np.random.default_rng(2).random((20, 3))
    np.testing.assert_array_equal(cm.desaturate_to_gamut(inside), inside)
    np.testing.assert_array_equal(cm.desaturate_to_gamut([-0.1, -0.2, 0.0]), 0.0)


def test_cie_lightness() -> None:
    """L* = 116 Y^(1/3) − 16 above (6/29)³, (29/3)³ Y below; continuous at the knee."""
    np.testing.assert_allclose(cm.cie_lightness([0.0, 1.0]), [0.0, 100.0], atol=1e-12)
    assert abs(float(cm.cie_lightness(0.18)) - 49.496) < 1e-3
    knee = (6 / 29) ** 3
    lo, hi = cm.cie_lightness([knee * (1 - 1e-9), knee * (1 + 1e-9)])
    assert abs(hi - lo) < 1e-6
