"""A bounding volume hierarchy over triangles, built on the host with numpy (no Vulkan).

`build` makes a binary BVH by the surface area heuristic over centroid bins (Wald 2007's
binned SAH), one tree level at a time: every node of a level is binned, swept and split by
the same array operations, so the work per level is a handful of passes over the
triangles still in interior nodes, not a Python loop per node. The result is a flat node
array that a GPU walks with a small stack (glsl/lib/bvh.glsl): node k is a leaf holding
triangles ``first .. first + count - 1`` (of the reordered triangles) when ``count > 0``,
else an interior node whose children are nodes ``first`` and ``first + 1``.

`world_triangles` flattens a scene's instances into world-space triangles (each instance's
transform applied once on the host), which is what the tree is built over.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .scene import Instance

BINS = 16
"""Centroid bins per node along its widest axis."""
MAX_LEAF = 4
"""Nodes of at most this many triangles are leaves; larger ones split unless the SAH
finds a leaf cheaper (it never does for more than MAX_LEAF: they always split)."""
TRAVERSAL_COST = 1.0
"""SAH cost of visiting a node, relative to one triangle test."""


@dataclass(frozen=True)
class Bvh:
    """A flattened BVH: ``lo``, ``hi`` (N, 3) float32 node bounds; ``first`` (N,) int32:
    a leaf's first triangle or an interior node's left child (the right is ``first + 1``);
    ``count`` (N,) int32, 0 for interior nodes; ``order`` (T,) int64: triangle k of the
    leaves' ranges is input triangle ``order[k]``."""

    lo: np.ndarray
    hi: np.ndarray
    first: np.ndarray
    count: np.ndarray
    order: np.ndarray
    depth: int = 1
    """The longest root-to-leaf path, in nodes (a traversal stack needs depth - 1 slots)."""

    @property
    def node_count(self) -> int:
        return int(self.lo.shape[0])


