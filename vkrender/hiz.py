"""The hierarchical depth buffer (SPEC §7): a pyramid of (min, max) depth, and the
conservative occlusion test it answers.

Sizes: level 0 is the depth image (h, w); level k+1 is max(1, floor(h_k / 2)) ×
max(1, floor(w_k / 2)), down to 1×1 (Vulkan's mip sizes, so the GPU keeps the mins and the
maxes each in one mipmapped image). Footprints: a texel of level k holds the min and max of
exactly the level-0 texels whose area overlaps its own when both are mapped onto [0, 1]²:
along an axis of n_0 texels at n_k, texel j covers texels floor(j n_0 / n_k) ..
ceil((j+1) n_0 / n_k) - 1. No level loses a sliver (as rounding the base down to a power of
two does), and none holds more than its own footprint.

How a level is made (`level_plan`): from the level above, each texel reducing texels 2j and
2j+1 of it, also 2j+2 when that level is odd (3 wide), or texel 0 alone when it is 1 wide,
wherever those texels' level-0 footprints add up to exactly the level's ("reduce": every
level of a power-of-two size, level 1 of any size); else ("direct") from level 0 itself,
each texel reducing its rectangle of depths. Reducing a reduction of odd levels would cover
up to a level-(k-1) texel too much on each side (at 1920×1080, levels 4-6, 8 and 9), which
stays conservative but is not the level's footprint.

`build` is the host implementation; the GPU builds the same levels from a depth attachment
(`vkrender.techniques.depth_pyramid`) bit for bit: min and max are exact, whatever the order.
Rectangles are in level-0 pixels, continuous: (x0, y0, x1, y1) with pixel (x, y) covering
[x, x+1] × [y, y+1], row 0 at the top (as `Frame.depth`); `ndc_rect_to_pixels` converts from
Vulkan NDC (y down).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from typing import overload

import numpy as np

from .glsl_constants import glsl_ids

# Texel ranges are widened by this many texels before rounding, so the float32 arithmetic
# of the GLSL twin cannot round a covered texel away (HIZ_RANGE_EPS_INV, glsl/lib/hiz.glsl).
RANGE_EPS = 1.0 / glsl_ids("lib/hiz.glsl", "HIZ_")["range_eps_inv"]

Rect = tuple[float, float, float, float]


def level_shapes(height: int, width: int) -> list[tuple[int, int]]:
    """(h, w) of every level, from the base down to 1×1."""
    if height < 1 or width < 1:
        raise ValueError(f"depth pyramid: size must be at least 1×1, got {height}×{width}")
    shapes = [(int(height), int(width))]
    while shapes[-1] != (1, 1):
        h, w = shapes[-1]
        shapes.append((max(1, h // 2), max(1, w // 2)))
    return shapes


def axis_footprints(n0: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """First and last level-0 texel (inclusive) under each of the n texels of an axis of
    n0 at level 0: those overlapping it with positive length in [0, 1]."""
    j = np.arange(n, dtype=np.int64)
    return (j * n0) // n, ((j + 1) * n0 + n - 1) // n - 1


def _reduced_footprints(n0: int, n_src: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The level-0 texels a reduction of the level above (n_src texels, 2 or 3 taps, 1 when
    n_src is 1) puts under each of the n texels of an axis."""
    lo, hi = axis_footprints(n0, n_src)
    taps = 1 if n_src == 1 else 2 + n_src % 2
    j = np.arange(n, dtype=np.int64)
    return lo[np.minimum(2 * j, n_src - 1)], hi[np.minimum(2 * j + taps - 1, n_src - 1)]


