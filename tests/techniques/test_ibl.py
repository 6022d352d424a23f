"""Image-based lighting: environments prefiltered on the GPU, shaded by every pass.

Every reference is numpy written from the formulas: the split-sum integrals of the GGX
model by quadrature over the half vector (reference.brdf's D and height-correlated Smith G
from Λ, not the shaders' V form), the prefiltered cube as a brute-force GGX-weighted sum
over a dense grid of directions of the analytic sky, the irradiance as the analytic
cosine integral of a linear environment, and reflection vectors of an analytic sphere
(ray-cast per pixel centre) looked up in the equirectangular image by the documented
mapping.
"""

from __future__ import annotations

from dataclasses import replace as dataclasses_replace
from pathlib import Path

import numpy as np
import pytest

from reference import brdf as ref_brdf
from reference.raycast import camera_rays, interior, ray_sphere
from vkrender import Camera, Material, PointLight, Scene, uv_sphere
from vkrender.gpu._vk import vk
from vkrender.gpu.graph import Use, layout_of, run_once
from vkrender.gpu.memory import Buffer
from vkrender.gpu.passes import ComputePass, LeavePass
from vkrender.gpu.pipelines import ComputePipeline, DescriptorSet
from vkrender.gpu_scene.environment import LUT_SIZE, EnvironmentKernels, EnvironmentMaps
from vkrender.scene.environment import Environment
from vkrender.scene.transforms import translate

KERNELS = Path(__file__).resolve().parents[1] / "glsl"
W = H = 96
CAMERA = Camera(eye=(0.0, 0.0, 4.0), target=(0.0, 0.0, 0.0), fov_y_deg=36.0)
SPHERE = uv_sphere(1.0, 128, 64)
ROUGHNESS = (0.0, 0.25, 0.5, 0.75, 1.0)


# -- numpy references ---------------------------------------------------------------------


def split_sum(nv: np.ndarray, roughness: float, nodes: int = 160) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) with ∫ f_spec(l, v) (n·l) dω = F0 A + B for reference.brdf's GGX at each n·v,
    by quadrature over the half vector: u = the GGX measure's CDF in cos²θ_h (Gauss-
    Legendre), φ uniform; dω_l = 4 (v·h) dω_h and dω_h = du dφ / (2π D (n·h))."""
    alpha = float(np.ravel(ref_brdf.ggx_alpha(roughness))[0])
    x, wx = np.polynomial.legendre.leggauss(nodes)
    u, wu = 0.5 * (x + 1.0), 0.5 * wx
    phi = (np.arange(2 * nodes) + 0.5) / (2 * nodes) * 2.0 * np.pi
    cos_h = np.sqrt((1.0 - u) / (1.0 + (alpha * alpha - 1.0) * u))
    sin_h = np.sqrt(np.maximum(1.0 - cos_h**2, 0.0))
    h = np.stack(
        [
            sin_h[:, None] * np.cos(phi)[None, :],
            sin_h[:, None] * np.sin(phi)[None, :],
            np.broadcast_to(cos_h[:, None], (nodes, 2 * nodes)),
        ],
        axis=-1,
    ).reshape(-1, 3)
    weights = np.broadcast_to(wu[:, None] / (2 * nodes), (nodes, 2 * nodes)).reshape(-1)
    a_out, b_out = [], []
    n = np.array([0.0, 0.0, 1.0])
    for c in np.atleast_1d(nv):
        v = np.array([np.sqrt(1.0 - c * c), 0.0, c])
        vh = h @ v
        l_dir = 2.0 * vh[:, None] * h - v
        ok = (l_dir[:, 2] > 0.0) & (vh > 0.0)
        hh, ll, vv = h[ok], l_dir[ok], vh[ok]
        nn = np.broadcast_to(n, hh.shape)
        d = ref_brdf.d_ggx(nn, ll, np.broadcast_to(v, hh.shape), roughness)
        g = ref_brdf.g_smith_ggx(nn, ll, np.broadcast_to(v, hh.shape), roughness)
        nl = ll[:, 2]
        spec = d * g / (4.0 * nl * c)  # F = 1
        jacobian = 4.0 * vv / (d * hh[:, 2])  # dω_l per unit of the (u, φ/2π) measure
        fc = (1.0 - vv) ** 5
        integrand = spec * nl * jacobian * weights[ok]
        a_out.append(np.sum((1.0 - fc) * integrand))
        b_out.append(np.sum(fc * integrand))
    return np.array(a_out), np.array(b_out)


def sky_radiance(env: Environment, d: np.ndarray) -> np.ndarray:
    """The analytic sky of vkrender.scene.environment's docstring at unit directions d."""
    y = d[:, 1:2]
    zen, hor, gnd = (np.array(c) for c in (env.zenith, env.horizon, env.ground))
    up = hor + (zen - hor) * np.sqrt(np.maximum(y, 0.0))
    down = hor + (gnd - hor) * np.sqrt(np.maximum(-y, 0.0))
    L = np.where(y >= 0.0, up, down)
    sun = d @ np.array(env.sun_direction) >= np.cos(np.radians(env.sun_radius_deg))
    return L + sun[:, None] * np.array(env.sun)


