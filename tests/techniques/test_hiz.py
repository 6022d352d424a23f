"""The depth pyramid on the host: levels against the footprint reference, conservativeness
against the direct level-0 footprint, and the occlusion test against brute force."""

from __future__ import annotations

import numpy as np
import pytest

from reference import hiz as ref
from reference.hiz import depth_image, random_rects
from vkrender import hiz

SIZES = [(1, 1), (1, 37), (29, 1), (5, 7), (7, 5), (11, 11), (480, 640), (1080, 1920)]


def test_level_sizes_halve_down_to_one() -> None:
    assert hiz.level_shapes(7, 5) == [(7, 5), (3, 2), (1, 1)]
    assert hiz.level_shapes(1, 4) == [(1, 4), (1, 2), (1, 1)]
    assert hiz.level_shapes(1, 1) == [(1, 1)]
    assert hiz.level_shapes(1080, 1920)[-2:] == [(2, 3), (1, 1)]
    assert hiz.level_shapes(1080, 1920) == ref.level_shapes(1080, 1920)


def test_odd_axes_have_three_wide_footprints() -> None:
    """From the exact overlap: even axes 2 wide, odd ones 3, 1 → 1 one."""
    assert ref.footprint_widths(8, 4) == {2}
    assert ref.footprint_widths(7, 3) == {3}
    assert ref.footprint_widths(3, 1) == {3}
    assert ref.footprint_widths(1, 1) == {1}


@pytest.mark.parametrize("background", [False, True], ids=["random", "cleared"])
@pytest.mark.parametrize("size", SIZES, ids=[f"{h}x{w}" for h, w in SIZES])
def test_build_equals_reference_bit_for_bit(size, background) -> None:
    d = depth_image(*size, seed=size[0] * 31 + size[1], background=background)
    got = hiz.build(d)
    want = ref.build(d)
    assert len(got) == len(want)
    for k, (g, w) in enumerate(zip(got, want, strict=True)):
        assert g.dtype == np.float32 and g.shape == w.shape, k
        np.testing.assert_array_equal(g, w, err_msg=f"level {k}")


@pytest.mark.parametrize("size", [(7, 5), (11, 23), (45, 13), (97, 61)])
def test_every_texel_bounds_the_level0_texels_under_it(size) -> None:
    """Conservative against the definition: each texel's (min, max) encloses the direct
    level-0 footprint's; sizes with odd levels on the way down."""
    d = depth_image(*size, seed=3, background=True)
    for level in hiz.build(d)[1:]:
        direct = ref.direct_bounds(d, level.shape[:2])
        assert (level[..., 0] <= direct[..., 0]).all() and (level[..., 1] >= direct[..., 1]).all()


def test_build_rejects_bad_depth() -> None:
    with pytest.raises(ValueError, match=r"\(H, W\) float32"):
        hiz.build(np.zeros((4, 4), np.float64))
    with pytest.raises(ValueError, match="NaN"):
        hiz.build(np.full((2, 2), np.nan, np.float32))


def rng_depths(h: int, w: int) -> np.ndarray:
    return np.random.default_rng(4).uniform(0.1, 0.3, (h, w)).astype(np.float32)


def test_is_occluded_is_never_wrong_on_the_unsafe_side() -> None:
    """Thousands of random rectangles and depths on an odd-sized depth image with
    background: never "occluded" where a covered texel is farther than the object."""
    h, w = 61, 97
    d = depth_image(h, w, seed=5, background=True)
    d[5:50, 10:80] = rng_depths(45, 70)  # a near occluder, so "occluded" happens
    pyramid = hiz.build(d)
    rng = np.random.default_rng(11)
    rects = random_rects(rng, 4000, w, h)
    depths = rng.uniform(0.0, 1.0, len(rects))
    culled = visible_culled = 0
    for rect, z in zip(rects, depths, strict=True):
        farthest = ref.covered_max(d, tuple(rect))
        occluded = pyramid.is_occluded(tuple(rect), z)
        if farthest is None:
            assert occluded
            continue
        if occluded:
            culled += 1
            assert farthest < z, (rect, z, farthest)
        elif farthest < z:
            visible_culled += 1  # conservative: hidden but kept
    assert culled > 200  # it does cull, not only answer "visible"
    assert visible_culled < culled, (visible_culled, culled)