def level_plan(height: int, width: int) -> list[str]:
    """How each level is made: ``"base"`` (level 0, the depth), ``"reduce"`` (from the
    level above, where that gives its exact footprint) or ``"direct"`` (from level 0)."""
    shapes = level_shapes(height, width)
    plan = ["base"]
    for (h_src, w_src), (h, w) in zip(shapes, shapes[1:], strict=False):
        exact = all(
            all(np.array_equal(a, b) for a, b in zip(
                _reduced_footprints(n0, n_src, n), axis_footprints(n0, n), strict=True
            ))
            for n0, n_src, n in ((height, h_src, h), (width, w_src, w))
        )  # fmt: skip
        plan.append("reduce" if exact else "direct")
    return plan


def rows_sources(height: int, width: int) -> dict[int, int]:
    """For each level `level_plan` makes from level 0, where the GPU reads its reduction
    along x of every level-0 row: 0 (level 0 itself) or an earlier such level whose
    footprints along x start and end where all of this level's do, so that each texel
    is an exact union of that level's; the one with the fewest texels (least to read)."""
    shapes = level_shapes(height, width)
    direct = [k for k, how in enumerate(level_plan(height, width)) if how == "direct"]
    sources: dict[int, int] = {}
    for i, k in enumerate(direct):
        lo, hi = axis_footprints(width, shapes[k][1])
        best = 0
        for m in direct[:i]:
            m_lo, m_hi = axis_footprints(width, shapes[m][1])
            if np.isin(lo, m_lo).all() and np.isin(hi, m_hi).all():
                if best == 0 or shapes[m][1] < shapes[best][1]:
                    best = m
        sources[k] = best
    return sources


def _direct_axis(a: np.ndarray, n: int, axis: int, op: np.ufunc) -> np.ndarray:
    """``op`` over each texel's level-0 footprint along ``axis`` (a holds level-0 texels
    there). Footprints are contiguous and the next starts at this one's last texel or just
    after it, so a reduceat over the starts plus the last texel is each footprint."""
    lo, hi = axis_footprints(a.shape[axis], n)
    return op(op.reduceat(a, lo, axis=axis), np.take(a, hi, axis=axis))


def _halve(a: np.ndarray, axis: int, op: np.ufunc) -> np.ndarray:
    """One axis of a reduction step: 2 taps, 3 when the axis is odd, none when it is 1."""
    n = a.shape[axis]
    if n == 1:
        return a
    m = n // 2
    out = op(np.take(a, np.arange(0, 2 * m, 2), axis), np.take(a, np.arange(1, 2 * m, 2), axis))
    if n % 2:
        out = op(out, np.take(a, np.arange(2, 2 * m + 1, 2), axis))
    return out


