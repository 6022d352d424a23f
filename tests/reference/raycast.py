"""Reference ray generation, ray intersection and ray-cast rendering matching vkrender's
conventions.

Conventions: right-handed world, +Y up; the camera looks along forward = normalize(target - eye)
(view-space -Z); vertical field of view fov_y and aspect W/H; image row 0 is the top; the point at
pixel offset (ox, oy) of pixel (x, y) has NDC ((x+ox)/W*2-1, (y+oy)/H*2-1), NDC y = -1 being the
top.
Stored depth: z_ndc = f (d - n) / (d (f - n)) with d the distance along forward.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from reference import brdf as ref_brdf
from reference.shading import Light, normalize, shade

LECTURE_MODEL = "blinn_phong_normalized"

PIXEL_CORNERS: tuple[tuple[float, float], ...] = ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0))


class MeshRender(NamedTuple):
    """Result of render_reference: linear RGB (H, W, 3) NaN outside, tri_index (H, W) -1 outside,
    barycentrics (H, W, 3) NaN outside."""

    color: NDArray[np.float64]
    tri_index: NDArray[np.int64]
    barycentrics: NDArray[np.float64]


class SphereRender(NamedTuple):
    """Result of sphere_reference: linear RGB (H, W, 3) NaN outside, inside_mask (H, W) True where
    all 4 pixel corners hit."""

    color: NDArray[np.float64]
    inside_mask: NDArray[np.bool_]


def camera_view(camera: Any, width: int, height: int) -> dict[str, Any]:
    """The view keywords of render_reference / sphere_reference (eye, target, up, fov_y_deg,
    width, height) read from a camera-like object, so a test passes its Camera once."""
    return {
        "eye": camera.eye,
        "target": camera.target,
        "up": camera.up,
        "fov_y_deg": camera.fov_y_deg,
        "width": width,
        "height": height,
    }


def model_shader(
    model: str,
    params: Mapping[str, ArrayLike] | None,
    kd: ArrayLike | None,
    f0: ArrayLike | None,
    shininess: float | None,
    lights: Sequence[Light],
    ambient: ArrayLike,
) -> Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]:
    """shade(x, n, v) for one material: the lecture model from kd/f0/shininess, or ``model`` of
    reference.brdf with ``params`` (its keyword arguments; ambient factor k_a = its k_d)."""
    if model == LECTURE_MODEL and params is None:
        return lambda x, n, v: shade(x, n, v, kd, f0, shininess, lights, ambient)
    if model not in ref_brdf.MODELS:
        raise ValueError(f"unknown model {model!r}")
    p = dict(params or {})
    ka = ref_brdf.diffuse_albedo(model, **p)

    def f_r(
        n: NDArray[np.float64], l: NDArray[np.float64], v: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        return ref_brdf.MODELS[model](n, l, v, **p)

    return lambda x, n, v: shade(x, n, v, ka, 0.0, 0.0, lights, ambient, brdf=f_r)


def camera_basis(
    eye: ArrayLike, target: ArrayLike, up: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(forward, right, true_up): forward = normalize(target-eye), right = normalize(forward x up),
    true_up = right x forward."""
    eye = np.asarray(eye, dtype=np.float64)
    forward = normalize(np.asarray(target, dtype=np.float64) - eye)
    right = normalize(np.cross(forward, np.asarray(up, dtype=np.float64)))
    true_up = np.cross(right, forward)
    return forward, right, true_up


