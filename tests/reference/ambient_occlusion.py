"""Reference ambient occlusion by ray casting on the host (docs/ambient_occlusion.md).

AO(x) = (1/π) ∫_Ω V_r(x, ω) (n·ω) dω, V_r = 1 where the ray x + t ω meets no geometry for
0 < t ≤ r: the cosine-weighted fraction of the hemisphere about the normal n that is open
within the radius r. Estimated with a cosine-distributed Hammersley set of directions
(so each ray counts equally), rotated per pixel (Cranley-Patterson) so that the set's
pattern does not repeat across pixels. The scene is given as its primitives, analytic
spheres and triangles (both two-sided for occlusion), so a tessellated sphere's reference
is the sphere itself; surface points come from a primary ray cast through pixel centres.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reference.raycast import camera_rays, ray_sphere
from reference.shading import normalize

Spheres = Sequence[tuple[ArrayLike, float]]  # (centre, radius)


class Surface(NamedTuple):
    """Primary hits: position and unit normal (H, W, 3), NaN on the sky; primitive (H, W),
    -1 on the sky (spheres first, then triangles)."""

    position: NDArray[np.float64]
    normal: NDArray[np.float64]
    primitive: NDArray[np.int64]


def ray_triangles(o: NDArray, d: NDArray, tris: NDArray, t_min: float = 1e-9) -> NDArray:
    """Nearest two-sided hit t of each ray (N, 3) against triangles (T, 3, 3), (N, T); NaN
    where missed (Möller-Trumbore without culling)."""
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    e1, e2 = b - a, c - a
    p = np.cross(d[:, None, :], e2[None])
    det = np.sum(e1[None] * p, axis=-1)
    s = o[:, None, :] - a[None]
    q = np.cross(s, e1[None])
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        u = np.sum(s * p, axis=-1) * inv
        v = np.sum(d[:, None, :] * q, axis=-1) * inv
        t = np.sum(e2[None] * q, axis=-1) * inv
    hit = (np.abs(det) > 1e-12) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > t_min)
    return np.where(hit, t, np.nan)


def primary_surface(
    camera: object, width: int, height: int, spheres: Spheres, triangles: ArrayLike
) -> Surface:
    """What each pixel centre sees: the nearest sphere or triangle (normal toward the eye)."""
    origins, dirs = camera_rays(
        camera.eye,
        camera.target,
        camera.up,
        camera.fov_y_deg,
        width,
        height,  # type: ignore[attr-defined]
    )
    o, d = origins.reshape(-1, 3), dirs.reshape(-1, 3)
    tris = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    hits = [ray_sphere(o, d, c, r) for c, r in spheres]
    if len(tris):
        hits += list(ray_triangles(o, d, tris).T)
    t_all = np.stack(hits, axis=1)
    found = ~np.all(np.isnan(t_all), axis=1)
    prim = np.where(found, np.nanargmin(np.where(found[:, None], t_all, 0.0), axis=1), -1)
    t = np.where(found, t_all[np.arange(len(o)), np.maximum(prim, 0)], np.nan)
    x = o + d * t[:, None]
    n = np.full_like(x, np.nan)
    for k, (c, _) in enumerate(spheres):
        sel = prim == k
        n[sel] = normalize(x[sel] - np.asarray(c, dtype=np.float64))
    for j, tri in enumerate(tris):
        sel = prim == len(spheres) + j
        face = normalize(np.cross(tri[1] - tri[0], tri[2] - tri[0]))
        n[sel] = np.where(np.sum(d[sel] * face, axis=-1, keepdims=True) > 0, -face, face)
    shape = (height, width)
    return Surface(x.reshape(*shape, 3), n.reshape(*shape, 3), prim.reshape(shape))


def _hammersley(count: int) -> NDArray[np.float64]:
    i = np.arange(count, dtype=np.uint64)
    rev = np.zeros(count, dtype=np.uint64)
    for bit in range(32):
        rev |= ((i >> np.uint64(bit)) & np.uint64(1)) << np.uint64(31 - bit)
    return np.stack([(i + 0.5) / count, rev.astype(np.float64) / 2.0**32], axis=1)


def ambient_occlusion(
    points: ArrayLike,
    normals: ArrayLike,
    spheres: Spheres,
    triangles: ArrayLike,
    radius: float,
    rays: int = 256,
    seed: int = 1,
    chunk: int = 1024,
) -> NDArray[np.float64]:
    """AO of each point (N, 3) with unit normal (N, 3): the fraction of ``rays``
    cosine-distributed rays that meet nothing within ``radius``."""
    x = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    n = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    tris = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    rng = np.random.default_rng(seed)
    base = _hammersley(rays)
    out = np.empty(len(x))
    eps = 1e-5 * max(radius, 1.0)
    for start in range(0, len(x), chunk):
        xs, ns = x[start : start + chunk], n[start : start + chunk]
        m = len(xs)
        u = (base[None] + rng.random((m, 1, 2))) % 1.0  # (m, rays, 2)
        r, phi = np.sqrt(u[..., 0]), 2 * np.pi * u[..., 1]
        t0 = normalize(
            np.cross(ns, np.where(np.abs(ns[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]]))
        )
        b0 = np.cross(ns, t0)
        dirs = (
            t0[:, None] * (r * np.cos(phi))[..., None]
            + b0[:, None] * (r * np.sin(phi))[..., None]
            + ns[:, None] * np.sqrt(np.maximum(1 - u[..., 0], 0.0))[..., None]
        )
        origin = np.broadcast_to((xs + ns * eps)[:, None], dirs.shape)
        blocked = np.zeros((m, rays), dtype=bool)
        for c, rad in spheres:
            near = np.linalg.norm(xs - np.asarray(c, dtype=np.float64), axis=1) < rad + radius
            if near.any():
                t = ray_sphere(origin[near], dirs[near], c, rad)
                blocked[near] |= t <= radius
        for tri in tris:
            face = normalize(np.cross(tri[1] - tri[0], tri[2] - tri[0]))
            near = np.abs((xs - tri[0]) @ face) < radius
            if near.any():
                t = ray_triangles(origin[near].reshape(-1, 3), dirs[near].reshape(-1, 3), tri[None])
                blocked[near] |= (t[:, 0] <= radius).reshape(-1, rays)
        out[start : start + m] = 1.0 - blocked.mean(axis=1)
    return out


def scene_triangles(scene: object, skip: Sequence[int] = ()) -> NDArray[np.float64]:
    """The world-space triangles (T, 3, 3) of a scene's instances, but those in ``skip``
    (the tessellated spheres a test gives as analytic ones)."""
    out = []
    for k, inst in enumerate(scene.instances):  # type: ignore[attr-defined]
        if k in skip:
            continue
        p = np.asarray(inst.mesh.positions, dtype=np.float64)
        m = np.asarray(inst.transform, dtype=np.float64)
        world = p @ m[:3, :3].T + m[:3, 3]
        out.append(world[np.asarray(inst.mesh.indices).reshape(-1, 3)])
    return np.concatenate(out) if out else np.zeros((0, 3, 3))