def _segments(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Offsets of consecutive segments of ``counts`` elements, and each element's segment."""
    offsets = np.zeros(counts.size, np.int64)
    np.cumsum(counts[:-1], out=offsets[1:])
    owner = np.repeat(np.arange(counts.size), counts)
    return offsets, owner


def _area(box: np.ndarray) -> np.ndarray:
    """Half the surface area of boxes (..., 6) held as (lo, -hi); 0 for empty ones."""
    d = np.maximum(-box[..., 3:] - box[..., :3], 0.0)
    return d[..., 0] * d[..., 1] + d[..., 1] * d[..., 2] + d[..., 2] * d[..., 0]


def build(triangles: np.ndarray, bins: int = BINS, max_leaf: int = MAX_LEAF) -> Bvh:
    """The binned-SAH BVH of ``triangles`` (T, 3, 3): T triangles' three vertices."""
    tri = np.asarray(triangles, dtype=np.float32)
    if tri.ndim != 3 or tri.shape[1:] != (3, 3) or tri.shape[0] == 0:
        raise ValueError(f"triangles must be a non-empty (T, 3, 3) array, got {tri.shape}")
    if not np.all(np.isfinite(tri)):
        raise ValueError("triangles must have finite vertices")
    n = tri.shape[0]
    # The working set: the triangles of the level's interior nodes, node after node.
    w = _work(tri)
    order = np.empty(n, np.int64)
    nodes = _Nodes(2 * n)
    ids = np.zeros(1, np.int64)  # the level's nodes
    starts = np.zeros(1, np.int64)  # their first triangle in `order`
    counts = np.full(1, n, np.int64)
    depth = 0
    while ids.size:
        depth += 1
        level_bins = int(min(bins, max(2, 2 ** np.ceil(np.log2(max(w.shape[0] / ids.size, 1.0))))))
        split, left, boxes, w = _split_level(
            w, counts, starts, level_bins, max_leaf, nodes, ids, order
        )
        nodes.first[ids[~split]] = starts[~split]
        nodes.count[ids[~split]] = counts[~split]
        m = int(split.sum())
        children = nodes.size + 2 * np.arange(m, dtype=np.int64)
        nodes.size += 2 * m
        nodes.first[ids[split]] = children
        s_start, s_count, s_left = starts[split], counts[split], left[split]
        ids = np.stack([children, children + 1], axis=1).reshape(-1)
        starts = np.stack([s_start, s_start + s_left], axis=1).reshape(-1)
        counts = np.stack([s_left, s_count - s_left], axis=1).reshape(-1)
        # Children of at most max_leaf triangles are leaves at once, their bounds the sweep's.
        small = counts <= max_leaf
        box = boxes[split].reshape(-1, 6)[small]
        nodes.lo[ids[small]], nodes.hi[ids[small]] = box[:, :3], -box[:, 3:]
        nodes.first[ids[small]], nodes.count[ids[small]] = starts[small], counts[small]
        ids, starts, counts = ids[~small], starts[~small], counts[~small]
        depth += int(small.any() and not ids.size)
    size = nodes.size
    return Bvh(
        nodes.lo[:size].copy(),
        nodes.hi[:size].copy(),
        nodes.first[:size].copy(),
        nodes.count[:size].copy(),
        order,
        depth,
    )


@dataclass
class _Nodes:
    """The node arrays being filled (``size`` used so far)."""

    capacity: int
    size: int = 1

    def __post_init__(self) -> None:
        self.lo = np.empty((self.capacity, 3), np.float32)
        self.hi = np.empty((self.capacity, 3), np.float32)
        self.first = np.zeros(self.capacity, np.int32)
        self.count = np.zeros(self.capacity, np.int32)


_BOX, _CEN, _TRI = slice(0, 6), slice(6, 9), 9
"""Columns of a working-set row: (lo, -hi) of the triangle's bounds, its centroid, its
input index (as float32 bits). One float32 row, because numpy's ``take`` gathers whole rows
several times faster than it gathers fields one by one."""


def _work(tri: np.ndarray) -> np.ndarray:
    w = np.empty((tri.shape[0], 10), np.float32)
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    w[:, 0:3], w[:, 3:6] = lo, -hi
    w[:, _CEN] = 0.5 * (lo + hi)
    w[:, _TRI] = np.arange(tri.shape[0], dtype=np.int32).view(np.float32)
    return w


def _scatter_min(index: np.ndarray, columns: np.ndarray, size: int) -> np.ndarray:
    """(size, C): the minimum of each column over the rows of each index (+inf where none),
    one unbuffered 1-D ``minimum.at`` a column (faster than a sort and a reduceat)."""
    out = np.full((columns.shape[1], size), np.inf, np.float32)
    for j in range(columns.shape[1]):
        np.minimum.at(out[j], index, columns[:, j])
    return out.T


def _sweep(b: np.ndarray, op: np.ufunc) -> np.ndarray:
    """Running ``op`` over the first axis of (bins, m, 6) (a loop over bins: each step one
    contiguous operation, faster than ``accumulate`` over a short middle axis)."""
    out = b.copy()
    for j in range(1, b.shape[0]):
        op(out[j - 1], b[j], out=out[j])
    return out


def _bin(
    w: np.ndarray, counts: np.ndarray, owner: np.ndarray, offsets: np.ndarray, bins: int
) -> np.ndarray:
    """Each working-set triangle's centroid bin along its node's widest centroid axis; a
    node whose centroids coincide splits in half by position (bins 0 and bins - 1)."""
    m = counts.size
    cen = w[:, _CEN]
    if m > 1:  # each node's triangles are contiguous: a reduction per segment
        cmin = np.stack([np.minimum.reduceat(cen[:, j], offsets) for j in range(3)], axis=1)
        cmax = np.stack([np.maximum.reduceat(cen[:, j], offsets) for j in range(3)], axis=1)
    else:
        cmin, cmax = cen.min(axis=0)[None], cen.max(axis=0)[None]
    extent = cmax - cmin
    axis = np.argmax(extent, axis=1)
    width = extent[np.arange(m), axis]
    degenerate = width <= 1e-7 * np.maximum(1.0, np.abs(cmax).max(axis=1))
    scale = np.where(degenerate, 0.0, bins / np.where(degenerate, 1.0, width)).astype(np.float32)
    if m == 1:
        v = (w[:, 6 + axis[0]] - cmin[0, axis[0]]) * scale[0]
    else:
        a = axis[owner]
        ca = cen[np.arange(owner.size), a]
        v = (ca - cmin.ravel()[3 * owner + a]) * scale[owner]
    b = np.minimum(v.astype(np.int64), bins - 1)
    if degenerate.any():
        half = 2 * (np.arange(owner.size) - offsets[owner]) >= counts[owner]
        b = np.where(degenerate[owner], np.where(half, bins - 1, 0), b)
    return b


def _split_level(
    w: np.ndarray,
    counts: np.ndarray,
    starts: np.ndarray,
    bins: int,
    max_leaf: int,
    nodes: _Nodes,
    ids: np.ndarray,
    order: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Bin, sweep and split every node of a level: stores the nodes' bounds, writes into
    ``order`` the triangles of the nodes that stay leaves and of the children that become
    leaves (at most ``max_leaf`` triangles), and returns which nodes split, how many
    triangles go left, the children's bounds (m, 2, 6) and the next working set (the other
    children's triangles, each node's left child first)."""
    m = counts.size
    offsets, owner = _segments(counts)
    b = _bin(w, counts, owner, offsets, bins)
    key = owner * bins + b
    box = _scatter_min(key, w[:, _BOX], m * bins)
    box = np.ascontiguousarray(box.reshape(m, bins, 6).transpose(1, 0, 2))
    left_box = _sweep(box, np.minimum)
    right_box = _sweep(box[::-1], np.minimum)[::-1]
    nodes.lo[ids], nodes.hi[ids] = left_box[-1, :, :3], -left_box[-1, :, 3:]
    bcount = np.bincount(key, minlength=m * bins).reshape(m, bins).T
    nl = np.cumsum(bcount, axis=0)[:-1]
    nr = counts[None, :] - nl
    cost = _area(left_box[:-1]) * nl + _area(right_box[1:]) * nr
    cost = np.where((nl > 0) & (nr > 0), cost, np.inf)
    best = np.argmin(cost, axis=0)
    col = np.arange(m)
    parent = _area(left_box[-1])
    split = (counts > max_leaf) | (TRAVERSAL_COST * parent + cost[best, col] < parent * counts)
    split &= counts > 1
    left = nl[best, col]
    children = np.stack([left_box[best, col], right_box[best + 1, col]], axis=1)
    # A stable partition of each node: left triangles (bin <= best) first.
    goes_left = b <= best[owner]
    lc = np.cumsum(goes_left)
    before = np.r_[0, lc][offsets]  # left triangles before each node
    pos = np.arange(owner.size) - offsets[owner]
    rank_left = lc - 1 - before[owner]
    rank_right = pos - (lc - before[owner])
    dest = offsets[owner] + np.where(goes_left, rank_left, left[owner] + rank_right)
    gather = np.empty_like(dest)
    gather[dest] = np.arange(dest.size)
    # Destinations keep their node: position p of a node is its left child's when p < left.
    child_count = np.where(pos < left[owner], left[owner], counts[owner] - left[owner])
    stays = split[owner] & (child_count > max_leaf)
    out = ~stays
    order[starts[owner[out]] + pos[out]] = w[gather[out], _TRI].view(np.int32)
    return split, left, children, np.take(w, gather[stays], axis=0)


def world_triangles(instances: Sequence[Instance]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every instance's triangles in world space: positions (T, 3, 3) float32, the
    instance index (T,) and the triangle's index in its mesh (T,)."""
    tris, owners, locals_ = [], [], []
    for k, inst in enumerate(instances):
        mesh = inst.mesh
        p = mesh.positions.astype(np.float64) @ inst.transform[:3, :3].T + inst.transform[:3, 3]
        tris.append(p.astype(np.float32)[mesh.indices])
        owners.append(np.full(mesh.triangle_count, k, np.int32))
        locals_.append(np.arange(mesh.triangle_count, dtype=np.int32))
    return np.concatenate(tris), np.concatenate(owners), np.concatenate(locals_)
