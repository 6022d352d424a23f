"""The hierarchical depth buffer (SPEC §7): a pyramid of (min, max) depth, and the
conservative occlusion test it answers.

Sizes: level 0 is the depth image (h, w); level k+1 is max(1, floor(h_k / 2)) ×
max(1, floor(w_k / 2)), down to 1×1. Footprints: a level-(k+1) texel holds the min and max
of every level-k texel whose area overlaps its own when both levels are mapped onto
[0, 1]². Along an axis of n texels halved to floor(n / 2) that is texels 2j and 2j+1, and
also 2j+2 when n is odd (3 wide: an odd level's last texel straddles two halves), or texel 0
alone when n = 1. So no level loses a sliver of the one below, as rounding the base down to
a power of two does, and by induction every texel bounds every level-0 texel under it.

`build` is the host implementation; the GPU builds the same levels from a depth attachment
(`vkrender.passes.hiz_pass`) bit for bit: min and max are exact, whatever the order.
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
    for _ in level_shapes(*d.shape)[1:]:
        lo = _halve(_halve(lo, 1, np.minimum), 0, np.minimum)
        hi = _halve(_halve(hi, 1, np.maximum), 0, np.maximum)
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


__all__ = ["RANGE_EPS", "DepthPyramid", "build", "level_shapes", "ndc_rect_to_pixels"]