class DepthPyramid(Sequence[np.ndarray]):
    """The levels, each an (h, w, 2) float32 array of (min, max) depth; level 0 is the
    depth itself (min = max), the last is 1×1."""

    def __init__(self, levels: Sequence[np.ndarray]) -> None:
        self.levels = [np.asarray(level) for level in levels]
        if not self.levels:
            raise ValueError("a depth pyramid has at least one level")
        h, w = self.levels[0].shape[:2]
        expect = level_shapes(h, w)
        got = [level.shape for level in self.levels]
        if got != [(a, b, 2) for a, b in expect]:
            raise ValueError(f"depth pyramid levels {got} do not halve {h}×{w} down to 1×1")

    @overload
    def __getitem__(self, i: int) -> np.ndarray: ...
    @overload
    def __getitem__(self, i: slice) -> list[np.ndarray]: ...
    def __getitem__(self, i: int | slice) -> np.ndarray | list[np.ndarray]:
        return self.levels[i]

    def __len__(self) -> int:
        return len(self.levels)

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter(self.levels)

    @property
    def height(self) -> int:
        return int(self.levels[0].shape[0])

    @property
    def width(self) -> int:
        return int(self.levels[0].shape[1])

    def texel_range(self, level: int, rect: Rect) -> tuple[int, int, int, int] | None:
        """Texels (x_lo, y_lo, x_hi, y_hi), inclusive, of ``level`` that the pixel
        rectangle ``rect`` overlaps (widened by `RANGE_EPS`), or None if it is off screen
        or empty."""
        x0, y0, x1, y1 = (float(v) for v in rect)
        x0, y0 = max(x0, 0.0), max(y0, 0.0)
        x1, y1 = min(x1, float(self.width)), min(y1, float(self.height))
        if not (x1 > x0 and y1 > y0):
            return None
        h, w = self.levels[level].shape[:2]
        sx, sy = w / self.width, h / self.height
        lo_x = max(0, math.floor(x0 * sx - RANGE_EPS))
        lo_y = max(0, math.floor(y0 * sy - RANGE_EPS))
        hi_x = min(w - 1, math.ceil(x1 * sx + RANGE_EPS) - 1)
        hi_y = min(h - 1, math.ceil(y1 * sy + RANGE_EPS) - 1)
        return lo_x, lo_y, hi_x, hi_y

    def level_for(self, rect: Rect) -> int | None:
        """The finest level whose texels cover ``rect`` with at most 2×2 of them (None for
        a rectangle off screen)."""
        for k in range(len(self.levels)):
            r = self.texel_range(k, rect)
            if r is None:
                return None
            if r[2] - r[0] <= 1 and r[3] - r[1] <= 1:
                return k
        raise AssertionError("the 1×1 level covers every rectangle")

    def is_occluded(self, rect: Rect, depth: float) -> bool:
        """Whether an object whose nearest depth is ``depth`` and whose screen footprint
        lies inside the pixel rectangle ``rect`` is hidden: True only if every level-0
        depth under ``rect`` is nearer than ``depth`` (the max of the ≤ 2×2 texels of
        `level_for`). A rectangle off screen covers nothing and is occluded."""
        k = self.level_for(rect)
        if k is None:
            return True
        r = self.texel_range(k, rect)
        assert r is not None
        x_lo, y_lo, x_hi, y_hi = r
        farthest = float(self.levels[k][y_lo : y_hi + 1, x_lo : x_hi + 1, 1].max())
        return float(depth) > farthest


def build(depth: np.ndarray) -> DepthPyramid:
    """The pyramid of an (H, W) float32 depth image, on the host."""
    d = np.asarray(depth)
    if d.ndim != 2 or d.dtype != np.float32:
        raise ValueError(
            f"depth pyramid: depth must be an (H, W) float32 array, got {d.dtype} {d.shape}"
        )
    if not np.isfinite(d).all():
        raise ValueError("depth pyramid: depth has NaN or infinite values")
    lo = hi = d
    levels = [np.stack([d, d], axis=-1)]
    shapes = level_shapes(*d.shape)
    for (h, w), how in zip(shapes[1:], level_plan(*d.shape)[1:], strict=True):
        if how == "reduce":
            lo = _halve(_halve(lo, 1, np.minimum), 0, np.minimum)
            hi = _halve(_halve(hi, 1, np.maximum), 0, np.maximum)
        else:
            lo = _direct_axis(_direct_axis(d, w, 1, np.minimum), h, 0, np.minimum)
            hi = _direct_axis(_direct_axis(d, w, 1, np.maximum), h, 0, np.maximum)
        levels.append(np.stack([lo, hi], axis=-1))
    return DepthPyramid(levels)


def ndc_rect_to_pixels(rect: Rect, width: int, height: int) -> Rect:
    """A rectangle (x0, y0, x1, y1) in Vulkan NDC ([-1, 1], y down) in pixels."""
    x0, y0, x1, y1 = rect
    return (
        (x0 * 0.5 + 0.5) * width,
        (y0 * 0.5 + 0.5) * height,
        (x1 * 0.5 + 0.5) * width,
        (y1 * 0.5 + 0.5) * height,
    )


__all__ = [
    "RANGE_EPS",
    "DepthPyramid",
    "axis_footprints",
    "build",
    "level_plan",
    "level_shapes",
    "ndc_rect_to_pixels",
    "rows_sources",
]
