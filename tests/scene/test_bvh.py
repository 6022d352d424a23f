"""The host BVH (vkrender.scene.bvh): structure, bounds, and ray casts through it against
brute force over every triangle (both in numpy, written here from the definitions)."""

from __future__ import annotations

import numpy as np
import pytest

from vkrender.scene.bvh import build, world_triangles
from vkrender.scene.geometry import cube, plane, uv_sphere
from vkrender.scene.materials import Material
from vkrender.scene.scene import Scene
from vkrender.scene.transforms import rotate_y, scale, translate


def _scene() -> Scene:
    s = Scene()
    s.add(plane(10.0), Material())
    s.add(uv_sphere(1.0, 24, 12), Material(), translate((0.0, 1.0, 0.0)))
    s.add(uv_sphere(1.0, 24, 12), Material(), translate((2.5, 0.5, 1.0)) @ scale(0.5))
    s.add(cube(1.0), Material(), translate((-2.0, 0.5, -1.0)) @ rotate_y(0.7))
    return s


def _moller(o: np.ndarray, d: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Distance along each ray (R, 3) to each triangle (T, 3, 3), inf where it misses
    (Möller-Trumbore in float64): an (R, T) array."""
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    p = np.cross(d[:, None, :], e2[None])
    det = np.einsum("rtk,tk->rt", p, e1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = o[:, None, :] - v0[None]
        u = np.einsum("rtk,rtk->rt", s, p) * inv
        q = np.cross(s, e1[None])
        v = np.einsum("rtk,rk->rt", q, d) * inv
        t = np.einsum("rtk,tk->rt", q, e2) * inv
    hit = (np.abs(det) > 1e-12) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9)
    return np.where(hit, t, np.inf)


def _box_hit(o: np.ndarray, d: np.ndarray, lo: np.ndarray, hi: np.ndarray, t_max: float) -> bool:
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (lo - o) / d, (hi - o) / d
    tn = np.nanmax(np.minimum(t0, t1))
    tf = np.nanmin(np.maximum(t0, t1))
    return bool(max(tn, 0.0) <= min(tf, t_max) * (1 + 1e-6))


def _traverse(bvh, tri: np.ndarray, o: np.ndarray, d: np.ndarray) -> tuple[float, int]:
    """The nearest hit through the tree with a stack, as the GPU walks it; visits counted."""
    best, visits, stack = np.inf, 0, [0]
    while stack:
        k = stack.pop()
        visits += 1
        if not _box_hit(o, d, bvh.lo[k], bvh.hi[k], best):
            continue
        if bvh.count[k] > 0:
            rows = bvh.order[bvh.first[k] : bvh.first[k] + bvh.count[k]]
            best = min(best, float(_moller(o[None], d[None], tri[rows]).min()))
        else:
            stack += [bvh.first[k], bvh.first[k] + 1]
    return best, visits


def test_every_triangle_in_one_leaf_and_bounds_nest() -> None:
    tri, owner, local = world_triangles(_scene().instances)
    bvh = build(tri)
    assert sorted(bvh.order.tolist()) == list(range(len(tri)))
    leaves = np.flatnonzero(bvh.count > 0)
    covered = np.zeros(len(tri), int)
    for k in leaves:
        covered[bvh.first[k] : bvh.first[k] + bvh.count[k]] += 1
        t = tri[bvh.order[bvh.first[k] : bvh.first[k] + bvh.count[k]]]
        assert np.all(t.min(axis=(0, 1)) >= bvh.lo[k]) and np.all(t.max(axis=(0, 1)) <= bvh.hi[k])
    assert np.all(covered == 1)
    inner = np.flatnonzero(bvh.count == 0)
    for child in (bvh.first[inner], bvh.first[inner] + 1):
        assert np.all(child > inner)  # children after their parent (the GPU relies on it)
        assert np.all(bvh.lo[child] >= bvh.lo[inner]) and np.all(bvh.hi[child] <= bvh.hi[inner])
    assert bvh.count.max() <= 4 and bvh.depth <= 64
    # the instance table: triangle k of instance i is its mesh's triangle local[k]
    counts = [inst.mesh.triangle_count for inst in _scene().instances]
    assert np.bincount(owner).tolist() == counts
    assert local[owner == 3].tolist() == list(range(12))


def test_ray_casts_match_brute_force() -> None:
    tri, _, _ = world_triangles(_scene().instances)
    bvh = build(tri)
    rng = np.random.default_rng(3)
    o = rng.uniform(-4, 4, (300, 3)) + np.array([0.0, 3.0, 0.0])
    d = rng.uniform((-3.0, 0.0, -2.0), (3.0, 2.0, 2.0), (300, 3)) - o  # toward the objects
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    brute = _moller(o, d, tri.astype(np.float64)).min(axis=1)
    visits = []
    for i in range(len(o)):
        t, n = _traverse(bvh, tri.astype(np.float64), o[i], d[i])
        visits.append(n)
        assert t == pytest.approx(brute[i], rel=1e-9) or (np.isinf(t) and np.isinf(brute[i]))
    assert np.isfinite(brute).sum() > 150  # most rays hit something
    # the tree prunes: far fewer nodes visited than the tree holds
    assert np.mean(visits) < 0.1 * bvh.node_count


def test_sah_beats_a_median_split_tree() -> None:
    """The SAH cost (sum of node areas + leaf areas × triangles, over the root's area) is
    below that of a tree splitting every node at its median along x."""
    tri, _, _ = world_triangles(_scene().instances)
    bvh = build(tri)

    def half_area(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        e = hi - lo
        return e[..., 0] * e[..., 1] + e[..., 1] * e[..., 2] + e[..., 2] * e[..., 0]

    area = half_area(bvh.lo, bvh.hi)
    sah = (area[bvh.count == 0].sum() + (area * bvh.count)[bvh.count > 0].sum()) / area[0]

    def median_cost(idx: np.ndarray) -> float:
        t = tri[idx]
        a = float(half_area(t.min(axis=(0, 1)), t.max(axis=(0, 1))))
        if len(idx) <= 4:
            return a * len(idx)
        order = idx[np.argsort(t.mean(axis=1)[:, 0], kind="stable")]
        h = len(idx) // 2
        return a + median_cost(order[:h]) + median_cost(order[h:])

    all_idx = np.arange(len(tri))
    root = float(half_area(tri.min(axis=(0, 1)), tri.max(axis=(0, 1))))
    assert sah < 0.9 * median_cost(all_idx) / root


def test_bad_triangles_refused() -> None:
    with pytest.raises(ValueError, match="non-empty"):
        build(np.zeros((0, 3, 3)))
    bad = np.zeros((2, 3, 3))
    bad[1, 1, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        build(bad)


def test_coincident_triangles_split() -> None:
    """Triangles whose centroids all coincide still make leaves of at most 4."""
    tri = np.repeat(np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], np.float32), 40, axis=0)
    bvh = build(tri)
    assert bvh.count.max() <= 4 and sorted(bvh.order.tolist()) == list(range(40))