def sphere_directions(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions through the texel centres of a cube of face size ``size`` and their
    solid angles (exact: the difference of arctan terms over the texel's corners)."""
    edges = np.linspace(-1.0, 1.0, size + 1)
    c = 0.5 * (edges[1:] + edges[:-1])
    sc, tc = np.meshgrid(c, c)

    def corner(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.arctan2(x * y, np.sqrt(x * x + y * y + 1.0))

    x0, y0 = np.meshgrid(edges[:-1], edges[:-1])
    x1, y1 = np.meshgrid(edges[1:], edges[1:])
    omega = corner(x1, y1) - corner(x0, y1) - corner(x1, y0) + corner(x0, y0)
    dirs, weights = [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            d = np.zeros((size, size, 3))
            d[..., axis] = sign
            d[..., (axis + 1) % 3] = sc
            d[..., (axis + 2) % 3] = tc
            dirs.append(d.reshape(-1, 3))
            weights.append(omega.reshape(-1))
    d = np.concatenate(dirs)
    return d / np.linalg.norm(d, axis=1, keepdims=True), np.concatenate(weights)


def ggx_prefiltered(
    radiance: np.ndarray, dirs: np.ndarray, omega: np.ndarray, n: np.ndarray, roughness: float
) -> np.ndarray:
    """∫ L(l) D(h) (n·l) dω / ∫ D(h) (n·l) dω with v = n, h = normalize(n + l): the
    prefiltered radiance along n (Karis 2013's estimator's limit), by a sum over texels."""
    nl = dirs @ n
    ok = nl > 0.0
    nn = np.broadcast_to(n, (int(ok.sum()), 3))
    w = ref_brdf.d_ggx(nn, dirs[ok], nn, roughness) * nl[ok] * omega[ok]
    return (radiance[ok] * w[:, None]).sum(axis=0) / w.sum()


def sphere_hits(centre: np.ndarray, radius: float = 1.0) -> tuple[np.ndarray, ...]:
    """(mask, n, v) of the analytic sphere at each pixel centre: interior pixels only."""
    origins, dirs = camera_rays(CAMERA.eye, CAMERA.target, CAMERA.up, CAMERA.fov_y_deg, W, H)
    t = ray_sphere(origins, dirs, centre, radius)
    hit = np.isfinite(t)
    mask = interior(hit)
    x = origins + np.nan_to_num(t)[..., None] * dirs
    n = (x - centre) / radius
    return mask, n, -dirs


def equirect_uv(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The documented equirectangular coordinates: φ = atan2(x, −z), u = (φ + π)/2π,
    v = acos(y)/π."""
    return (
        (np.arctan2(d[..., 0], -d[..., 2]) + np.pi) / (2 * np.pi),
        np.arccos(np.clip(d[..., 1], -1, 1)) / np.pi,
    )


def equirect_directions(h: int, w: int) -> np.ndarray:
    """(h, w, 3): the directions of an equirectangular image's texel centres."""
    theta = (np.arange(h) + 0.5) / h * np.pi
    phi = (np.arange(w) + 0.5) / w * 2 * np.pi - np.pi
    t, p = np.meshgrid(theta, phi, indexing="ij")
    return np.stack([np.sin(t) * np.sin(p), np.cos(t), -np.sin(t) * np.cos(p)], axis=-1)


def _render(renderer, scene: Scene, technique: str = "forward", **kw) -> np.ndarray:
    return renderer(W, H).render(scene, CAMERA, technique=technique, **kw).linear[..., :3]


def _probe(renderer, maps: EnvironmentMaps, points: np.ndarray) -> np.ndarray:
    """textureLod of the prefiltered cube at (N, 4) points (direction, lod), on the GPU."""
    device = renderer(W, H).device
    usage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
    dirs = Buffer.from_array(device, points.astype(np.float32), usage, name="directions")
    samples = Buffer(device, points.size * 4, usage, name="samples")
    kernel = ComputePipeline(device, KERNELS / "cube_sample_lod.comp")
    ds = DescriptorSet(kernel.layout)
    try:
        cube = maps.specular
        ds.write_image("cube_map", cube.view, layout_of("sampled", cube), maps.sampler.handle)
        ds.write_buffer("directions", dirs)
        ds.write_buffer("samples", samples)
        sample = ComputePass(
            "probe",
            kernel,
            ds,
            [Use(cube, "sampled"), Use(dirs, "storage_read"), Use(samples, "storage_write")],
            groups=(-(-len(points) // 64), 1, 1),
        )
        run_once(device, [sample, LeavePass("to_host", [Use(samples, "host_read")])], [cube, dirs])
        return samples.view(np.float32, (len(points), 4))[:, :3].astype(np.float64)
    finally:
        for obj in (ds, kernel, samples, dirs):
            obj.close()


# -- tests ---------------------------------------------------------------------------------


def test_split_sum_table_matches_numpy_quadrature(renderer) -> None:
    """The device's BRDF table (A, B) at every 8th texel (n·v = (x + ½) / 128, roughness
    y / 127) matches the numpy quadrature of
    reference.brdf's GGX: within 0.005 where n·v >= 0.1, within 0.02 at grazing n·v < 0.1
    (where the integrand's cut at n·l = 0 makes 4096 Hammersley points converge slowly)."""
    from vkrender.gpu_scene.textures import LevelReadback

    device = renderer(W, H).device
    kernels = device.shared("environment kernels", lambda: EnvironmentKernels(device))
    readback = LevelReadback(device, kernels.lut)
    try:
        (table,) = readback.read(device)
    finally:
        readback.close()
    table = table.astype(np.float64)
    cols = np.arange(2, LUT_SIZE, 8)
    nv = (cols + 0.5) / LUT_SIZE
    grazing = nv < 0.1
    worst = np.zeros(2)
    for row in range(1, LUT_SIZE, 8):
        a, b = split_sum(nv, row / (LUT_SIZE - 1))
        error = np.maximum(np.abs(table[row, cols, 0] - a), np.abs(table[row, cols, 1] - b))
        worst = np.maximum(worst, [error[grazing].max(), error[~grazing].max()])
    assert worst[0] < 0.02 and worst[1] < 0.005, worst


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_white_furnace(renderer, technique: str) -> None:
    """Acceptance: in a white environment of radiance 1, spheres of F0 = 1 (no diffuse)
    and roughness 0, 0.25, 0.5, 0.75, 1 reflect, at every interior pixel, within 2 % of the
    numpy directional albedo ∫ f_spec (n·l) dω = A + B at that pixel's n·v."""
    worst = 0.0
    for roughness in ROUGHNESS:
        scene = Scene(ambient=(0.0, 0.0, 0.0), environment=Environment.constant(1.0))
        material = Material(albedo=(0, 0, 0), f0=(1, 1, 1), model="ggx", roughness=roughness)
        scene.add(SPHERE, material)
        got = _render(renderer, scene, technique)
        mask, n, v = sphere_hits(np.zeros(3))
        nv = np.clip(np.sum(n[mask] * v[mask], axis=1), 1e-4, 1.0)
        grid = np.linspace(nv.min(), 1.0, 48)
        a, b = split_sum(grid, roughness)
        expected = np.interp(nv, grid, a + b)
        error = np.abs(got[mask] / expected[:, None] - 1.0)
        worst = max(worst, float(error.max()))
    assert worst < 0.02, worst


def _patch_image(h: int = 128, w: int = 256, rows: int = 4, cols: int = 8) -> np.ndarray:
    """An equirectangular image of rows × cols patches, each its own colour (RGB levels
    0.15..0.95, no two alike)."""
    levels = np.linspace(0.15, 0.95, 4)
    colours = np.array([(r, g, b) for r in levels for g in levels for b in levels[:2]])
    rng = np.random.default_rng(14)
    colours = colours[rng.permutation(len(colours))[: rows * cols]]
    ids = (np.arange(h)[:, None] * rows // h) * cols + np.arange(w)[None, :] * cols // w
    return colours[ids].astype(np.float32), colours


def test_mirror_sphere_reflects_the_texel_of_the_numpy_reflection_vector(renderer) -> None:
    """Acceptance: a mirror sphere (roughness 0, F0 = 1) in an equirectangular environment
    of coloured patches shows, at every interior pixel whose numpy reflection vector
    r = 2(n·v)n − v lies more than 2.5° from a patch border, that patch's radiance within
    1 % (A + B = 1 at roughness 0, F0 = 1); the patch is picked from r by the documented
    equirectangular mapping. Nearer a border the cube's texels (0.7° at 128²) and the
    tessellated normals blur it; the pixels tested are most (> 60 %) of the interior."""
    rows, cols = 4, 8
    image, colours = _patch_image(rows=rows, cols=cols)
    scene = Scene(ambient=(0.0, 0.0, 0.0), environment=Environment.equirect(image, size=128))
    scene.add(SPHERE, Material(albedo=(0, 0, 0), f0=(1, 1, 1), model="ggx", roughness=0.0))
    got = _render(renderer, scene)
    mask, n, v = sphere_hits(np.zeros(3))
    n, v = n[mask], v[mask]
    r = 2.0 * np.sum(n * v, axis=1, keepdims=True) * n - v
    u, t = equirect_uv(r)
    patch = np.minimum((t * rows).astype(int), rows - 1) * cols + (u * cols).astype(int) % cols
    theta, phi = t * np.pi, u * 2 * np.pi
    # Angular distance to the nearest border: of latitude directly, of longitude × sin θ.
    to_lat = np.abs(theta - np.round(theta / (np.pi / rows)) * (np.pi / rows))
    to_lon = np.abs(phi - np.round(phi / (2 * np.pi / cols)) * (2 * np.pi / cols))
    clear = np.minimum(to_lat, to_lon * np.sin(theta)) > np.radians(2.5)
    assert clear.mean() > 0.6, clear.mean()
    error = np.abs(got[mask][clear] - colours[patch[clear]]) / colours[patch[clear]]
    assert error.max() < 0.01, error.max()


SKY = Environment.sky(sun=(3.0, 2.8, 2.4), sun_radius_deg=12.0, size=64)
PROBES = np.array(
    [(0.0, 1.0, 0.0), (1.0, 0.05, 0.0), SKY.sun_direction, (0.3, -0.8, 0.5), (-0.6, 0.3, -0.7)]
)


def test_prefiltered_levels_match_a_numpy_ggx_weighted_integral(renderer) -> None:
    """Each level k of the prefiltered cube of the analytic sky (sun disc of 12°), read on
    the GPU at five directions, matches ∫ L D (n·l) dω / ∫ D (n·l) dω of the sky at
    roughness k / (levels − 1), summed in numpy over a 6 × 192² grid of directions,
    within 3 % + 0.01 (the GPU's: 128 · 2^(k−1) samples, filtered importance sampling,
    RGBA16F, bilinear between texels prefiltered at their centres; measured: 3.8 % of 0.24
    at worst)."""
    device = renderer(W, H).device
    maps = EnvironmentMaps(device, SKY)
    try:
        points = np.array(
            [(*p / np.linalg.norm(p), level) for level in range(maps.levels) for p in PROBES]
        )
        got = _probe(renderer, maps, points)
    finally:
        maps.close()
    dirs, omega = sphere_directions(192)
    radiance = sky_radiance(SKY, dirs)
    for (x, y, z, level), g in zip(points, got, strict=True):
        roughness = level / (SKY.levels - 1)
        expected = ggx_prefiltered(radiance, dirs, omega, np.array([x, y, z]), roughness)
        assert np.all(np.abs(g - expected) <= 0.03 * expected + 0.01), (level, g, expected)


LINEAR_A = np.array([0.6, 0.5, 0.4])
LINEAR_B = np.array([[0.3, 0.1, -0.1], [0.0, 0.4, 0.0], [-0.2, 0.1, 0.2]])  # row per channel


def test_irradiance_of_a_linear_environment_is_analytic(renderer) -> None:
    """A white Lambert sphere in the environment L(d) = a + B d (an equirectangular image
    of it) shows k_d E(n)/π = a + (2/3) B n at every interior pixel (∫ (a + B l) max(n·l,
    0) dω = π a + (2π/3) B n), within 1 %: nine spherical harmonics hold bands 0 and 1
    exactly."""
    d = equirect_directions(128, 256)
    image = (LINEAR_A + d @ LINEAR_B.T).astype(np.float32)
    scene = Scene(ambient=(0.0, 0.0, 0.0), environment=Environment.equirect(image, size=64))
    scene.add(SPHERE, Material(albedo=(1, 1, 1), model="lambert"))
    got = _render(renderer, scene)
    mask, n, _ = sphere_hits(np.zeros(3))
    expected = LINEAR_A + (2.0 / 3.0) * n[mask] @ LINEAR_B.T
    error = np.abs(got[mask] / expected - 1.0)
    assert error.max() < 0.01, error.max()


def test_irradiance_of_the_sky_matches_the_cosine_integral(renderer) -> None:
    """A white Lambert sphere under the analytic sky (12° sun) shows, at 300 interior
    pixels, the numpy cosine-weighted integral (1/π) ∫ L max(n·l, 0) dω over a 6 × 96²
    grid, within 4 % + 0.005: the error of nine spherical harmonics (bands above 2 of
    the sky's sun and horizon kink are dropped; measured 3.0 % at worst)."""
    scene = Scene(ambient=(0.0, 0.0, 0.0), environment=SKY)
    scene.add(SPHERE, Material(albedo=(1, 1, 1), model="lambert"))
    got = _render(renderer, scene)
    mask, n, _ = sphere_hits(np.zeros(3))
    pick = np.random.default_rng(3).choice(int(mask.sum()), 300, replace=False)
    normals, values = n[mask][pick], got[mask][pick]
    dirs, omega = sphere_directions(96)
    radiance = sky_radiance(SKY, dirs)
    cosines = np.maximum(normals @ dirs.T, 0.0) * omega
    expected = cosines @ radiance / np.pi
    error = np.abs(values - expected) - 0.04 * expected
    assert error.max() < 0.005, np.abs(values / expected - 1).max()


def _edges(depth: np.ndarray) -> np.ndarray:
    """Pixels next to a depth discontinuity, where two passes may cover different surfaces."""
    d = np.pad(depth, 1, mode="edge")
    jump = np.zeros_like(depth, dtype=bool)
    for dy, dx in ((0, 1), (1, 0), (2, 1), (1, 2)):
        jump |= np.abs(d[dy : dy + depth.shape[0], dx : dx + depth.shape[1]] - depth) > 1e-3
    return jump


@pytest.mark.parametrize("culling", ["none", "tiled"])
def test_forward_and_both_deferred_paths_add_the_same_environment_light(renderer, culling):
    """The untextured default scene under the sky: the environment adds light (≥ 0.02 on
    average over the surfaces, the metals most), and deferred lighting (the full-screen
    pass, or with a ranged light the tiled compute pass) shows forward's image within
    1 LSB off object edges (the G-buffer's 8-bit albedo), mean < 0.5 LSB. The tiled case
    allows 2 LSB on 0.2 % of them: without an environment 7 of its 8,536 pixels are 2 LSB
    apart already (the ranged light's falloff at a position rebuilt from depth)."""
    import dataclasses

    from vkrender import default_scene

    scene, camera = default_scene(textures=False)
    scene.lights = [dataclasses.replace(light, shadows=False) for light in scene.lights]
    if culling == "tiled":
        scene.add_light(PointLight((0.0, 2.0, 2.0), intensity=4.0, range=5.0))
    plain = dataclasses.replace(scene)
    scene.environment = Environment.sky(size=64)
    r = renderer(160, 90)
    fwd = r.render(scene, camera)
    dfr = r.render(scene, camera, technique="deferred", culling=culling)
    without = r.render(plain, camera)
    surface = (fwd.depth < 1.0) & ~_edges(fwd.depth)
    added = (fwd.linear - without.linear)[..., :3][surface]
    assert added.mean() > 0.02 and added.min() >= 0.0, (added.mean(), added.min())
    sky = (fwd.depth == 1.0) & ~_edges(fwd.depth)  # both show the sky pass's background
    assert sky.any() and np.array_equal(fwd.color[sky], dfr.color[sky])
    diff = np.abs(fwd.color[..., :3].astype(int) - dfr.color[..., :3].astype(int))[surface]
    assert diff.mean() < 0.5, diff.mean()
    if culling == "tiled":
        assert diff.max() <= 2 and (diff.max(-1) > 1).mean() < 2e-3, diff.max()
    else:
        assert diff.max() <= 1, diff.max()


def test_textured_forward_adds_the_same_environment_light(renderer) -> None:
    """A white albedo map (× 1) and the textured pipeline give the untextured image of a
    metallic-roughness sphere under the sky: linear radiance within 1e-5 (relative)."""
    from vkrender import Texture

    white = Texture.from_array(np.full((4, 4, 4), 255, np.uint8), name="white")
    base = Material.metallic_roughness((0.9, 0.6, 0.3), 0.7, 0.4)
    images = []
    for material in (base, dataclasses_replace(base, albedo_texture=white)):
        scene = Scene(ambient=(0.0, 0.0, 0.0), environment=Environment.sky(size=64))
        scene.add(SPHERE, material)
        images.append(_render(renderer, scene))
    mask, _, _ = sphere_hits(np.zeros(3))
    plain, textured = images[0][mask], images[1][mask]
    assert plain.min() > 0.01
    assert np.abs(textured - plain).max() <= 1e-5 * plain.max()


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_the_environment_is_the_background(renderer, technique: str) -> None:
    """Where no surface is, each pixel shows the analytic sky along its camera ray (numpy
    rays through the pixel centres): within 2 % + 0.002 away from the horizon (|y| > 0.05,
    where √|y| is steep across a texel) and the sun's rim (1° either side); a sky without
    ``background`` keeps the flat background colour."""
    import dataclasses

    camera = Camera(eye=(0.0, 0.5, 0.0), target=(-0.45, 0.55, 0.7), fov_y_deg=70.0)
    sky = Environment.sky(sun_radius_deg=8.0, size=128)
    scene = Scene(ambient=(0.0, 0.0, 0.0), background=(0.3, 0.0, 0.0), environment=sky)
    scene.add(uv_sphere(0.2), Material(), translate((0.0, 0.5, -3.0)))  # behind the camera
    r = renderer(W, H)
    got = r.render(scene, camera, technique=technique)
    assert np.all(got.depth == 1.0)
    _, dirs = camera_rays(camera.eye, camera.target, camera.up, camera.fov_y_deg, W, H)
    d = dirs.reshape(-1, 3)
    expected = sky_radiance(sky, d)
    rim = np.abs(np.degrees(np.arccos(np.clip(d @ np.array(sky.sun_direction), -1, 1))) - 8.0)
    keep = (np.abs(d[:, 1]) > 0.05) & (rim > 1.0)
    assert (rim < 1.0).any() and keep.mean() > 0.8  # the view holds sun and horizon
    linear = got.linear[..., :3].reshape(-1, 3)
    assert np.all(np.abs(linear[keep] - expected[keep]) <= 0.02 * expected[keep] + 0.002)
    flat = dataclasses.replace(scene, environment=dataclasses.replace(sky, background=False))
    plain = r.render(flat, camera, technique=technique).linear[..., :3]
    assert np.allclose(plain, (0.3, 0.0, 0.0))


def test_transparent_scenes_keep_the_flat_background(renderer) -> None:
    """Transparent surfaces write no depth, so the sky pass would paint over them: such a
    frame keeps its background colour (documented), and still gets the lighting."""
    scene = Scene(ambient=(0.0, 0.0, 0.0), background=(0.0, 0.2, 0.0))
    scene.environment = Environment.constant(1.0)
    scene.add(SPHERE, Material(albedo=(0.5, 0.5, 0.5), model="lambert", opacity=0.5))
    frame = renderer(W, H).render(scene, CAMERA)
    mask, _, _ = sphere_hits(np.zeros(3))
    assert np.allclose(frame.linear[0, 0, :3], (0.0, 0.2, 0.0))
    # Over: 0.5 × (k_d E/π = 0.5) + 0.5 × background.
    expected = 0.5 * 0.5 + 0.5 * np.array([0.0, 0.2, 0.0])
    assert np.allclose(frame.linear[mask][:, :3], expected, atol=2e-3)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: Environment.sky(size=100), "power of two"),
        (lambda: Environment.constant(-1.0), "non-negative"),
        (lambda: Environment.equirect(np.zeros((4, 8), np.float32)), "shape"),
        (lambda: Environment.equirect(np.zeros((4, 8, 3), np.uint8)), "float"),
        (lambda: Environment.equirect([[0.0]]), "numpy array"),
        (lambda: Environment.sky(sun_direction=(0, 0, 0)), "sun_direction"),
        (lambda: Environment("sun"), "kind"),
        (lambda: Environment.cube(np.zeros((6, 8, 16, 3), np.float32)), "shape"),
        (lambda: Environment.cube(np.zeros((6, 12, 12, 3), np.float32)), "power of two"),
        (lambda: Environment.cube(np.full((6, 8, 8, 3), 1e5, np.float32)), "RGBA16F"),
        (lambda: Environment.constant(1e5), "RGBA16F"),
        (lambda: Scene(environment="sky"), "Environment"),
    ],
)
def test_bad_environments_are_refused_with_a_clear_error(make, message: str) -> None:
    with pytest.raises((ValueError, TypeError), match=message):
        make()


def test_mirror_sphere_in_cube_faces_reflects_the_texel_the_face_table_picks(renderer):
    """Acceptance, with the environment given as six cube faces (as the layered pass
    renders them): each face split into 2 × 2 quadrants of their own colour; at every
    interior pixel whose numpy reflection vector r is more than 2.5° (in s, t: 0.02) from
    a quadrant or face border, the mirror shows the quadrant that the specification's face
    selection (vkrender.scene.cubemap.select_face, written from the spec's table) picks
    for r, within 1 %."""
    from vkrender.scene.cubemap import select_face

    size = 64
    levels = np.linspace(0.1, 0.9, 3)
    colours = np.array([(r, g, b) for r in levels for g in levels for b in levels])[:24]
    colours = colours[np.random.default_rng(8).permutation(24)]
    half = np.arange(size) * 2 // size
    quadrant = half[:, None] * 2 + half[None, :]  # row t, column s
    faces = colours[np.arange(6)[:, None, None] * 4 + quadrant[None]].astype(np.float32)
    scene = Scene(ambient=(0.0, 0.0, 0.0), environment=Environment.cube(faces))
    scene.add(SPHERE, Material(albedo=(0, 0, 0), f0=(1, 1, 1), model="ggx", roughness=0.0))
    got = _render(renderer, scene)
    mask, n, v = sphere_hits(np.zeros(3))
    n, v = n[mask], v[mask]
    r = 2.0 * np.sum(n * v, axis=1, keepdims=True) * n - v
    face, st = select_face(r)
    which = face * 4 + (st[:, 1] >= 0.5) * 2 + (st[:, 0] >= 0.5)
    clear = np.all(np.abs(st - 0.5) > 0.02, axis=1) & np.all(np.minimum(st, 1 - st) > 0.02, axis=1)
    assert clear.mean() > 0.6 and len(set(which[clear])) >= 20  # (behind the ball: hidden)
    error = np.abs(got[mask][clear] - colours[which[clear]]) / colours[which[clear]]
    assert error.max() < 0.01, error.max()


def test_the_environment_is_prefiltered_once_per_prepared_scene(renderer) -> None:
    """A prepared frame's recorded passes hold no prefiltering (its GPU timers show the
    technique's and the sky's passes only), and running it again gives the same image."""
    scene = Scene(ambient=(0.0, 0.0, 0.0), environment=Environment.sky(size=32))
    scene.add(SPHERE, Material.preset("gold"))
    with renderer(W, H).prepare(scene, CAMERA) as prepared:
        prepared.run()
        first = prepared.frame().linear.copy()
        assert set(prepared.gpu_ms()) == {"forward", "sky", "readback"}, prepared.gpu_ms()
        prepared.run()
        assert np.array_equal(prepared.frame().linear, first)