def test_level_for_takes_at_most_two_by_two_texels() -> None:
    pyramid = hiz.build(depth_image(61, 97, seed=1, background=False))
    rng = np.random.default_rng(2)
    for rect in random_rects(rng, 500, 97, 61):
        k = pyramid.level_for(tuple(rect))
        if k is None:
            continue
        x_lo, y_lo, x_hi, y_hi = pyramid.texel_range(k, tuple(rect))  # type: ignore[misc]
        assert x_hi - x_lo <= 1 and y_hi - y_lo <= 1
        if k > 0:  # the finest such level: one finer needs more than 2 texels
            r = pyramid.texel_range(k - 1, tuple(rect))
            assert r is not None and (r[2] - r[0] > 1 or r[3] - r[1] > 1)


def test_ndc_rectangles_map_to_pixels_with_row_0_at_the_top() -> None:
    """Vulkan NDC (-1, -1) is the top-left corner of pixel (0, 0), (1, 1) the bottom-right
    corner of the last pixel."""
    assert hiz.ndc_rect_to_pixels((-1.0, -1.0, 1.0, 1.0), 640, 480) == (0.0, 0.0, 640.0, 480.0)
    assert hiz.ndc_rect_to_pixels((0.0, -0.5, 0.5, 0.0), 640, 480) == (320.0, 120.0, 480.0, 240.0)


def test_levels_below_odd_levels_come_from_level_0() -> None:
    """Reducing a reduction of an odd level covers more than the footprint: at 1920×1080
    the plain level-by-level pyramid equals the reference down to the first level the plan
    makes from level 0, and is wider at every such level (both stay conservative)."""
    plan = hiz.level_plan(1080, 1920)
    assert plan == ["base", "reduce", "reduce", "reduce", "direct", "direct", "direct",
                    "reduce", "direct", "direct", "reduce"]  # fmt: skip
    assert set(hiz.level_plan(2048, 2048)[1:]) == {"reduce"}
    d = depth_image(1080, 1920, seed=11, background=False)
    exact, plain = ref.build(d), ref.reduced_bounds(d)
    first_direct = plan.index("direct")
    for k, how in enumerate(plan):
        same = np.array_equal(exact[k], plain[k])
        if k < first_direct:
            assert same, k
        if how == "direct":
            assert not same, k
        assert (plain[k][..., 0] <= exact[k][..., 0]).all()  # both conservative
        assert (plain[k][..., 1] >= exact[k][..., 1]).all()


def test_direct_levels_read_the_coarsest_rows_that_tile_them() -> None:
    """Each direct level's reduction along x is read from level 0 or from an earlier direct
    level whose footprints start and end where all of its own do (so a union of them is
    exact); at 1920×1080 levels 5, 6 and 9 reuse levels 4, 5 and 6, level 8 (7 wide: 274
    2/7 depths a texel) tiles with none."""
    assert hiz.rows_sources(1080, 1920) == {4: 0, 5: 4, 6: 5, 8: 0, 9: 6}
    for h, w in [(1080, 1920), (720, 1280), (540, 960), (1, 77), (97, 61)]:
        shapes = hiz.level_shapes(h, w)
        for k, m in hiz.rows_sources(h, w).items():
            lo, hi = hiz.axis_footprints(w, shapes[k][1])
            m_lo, m_hi = hiz.axis_footprints(w, shapes[m][1])
            assert np.isin(lo, m_lo).all() and np.isin(hi, m_hi).all(), (h, w, k, m)
            assert m < k and (m == 0 or hiz.level_plan(h, w)[m] == "direct")