def camera_rays(
    eye: ArrayLike,
    target: ArrayLike,
    up: ArrayLike,
    fov_y_deg: float,
    width: int,
    height: int,
    offsets: tuple[float, float] = (0.5, 0.5),
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Pinhole rays:
    dir = normalize(forward + ndc_x tan(fov/2) aspect right - ndc_y tan(fov/2) true_up).

    Returns origins (H, W, 3) (all equal to eye) and unit directions (H, W, 3); ``offsets`` is the
    position inside each pixel, (0.5, 0.5) being the centre and (0, 0) the top-left corner.
    """
    forward, right, true_up = camera_basis(eye, target, up)
    tan_half = np.tan(np.radians(float(fov_y_deg)) / 2.0)
    aspect = width / height
    ndc_x = (np.arange(width, dtype=np.float64) + offsets[0]) / width * 2.0 - 1.0
    ndc_y = (np.arange(height, dtype=np.float64) + offsets[1]) / height * 2.0 - 1.0
    sx = (ndc_x * tan_half * aspect)[None, :, None]
    sy = (ndc_y * tan_half)[:, None, None]
    dirs = normalize(forward + sx * right - sy * true_up)
    origins = np.broadcast_to(np.asarray(eye, dtype=np.float64), dirs.shape).copy()
    return origins, dirs


def ray_sphere(
    o: ArrayLike, d: ArrayLike, centre: ArrayLike, radius: float, t_min: float = 1e-9
) -> NDArray[np.float64]:
    """Nearest root t > t_min of |o + t d - c|^2 = r^2 (stable quadratic formula); NaN where
    missed."""
    o = np.asarray(o, dtype=np.float64)
    d = np.asarray(d, dtype=np.float64)
    oc = o - np.asarray(centre, dtype=np.float64)
    a = np.sum(d * d, axis=-1)
    b = np.sum(d * oc, axis=-1)
    c = np.sum(oc * oc, axis=-1) - float(radius) ** 2
    disc = b * b - a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    q = -(b + np.copysign(root, b))
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = q / a
        tb = np.where(q != 0.0, c / q, ta)
    t_near = np.minimum(ta, tb)
    t_far = np.maximum(ta, tb)
    t = np.where(t_near > t_min, t_near, np.where(t_far > t_min, t_far, np.nan))
    return np.where(disc >= 0.0, t, np.nan)


def ray_plane(
    o: ArrayLike, d: ArrayLike, point: ArrayLike, normal: ArrayLike, t_min: float = 1e-9
) -> NDArray[np.float64]:
    """Two-sided plane hit t = (p - o).n / (d.n); NaN where parallel or t <= t_min."""
    o = np.asarray(o, dtype=np.float64)
    d = np.asarray(d, dtype=np.float64)
    nrm = np.asarray(normal, dtype=np.float64)
    denom = np.sum(d * nrm, axis=-1)
    num = np.sum((np.asarray(point, dtype=np.float64) - o) * nrm, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num / denom
    return np.where((denom != 0.0) & (t > t_min), t, np.nan)


def _moller_trumbore(
    o: NDArray[np.float64],
    d: NDArray[np.float64],
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    c: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Textbook Möller-Trumbore for paired rays/triangles: (det, t, u, v) with det = e1.(d x e2)."""
    e1 = b - a
    e2 = c - a
    pvec = np.cross(d, e2)
    det = np.sum(e1 * pvec, axis=-1)
    tvec = o - a
    qvec = np.cross(tvec, e1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        u = np.sum(tvec * pvec, axis=-1) * inv
        v = np.sum(d * qvec, axis=-1) * inv
        t = np.sum(e2 * qvec, axis=-1) * inv
    return det, t, u, v


def ray_mesh(
    o: ArrayLike,
    d: ArrayLike,
    positions: ArrayLike,
    indices: ArrayLike,
    chunk: int = 1 << 16,
    t_min: float = 1e-9,
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """Nearest front-face hit by Möller-Trumbore with back faces culled
    (front: dot(d, AB x AC) < 0).

    o, d: (..., 3), broadcast together. positions (V, 3), indices (T, 3) or flat (3T,). Returns
    t (...) NaN on miss, tri_index (...) -1 on miss, barycentrics (..., 3) = (1-u-v, u, v) for
    vertices (A, B, C), NaN on miss. Edges count as inside. Candidate selection uses the
    Möller-Trumbore triple products expanded into matrix products over blocks of at most
    ``chunk`` ray-triangle pairs; the returned t and barycentrics are recomputed with the
    textbook formulas for the selected triangle.
    """
    o = np.asarray(o, dtype=np.float64)
    d = np.asarray(d, dtype=np.float64)
    shape = np.broadcast_shapes(o.shape, d.shape)[:-1]
    o_flat = np.broadcast_to(o, shape + (3,)).reshape(-1, 3)
    d_flat = np.broadcast_to(d, shape + (3,)).reshape(-1, 3)
    pos = np.asarray(positions, dtype=np.float64)
    tris = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    n_rays = o_flat.shape[0]
    best_t = np.full(n_rays, np.inf)
    best_tri = np.full(n_rays, -1, dtype=np.int64)
    if tris.shape[0] > 0 and n_rays > 0:
        a, b, c = pos[tris[:, 0]], pos[tris[:, 1]], pos[tris[:, 2]]
        e1 = b - a
        e2 = c - a
        face = np.cross(e1, e2)
        e2_x_a_t = np.cross(e2, a).T
        a_x_e1_t = np.cross(a, e1).T
        e1_t = e1.T
        e2_t = e2.T
        face_t = face.T
        a_dot_face = np.sum(a * face, axis=-1)
        rows = max(1, chunk // tris.shape[0])
        for start in range(0, n_rays, rows):
            oc = o_flat[start : start + rows]
            dc = d_flat[start : start + rows]
            o_x_d = np.cross(oc, dc)
            det = -(dc @ face_t)
            u_num = o_x_d @ e2_t - dc @ e2_x_a_t
            v_num = -(o_x_d @ e1_t) - dc @ a_x_e1_t
            t_num = oc @ face_t - a_dot_face
            hit = (
                (det > 0.0)
                & (u_num >= 0.0)
                & (v_num >= 0.0)
                & (u_num + v_num <= det)
                & (t_num > t_min * det)
            )
            with np.errstate(divide="ignore", invalid="ignore"):
                t_all = np.where(hit, t_num / det, np.inf)
            nearest = np.argmin(t_all, axis=1)
            t_near = t_all[np.arange(t_all.shape[0]), nearest]
            found = np.isfinite(t_near)
            best_t[start : start + rows] = t_near
            best_tri[start : start + rows] = np.where(found, nearest, -1)
    t_out = np.full(n_rays, np.nan)
    bary = np.full((n_rays, 3), np.nan)
    hit_rays = np.nonzero(best_tri >= 0)[0]
    if hit_rays.size:
        sel = tris[best_tri[hit_rays]]
        _, t_mt, u, v = _moller_trumbore(
            o_flat[hit_rays], d_flat[hit_rays], pos[sel[:, 0]], pos[sel[:, 1]], pos[sel[:, 2]]
        )
        t_out[hit_rays] = t_mt
        bary[hit_rays] = np.stack([1.0 - u - v, u, v], axis=-1)
    return t_out.reshape(shape), best_tri.reshape(shape), bary.reshape(shape + (3,))


def depth_ndc(
    t: ArrayLike, dirs: ArrayLike, eye: ArrayLike, target: ArrayLike, near: float, far: float
) -> NDArray[np.float64]:
    """Renderer depth z_ndc = f (d - n) / (d (f - n)) with d = t * dot(dir, forward); NaN where t is
    NaN."""
    forward = normalize(np.asarray(target, dtype=np.float64) - np.asarray(eye, dtype=np.float64))
    dist = np.asarray(t, dtype=np.float64) * np.sum(
        np.asarray(dirs, dtype=np.float64) * forward, axis=-1
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        return far * (dist - near) / (dist * (far - near))


def render_reference(
    positions: ArrayLike,
    normals: ArrayLike,
    indices: ArrayLike,
    *,
    eye: ArrayLike,
    target: ArrayLike,
    up: ArrayLike,
    fov_y_deg: float,
    width: int,
    height: int,
    kd: ArrayLike | None = None,
    f0: ArrayLike | None = None,
    shininess: float | None = None,
    lights: Sequence[Light],
    ambient: ArrayLike = (0.0, 0.0, 0.0),
    shading: Literal["flat", "gouraud", "phong"] = "phong",
    offsets: tuple[float, float] = (0.5, 0.5),
    chunk: int = 1 << 16,
    model: str = LECTURE_MODEL,
    params: Mapping[str, ArrayLike] | None = None,
) -> MeshRender:
    """Ray-cast a world-space mesh with one material and shade it.

    The material is the lecture model's kd/f0/shininess, or BRDF ``model`` of reference.brdf
    with keyword ``params`` (see model_shader).

    phong: n = normalize(sum b_k n_k), x = hit point, v = -dir, lit per pixel.
    gouraud: lit at each vertex (vertex position, normalize(vertex normal),
    v = normalize(eye - vertex)),
    colours interpolated with the world-space barycentrics (= perspective-correct interpolation).
    flat: lit once per triangle at its centroid with normal normalize(AB x AC),
    v = normalize(eye - centroid).
    """
    pos = np.asarray(positions, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    tris = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    eye_v = np.asarray(eye, dtype=np.float64)
    origins, dirs = camera_rays(eye_v, target, up, fov_y_deg, width, height, offsets)
    shade_at = model_shader(model, params, kd, f0, shininess, lights, ambient)
    t, tri, bary = ray_mesh(origins, dirs, pos, tris, chunk=chunk)
    color = np.full((height, width, 3), np.nan)
    hit = tri >= 0
    if np.any(hit):
        corner = tris[tri[hit]]
        b = bary[hit]
        if shading == "phong":
            x = origins[hit] + t[hit][:, None] * dirs[hit]
            n_interp = normalize(np.einsum("pk,pkc->pc", b, nrm[corner]))
            color[hit] = shade_at(x, n_interp, -dirs[hit])
        elif shading == "gouraud":
            vertex_color = shade_at(pos, normalize(nrm), normalize(eye_v - pos))
            color[hit] = np.einsum("pk,pkc->pc", b, vertex_color[corner])
        elif shading == "flat":
            a, bb, c = pos[tris[:, 0]], pos[tris[:, 1]], pos[tris[:, 2]]
            centroid = (a + bb + c) / 3.0
            face_n = normalize(np.cross(bb - a, c - a))
            face_color = shade_at(centroid, face_n, normalize(eye_v - centroid))
            color[hit] = face_color[tri[hit]]
        else:
            raise ValueError(f"unknown shading mode {shading!r}")
    elif shading not in ("flat", "gouraud", "phong"):
        raise ValueError(f"unknown shading mode {shading!r}")
    return MeshRender(color, tri, bary)


def sphere_reference(
    centre: ArrayLike,
    radius: float,
    *,
    eye: ArrayLike,
    target: ArrayLike,
    up: ArrayLike,
    fov_y_deg: float,
    width: int,
    height: int,
    kd: ArrayLike | None = None,
    f0: ArrayLike | None = None,
    shininess: float | None = None,
    lights: Sequence[Light],
    ambient: ArrayLike = (0.0, 0.0, 0.0),
    model: str = LECTURE_MODEL,
    params: Mapping[str, ArrayLike] | None = None,
) -> SphereRender:
    """Analytic ray-cast of an exact sphere, n = (x - c) / r, v = -dir, Phong (per-pixel) lighting.

    inside_mask is True where the rays through all four pixel corners also hit the sphere.
    The material is as in render_reference (lecture model, or ``model`` with ``params``).
    """
    shade_at = model_shader(model, params, kd, f0, shininess, lights, ambient)
    c = np.asarray(centre, dtype=np.float64)
    origins, dirs = camera_rays(eye, target, up, fov_y_deg, width, height)
    t = ray_sphere(origins, dirs, c, radius)
    hit = np.isfinite(t)
    color = np.full((height, width, 3), np.nan)
    if np.any(hit):
        x = origins[hit] + t[hit][:, None] * dirs[hit]
        color[hit] = shade_at(x, (x - c) / float(radius), -dirs[hit])
    inside = hit.copy()
    for corner in PIXEL_CORNERS:
        o_c, d_c = camera_rays(eye, target, up, fov_y_deg, width, height, corner)
        inside &= np.isfinite(ray_sphere(o_c, d_c, c, radius))
    return SphereRender(color, inside)


def interior(hit: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Pixels whose 8 neighbours' centres also hit (away from the silhouette)."""
    out = hit.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            out &= np.roll(np.roll(hit, dy, 0), dx, 1)
    return out
