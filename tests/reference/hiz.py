"""Depth pyramid reference, written from the definition (SPEC §7, issue "Hierarchical depth
buffer"), not from any shader.

Sizes: level k+1 is max(1, floor(h_k / 2)) × max(1, floor(w_k / 2)), down to 1×1.
Footprint: texel j of an axis of n_dst texels covers [j / n_dst, (j+1) / n_dst] of [0, 1];
source texel i of n_src covers [i / n_src, (i+1) / n_src]. They overlap (with positive
length) iff i·n_dst < (j+1)·n_src and (i+1)·n_dst > j·n_src, exact in integers. A 2-D texel
overlaps with positive area iff both axes do, so its footprint is the product of the axes'.
A texel of level k = (min, max) over its footprint in level 0: the level-0 texels whose
area overlaps its own (`direct_bounds`), the definition itself, with no intermediate level.
"""

from __future__ import annotations

import numpy as np


def level_shapes(h: int, w: int) -> list[tuple[int, int]]:
    shapes = [(h, w)]
    while shapes[-1] != (1, 1):
        a, b = shapes[-1]
        shapes.append((max(1, a // 2), max(1, b // 2)))
    return shapes


def overlap(n_src: int, n_dst: int) -> np.ndarray:
    """(n_dst, n_src) booleans: does source texel i overlap destination texel j."""
    i = np.arange(n_src, dtype=np.int64)[None, :]
    j = np.arange(n_dst, dtype=np.int64)[:, None]
    return (i * n_dst < (j + 1) * n_src) & ((i + 1) * n_dst > j * n_src)


def _reduce_axis(a: np.ndarray, n_dst: int, axis: int, op: np.ufunc) -> np.ndarray:
    """``op`` over each destination texel's overlapping source texels along ``axis``."""
    mask = overlap(a.shape[axis], n_dst)
    out = []
    for j in range(n_dst):
        idx = np.flatnonzero(mask[j])
        assert idx.size and np.all(np.diff(idx) == 1), "footprints are contiguous"
        out.append(op.reduce(np.take(a, idx, axis=axis), axis=axis))
    return np.stack(out, axis=axis)


def footprint_widths(n_src: int, n_dst: int) -> set[int]:
    """How many source texels the destination texels of an axis overlap."""
    return set(overlap(n_src, n_dst).sum(axis=1).tolist())


def build(depth: np.ndarray) -> list[np.ndarray]:
    """Every level as (h, w, 2) float32 (min, max); level 0 is the depth itself."""
    d = np.asarray(depth, dtype=np.float32)
    levels = [np.stack([d, d], axis=-1)]
    for shape in level_shapes(*d.shape)[1:]:
        levels.append(direct_bounds(d, shape))
    return levels


def reduced_bounds(depth: np.ndarray) -> list[np.ndarray]:
    """The levels a plain level-by-level reduction gives (each level over the level above's
    overlapping texels): conservative, but wider than the footprint after odd levels."""
    d = np.asarray(depth, dtype=np.float32)
    lo, hi = d, d
    levels = [np.stack([lo, hi], axis=-1)]
    for h, w in level_shapes(*d.shape)[1:]:
        lo = _reduce_axis(_reduce_axis(lo, w, 1, np.minimum), h, 0, np.minimum)
        hi = _reduce_axis(_reduce_axis(hi, w, 1, np.maximum), h, 0, np.maximum)
        levels.append(np.stack([lo, hi], axis=-1))
    return levels


def direct_bounds(depth: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """(min, max) of the level-0 texels overlapping each texel of a level of ``shape``:
    the tightest values a conservative texel may hold."""
    d = np.asarray(depth, dtype=np.float32)
    lo = _reduce_axis(_reduce_axis(d, shape[1], 1, np.minimum), shape[0], 0, np.minimum)
    hi = _reduce_axis(_reduce_axis(d, shape[1], 1, np.maximum), shape[0], 0, np.maximum)
    return np.stack([lo, hi], axis=-1)


def covered_max(depth: np.ndarray, rect: tuple[float, float, float, float]) -> float | None:
    """Brute force: the farthest level-0 depth among texels whose area overlaps the pixel
    rectangle (x0, y0, x1, y1); None if it covers none."""
    h, w = depth.shape
    x0, y0, x1, y1 = rect
    xs = [x for x in range(w) if x < x1 and x + 1 > x0]
    ys = [y for y in range(h) if y < y1 and y + 1 > y0]
    if not xs or not ys:
        return None
    return float(depth[ys[0] : ys[-1] + 1, xs[0] : xs[-1] + 1].max())


__all__ = [
    "build",
    "covered_max",
    "direct_bounds",
    "footprint_widths",
    "level_shapes",
    "overlap",
    "reduced_bounds",
]


def depth_image(h: int, w: int, seed: int, background: bool) -> np.ndarray:
    """Random depths; with ``background``, about a third cleared to 1.0 in blobs."""
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.0, 1.0, (h, w)).astype(np.float32)
    if background:
        yy, xx = np.mgrid[0:h, 0:w]
        d[np.sin(xx * 0.37 + seed) + np.cos(yy * 0.23) > 0.6] = 1.0
    return d


def random_rects(rng: np.random.Generator, n: int, w: int, h: int) -> np.ndarray:
    """Rectangles of every scale, some partly or wholly off screen, some pixel-aligned."""
    size = np.exp(rng.uniform(np.log(0.2), np.log(max(w, h) * 1.2), (n, 2)))
    x0 = rng.uniform(-0.2 * w, 1.1 * w, n)
    y0 = rng.uniform(-0.2 * h, 1.1 * h, n)
    rects = np.stack([x0, y0, x0 + size[:, 0], y0 + size[:, 1]], axis=1)
    aligned = rng.random(n) < 0.2
    rects[aligned] = np.round(rects[aligned])
    return rects
