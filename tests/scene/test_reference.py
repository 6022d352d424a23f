"""Sanity tests of the numpy reference implementations in tests/reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reference.color import encode_srgb8, linear_to_srgb, srgb_to_linear
from reference.raycast import (
    camera_basis,
    camera_rays,
    depth_ndc,
    ray_mesh,
    ray_plane,
    ray_sphere,
    render_reference,
    sphere_reference,
)
from reference.shading import (
    DirectionalLight,
    PointLight,
    SpotLight,
    kn_blinn_phong,
    schlick,
    shade,
)

QUAD_POSITIONS = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
QUAD_INDICES = np.array([[0, 1, 2], [0, 2, 3]])


def uv_sphere(
    n_lon: int, n_lat: int, radius: float = 1.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """UV sphere centred at the origin, CCW seen from outside: (positions, unit normals,
    indices)."""
    theta = np.linspace(0.0, np.pi, n_lat + 1)
    phi = np.linspace(0.0, 2.0 * np.pi, n_lon + 1)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    normals = np.stack(
        [np.sin(th) * np.cos(ph), np.cos(th), -np.sin(th) * np.sin(ph)], axis=-1
    ).reshape(-1, 3)
    tris = []
    for i in range(n_lat):
        for j in range(n_lon):
            a = i * (n_lon + 1) + j
            c = a + n_lon + 1
            tris += [[a, c, a + 1], [a + 1, c, c + 1]]
    return radius * normals, normals, np.array(tris)


# ---------------------------------------------------------------- colour


def test_srgb_round_trip() -> None:
    x = np.linspace(0.0, 1.0, 10001)
    np.testing.assert_allclose(srgb_to_linear(linear_to_srgb(x)), x, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(linear_to_srgb(srgb_to_linear(x)), x, rtol=1e-12, atol=1e-15)


def test_srgb_branches_continuous_at_thresholds() -> None:
    eps = 1e-12
    enc = linear_to_srgb([0.0031308 - eps, 0.0031308, 0.0031308 + eps])
    assert abs(enc[2] - enc[0]) < 1e-6
    dec = srgb_to_linear([0.04045 - eps, 0.04045, 0.04045 + eps])
    assert abs(dec[2] - dec[0]) < 1e-8
    assert linear_to_srgb(0.0031308) == pytest.approx(12.92 * 0.0031308, rel=1e-15)
    assert srgb_to_linear(0.04045) == pytest.approx(0.04045 / 12.92, rel=1e-15)
    assert linear_to_srgb(1.0) == pytest.approx(1.0, abs=1e-15)
    assert srgb_to_linear(1.0) == pytest.approx(1.0, abs=1e-15)


def test_encode_srgb8_known_values() -> None:
    out = encode_srgb8([-1.0, 0.0, 0.5, 1.0, 3.0])
    assert out.dtype == np.uint8
    # 0.5 linear -> 0.7353569831 sRGB -> 187.516 -> 188.
    assert out.tolist() == [0, 0, 188, 255, 255]
    codes = np.arange(256)
    assert np.array_equal(encode_srgb8(srgb_to_linear(codes / 255.0)), codes)
    # Rounding boundary between codes 128 and 129 lies at sRGB value 128.5 / 255.
    assert encode_srgb8(srgb_to_linear(128.5 / 255.0 - 1e-9)) == 128
    assert encode_srgb8(srgb_to_linear(128.5 / 255.0 + 1e-9)) == 129


# ---------------------------------------------------------------- shading


def test_white_lambert_point_light_pi_cancels() -> None:
    kd = np.array([0.25, 0.5, 1.0])
    x = np.zeros((1, 3))
    n = np.array([[0.0, 0.0, 1.0]])
    light = PointLight(position=(0.0, 0.0, 1.0), radiance=(1.0, 1.0, 1.0))
    out = shade(x, n, n, kd, 0.0, 64.0, [light], ambient=(0.0, 0.0, 0.0))
    np.testing.assert_allclose(out[0], kd, rtol=1e-15)


def test_kn_blinn_phong_s64_hand_value() -> None:
    # (64 + 2)(64 + 4) / (8 pi (2^-32 + 64)) = 4488 / (512.0000000018626 pi)
    assert float(kn_blinn_phong(64.0)) == pytest.approx(2.7901850960696395, rel=1e-14)
    assert float(kn_blinn_phong(0.0)) == pytest.approx(8.0 / (8.0 * np.pi), rel=1e-15)


def test_schlick_endpoints_and_clamp() -> None:
    f0 = np.array([0.04, 0.5, 1.0])
    np.testing.assert_allclose(schlick(f0, 1.0), f0)
    np.testing.assert_allclose(schlick(f0, 0.0), 1.0)
    np.testing.assert_allclose(schlick(f0, -0.3), 1.0)
    np.testing.assert_allclose(schlick(0.04, 0.5), 0.04 + 0.96 * 0.5**5)


def test_specular_peak_value() -> None:
    # v = l = n: h = n, F = F0, so L = (kd/pi + kn F0) pi L_i / d^2.
    kd, f0, s, d = np.array([0.3, 0.2, 0.1]), np.array([0.04, 0.05, 0.06]), 32.0, 2.0
    n = np.array([0.0, 1.0, 0.0])
    light = PointLight(position=(0.0, d, 0.0), radiance=(2.0, 1.0, 0.5))
    out = shade(np.zeros(3), n, n, kd, f0, s, [light])
    expected = (kd / np.pi + kn_blinn_phong(s) * f0) * np.pi * np.array([2.0, 1.0, 0.5]) / d**2
    np.testing.assert_allclose(out, expected, rtol=1e-14)


def test_light_kinds_and_ambient() -> None:
    kd = np.array([0.8, 0.6, 0.4])
    x = np.zeros((4, 3))
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    v = n
    tilt = np.radians(60.0)
    sun = DirectionalLight(direction=(np.sin(tilt), 0.0, -np.cos(tilt)), radiance=(1.0, 1.0, 1.0))
    out = shade(x, n, v, kd, 0.0, 1e6, [sun], ambient=(0.1, 0.2, 0.3))
    np.testing.assert_allclose(
        out, np.broadcast_to(kd * np.array([0.1, 0.2, 0.3]) + kd * 0.5, (4, 3)), atol=1e-12
    )

    pos = (0.0, 0.0, 2.0)
    point = shade(x, n, v, kd, 0.0, 1e6, [PointLight(pos, (1.0, 1.0, 1.0))])
    np.testing.assert_allclose(point, np.broadcast_to(kd / 4.0, (4, 3)), atol=1e-12)
    ranged = shade(x, n, v, kd, 0.0, 1e6, [PointLight(pos, (1.0, 1.0, 1.0), range=4.0)])
    np.testing.assert_allclose(ranged, point * (1.0 - 0.5**4) ** 2, atol=1e-12)
    at_range = shade(x, n, v, kd, 0.0, 1e6, [PointLight(pos, (1.0, 1.0, 1.0), range=2.0)])
    np.testing.assert_allclose(at_range, 0.0, atol=1e-15)

    # Spot at (0,0,2) aimed along -z: points at angle 0, inside the inner cone, halfway, outside.
    angles = np.radians([0.0, 10.0, 25.0, 40.0])
    xs = np.stack([2.0 * np.tan(angles), np.zeros(4), np.zeros(4)], axis=-1)
    cos_inner, cos_outer = math.cos(math.radians(20.0)), math.cos(math.radians(30.0))
    spot = SpotLight(pos, (0.0, 0.0, -1.0), (1.0, 1.0, 1.0), cos_inner, cos_outer)
    point_ref = shade(xs, n, v, kd, 0.0, 1e6, [PointLight(pos, (1.0, 1.0, 1.0))])
    spot_out = shade(xs, n, v, kd, 0.0, 1e6, [spot])
    t = np.clip((np.cos(angles) - cos_outer) / (cos_inner - cos_outer), 0.0, 1.0)
    np.testing.assert_allclose(t[:2], 1.0)
    assert 0.0 < t[2] < 1.0 and t[3] == 0.0
    np.testing.assert_allclose(spot_out, point_ref * (t * t)[:, None], atol=1e-12)


def test_light_from_behind_contributes_nothing() -> None:
    sun = DirectionalLight(direction=(0.0, 0.0, 1.0), radiance=(5.0, 5.0, 5.0))
    n = np.array([[0.0, 0.0, 1.0]])
    out = shade(np.zeros((1, 3)), n, n, (1.0, 1.0, 1.0), 0.5, 16.0, [sun], ambient=(0.1, 0.1, 0.1))
    np.testing.assert_allclose(out, 0.1)


def test_shininess_per_point_broadcast() -> None:
    x = np.zeros((2, 3))
    n = np.tile([0.0, 0.0, 1.0], (2, 1))
    v = np.tile(np.array([0.0, np.sin(0.3), np.cos(0.3)]), (2, 1))
    sun = DirectionalLight(direction=(0.0, 0.0, -1.0), radiance=(1.0, 1.0, 1.0))
    both = shade(x, n, v, (0.5, 0.5, 0.5), 0.04, np.array([8.0, 64.0]), [sun])
    for i, s in enumerate((8.0, 64.0)):
        np.testing.assert_allclose(
            both[i], shade(x[i], n[i], v[i], (0.5, 0.5, 0.5), 0.04, s, [sun])
        )


# ---------------------------------------------------------------- camera


EYE = np.array([1.0, 2.0, 5.0])
TARGET = np.array([0.0, 0.5, 0.0])
UP = np.array([0.0, 1.0, 0.0])


def test_camera_basis_right_handed() -> None:
    forward, right, true_up = camera_basis(EYE, TARGET, UP)
    np.testing.assert_allclose(np.cross(right, true_up), -forward, atol=1e-15)
    assert true_up[1] > 0.0
    f2, r2, u2 = camera_basis((0, 0, 0), (0, 0, -1), UP)
    np.testing.assert_allclose([f2, r2, u2], [[0, 0, -1], [1, 0, 0], [0, 1, 0]], atol=1e-15)


def test_centre_ray_along_forward() -> None:
    forward, right, true_up = camera_basis(EYE, TARGET, UP)
    origins, dirs = camera_rays(EYE, TARGET, UP, 50.0, 5, 3)
    np.testing.assert_allclose(origins, np.broadcast_to(EYE, (3, 5, 3)))
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=-1), 1.0, atol=1e-15)
    np.testing.assert_allclose(dirs[1, 2], forward, atol=1e-15)
    _, corner = camera_rays(EYE, TARGET, UP, 50.0, 8, 6, offsets=(0.0, 0.0))
    np.testing.assert_allclose(corner[3, 4], forward, atol=1e-15)


def test_row0_up_and_last_column_right() -> None:
    forward, right, true_up = camera_basis(EYE, TARGET, UP)
    _, dirs = camera_rays(EYE, TARGET, UP, 50.0, 7, 5)
    assert dirs[0, 3] @ true_up > 0.0 and dirs[0, 3] @ UP > dirs[2, 3] @ UP
    assert dirs[4, 3] @ true_up < 0.0
    assert dirs[2, 6] @ right > 0.0 and dirs[2, 0] @ right < 0.0


def test_image_edges_span_fov() -> None:
    fov, w, h = 60.0, 8, 4
    forward, right, true_up = camera_basis(EYE, TARGET, UP)
    _, top = camera_rays(EYE, TARGET, UP, fov, w, h, offsets=(0.0, 0.0))
    angle = np.degrees(np.arccos(top[0, w // 2] @ forward))
    assert angle == pytest.approx(fov / 2.0, abs=1e-12)
    tan_h = np.tan(np.radians(fov / 2.0)) * w / h
    left = top[h // 2, 0]
    assert np.arctan2(-(left @ right), left @ forward) == pytest.approx(np.arctan(tan_h), abs=1e-12)


# ---------------------------------------------------------------- intersections


def test_ray_sphere_analytic() -> None:
    o = np.array(
        [[0.0, 0.0, 5.0], [0.6, 0.0, 5.0], [2.0, 0.0, 5.0], [0.0, 0.0, 0.0], [0.0, 0.0, -5.0]]
    )
    d = np.tile([0.0, 0.0, -1.0], (5, 1))
    t = ray_sphere(o, d, (0.0, 0.0, 0.0), 1.0)
    np.testing.assert_allclose(t[:2], [4.0, 5.0 - math.sqrt(1.0 - 0.36)], rtol=1e-15)
    assert np.isnan(t[2])
    assert t[3] == pytest.approx(1.0)
    assert np.isnan(t[4])
    rng = np.random.default_rng(1)
    dirs = rng.normal(size=(1000, 3))
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    origin = np.array([0.3, -0.2, 4.0])
    t = ray_sphere(origin, dirs, (0.1, 0.2, -0.3), 1.5)
    hit = np.isfinite(t)
    assert 0 < hit.sum() < 1000
    p = origin + t[hit, None] * dirs[hit]
    np.testing.assert_allclose(np.linalg.norm(p - [0.1, 0.2, -0.3], axis=-1), 1.5, rtol=1e-12)


def test_ray_mesh_quad_matches_plane() -> None:
    rng = np.random.default_rng(2)
    aim = np.concatenate([rng.uniform(-0.5, 1.5, size=(2000, 2)), np.zeros((2000, 1))], axis=1)
    origin = np.array([0.3, 0.4, 2.0])
    dirs = aim - origin
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    t, tri, bary = ray_mesh(origin, dirs, QUAD_POSITIONS, QUAD_INDICES)
    t_plane = ray_plane(origin, dirs, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    inside = np.all((aim[:, :2] >= 0.0) & (aim[:, :2] <= 1.0), axis=1)
    assert np.array_equal(tri >= 0, inside)
    np.testing.assert_allclose(t[inside], t_plane[inside], rtol=1e-12)
    assert np.all(np.isnan(t[~inside])) and np.all(np.isnan(bary[~inside]))
    np.testing.assert_allclose(bary[inside].sum(axis=-1), 1.0, atol=1e-14)
    assert np.all(bary[inside] >= -1e-12)
    corners = QUAD_POSITIONS[QUAD_INDICES[tri[inside]]]
    np.testing.assert_allclose(
        np.einsum("rk,rkc->rc", bary[inside], corners), aim[inside], atol=1e-12
    )
    off_diagonal = np.abs(aim[inside, 0] - aim[inside, 1]) > 1e-9
    expected_tri = np.where(aim[inside, 1] < aim[inside, 0], 0, 1)
    assert np.array_equal(tri[inside][off_diagonal], expected_tri[off_diagonal])


def test_ray_mesh_vertex_barycentrics() -> None:
    t, tri, bary = ray_mesh(
        [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0]],
        (0.0, 0.0, -1.0),
        QUAD_POSITIONS,
        QUAD_INDICES[:1],
    )
    np.testing.assert_allclose(t, 1.0)
    np.testing.assert_allclose(bary, np.eye(3), atol=1e-15)


def test_ray_mesh_back_faces_culled() -> None:
    origin = np.array([0.5, 0.3, -2.0])
    t, tri, bary = ray_mesh(origin, (0.0, 0.0, 1.0), QUAD_POSITIONS, QUAD_INDICES)
    assert np.isnan(t) and tri == -1 and np.all(np.isnan(bary))
    flipped = QUAD_INDICES[:, ::-1]
    t, tri, _ = ray_mesh(origin, (0.0, 0.0, 1.0), QUAD_POSITIONS, flipped)
    assert t == pytest.approx(2.0) and tri == 0


def test_ray_mesh_nearest_of_stacked_quads() -> None:
    positions = np.concatenate([QUAD_POSITIONS, QUAD_POSITIONS + [0.0, 0.0, 0.5]])
    indices = np.concatenate([QUAD_INDICES, QUAD_INDICES + 4])
    t, tri, _ = ray_mesh(
        [[0.7, 0.2, 3.0], [0.2, 0.7, 3.0]], (0.0, 0.0, -1.0), positions, indices, chunk=1
    )
    np.testing.assert_allclose(t, [2.5, 2.5])
    assert tri.tolist() == [2, 3]


def test_ray_mesh_agrees_with_the_analytic_sphere() -> None:
    """The tessellated sphere lies inside the analytic one (its vertices are on it)."""
    positions, _, indices = uv_sphere(25, 20)
    assert len(indices) == 1000
    origins, dirs = camera_rays((0.0, 0.0, 4.0), (0.0, 0.0, 0.0), UP, 40.0, 256, 256)
    t_mesh, tri, _ = ray_mesh(origins, dirs, positions, indices)
    t_sphere = ray_sphere(origins, dirs, (0.0, 0.0, 0.0), 1.0)
    both = np.isfinite(t_mesh) & np.isfinite(t_sphere)
    assert np.all(np.isfinite(t_sphere[np.isfinite(t_mesh)]))
    assert both.sum() > 0.95 * np.isfinite(t_sphere).sum()
    assert np.all(t_mesh[both] >= t_sphere[both] - 1e-12)
    assert np.median(t_mesh[both] - t_sphere[both]) < 0.01


def test_depth_ndc_near_far() -> None:
    near, far = 0.1, 50.0
    forward, right, _ = camera_basis(EYE, TARGET, UP)
    z = depth_ndc([near, far, np.nan], np.tile(forward, (3, 1)), EYE, TARGET, near, far)
    np.testing.assert_allclose(z[:2], [0.0, 1.0], atol=1e-15)
    assert np.isnan(z[2])
    oblique = forward + 0.75 * right
    oblique /= np.linalg.norm(oblique)
    t = far / (oblique @ forward)
    assert float(depth_ndc(t, oblique, EYE, TARGET, near, far)) == pytest.approx(1.0, abs=1e-14)
    d = 2.0
    assert float(depth_ndc(d, forward, EYE, TARGET, near, far)) == pytest.approx(
        far * (d - near) / (d * (far - near))
    )


# ---------------------------------------------------------------- ray-cast rendering


def test_render_modes_agree_on_flat_diffuse_quad() -> None:
    kd = np.array([0.6, 0.4, 0.2])
    normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    l_dir = np.array([0.0, 0.5, -1.0])
    sun = DirectionalLight(direction=l_dir, radiance=(1.0, 0.5, 2.0))
    n_dot_l = -l_dir[2] / np.linalg.norm(l_dir)
    expected = kd * np.array([0.05, 0.05, 0.05]) + kd * n_dot_l * np.array([1.0, 0.5, 2.0])
    camera = dict(
        eye=(0.5, -2.0, 2.5),
        target=(0.5, 0.5, 0.0),
        up=(0.0, 0.0, 1.0),
        fov_y_deg=45.0,
        width=32,
        height=24,
    )
    results = {}
    for mode in ("flat", "gouraud", "phong"):
        res = render_reference(
            QUAD_POSITIONS,
            normals,
            QUAD_INDICES,
            **camera,
            kd=kd,
            f0=0.0,
            shininess=1e6,
            lights=[sun],
            ambient=(0.05, 0.05, 0.05),
            shading=mode,
        )
        hit = res.tri_index >= 0
        assert 0 < hit.sum() < hit.size
        np.testing.assert_allclose(
            res.color[hit], np.broadcast_to(expected, (hit.sum(), 3)), rtol=1e-12
        )
        assert np.all(np.isnan(res.color[~hit])) and np.all(np.isnan(res.barycentrics[~hit]))
        np.testing.assert_allclose(res.barycentrics[hit].sum(axis=-1), 1.0, atol=1e-14)
        results[mode] = res
    assert np.array_equal(results["flat"].tri_index, results["phong"].tri_index)


def test_render_modes_differ_on_curved_mesh() -> None:
    positions, normals, indices = uv_sphere(12, 8)
    light = PointLight(position=(2.0, 3.0, 4.0), radiance=(20.0, 20.0, 20.0))
    args = dict(
        eye=(0.0, 0.0, 4.0),
        target=(0.0, 0.0, 0.0),
        up=UP,
        fov_y_deg=40.0,
        width=48,
        height=48,
        kd=(0.5, 0.5, 0.5),
        f0=0.04,
        shininess=32.0,
        lights=[light],
        ambient=(0.02, 0.02, 0.02),
    )
    flat, gouraud, phong = (
        render_reference(positions, normals, indices, shading=m, **args)
        for m in ("flat", "gouraud", "phong")
    )
    hit = flat.tri_index >= 0
    for a, b in ((flat, gouraud), (gouraud, phong), (flat, phong)):
        assert np.max(np.abs(a.color[hit] - b.color[hit])) > 1e-3
    for res in (flat, gouraud, phong):
        assert np.all(np.isfinite(res.color[hit])) and np.all(res.color[hit] > 0.0)
    per_tri = {}
    for tri_id, c in zip(flat.tri_index[hit], flat.color[hit], strict=True):
        per_tri.setdefault(int(tri_id), []).append(c)
    assert all(np.ptp(np.array(v), axis=0).max() == 0.0 for v in per_tri.values())
    with pytest.raises(ValueError):
        render_reference(positions, normals, indices, shading="smooth", **args)


def test_sphere_reference_matches_fine_mesh_phong() -> None:
    light = PointLight(position=(2.0, 3.0, 4.0), radiance=(20.0, 20.0, 20.0))
    args = dict(
        eye=(0.0, 0.0, 4.0),
        target=(0.0, 0.0, 0.0),
        up=UP,
        fov_y_deg=40.0,
        width=64,
        height=64,
        kd=(0.5, 0.3, 0.2),
        f0=0.04,
        shininess=16.0,
        lights=[light],
        ambient=(0.02, 0.02, 0.02),
    )
    sphere = sphere_reference((0.0, 0.0, 0.0), 1.0, **args)
    hit = np.all(np.isfinite(sphere.color), axis=-1)
    assert np.all(hit[sphere.inside_mask]) and 0 < sphere.inside_mask.sum() < hit.sum()
    assert not sphere.inside_mask[0, 0] and sphere.inside_mask[32, 32]
    centre = sphere.color[31:33, 31:33].mean(axis=(0, 1))
    assert np.all(centre > 0.02 * np.array([0.5, 0.3, 0.2]))
    positions, normals, indices = uv_sphere(64, 48)
    mesh = render_reference(positions, normals, indices, shading="phong", **args)
    mask = sphere.inside_mask & (mesh.tri_index >= 0)
    assert mask.sum() > 0.95 * sphere.inside_mask.sum()
    err = np.abs(mesh.color[mask] - sphere.color[mask])
    assert np.median(err) < 1e-3 and np.max(err) < 1e-2
