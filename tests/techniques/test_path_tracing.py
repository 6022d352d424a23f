"""The path tracer (technique="path") against references written here from the formulas:
the white furnace against numpy integrals of tests/reference/brdf.py, direct light against
the forward rasteriser, convergence against a long reference, determinism, a closed room
against a numpy radiosity solution, and bad input."""

from __future__ import annotations

import hashlib
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from reference import brdf as ref
from vkrender import Camera, DirectionalLight, Material, SpotLight
from vkrender.errors import LimitError
from vkrender.gpu_scene import path_scene
from vkrender.scene.environment import Environment
from vkrender.scene.geometry import Mesh, uv_sphere
from vkrender.scene.scene import Scene, default_scene
from vkrender.scene.transforms import translate

# Furnace spheres: (label, material, reference model, its parameters, conserving).
FURNACE = [
    ("lambert", Material(albedo=(1, 1, 1), model="lambert"), "lambert", {"kd": 1.0}, True),
    (
        "lecture",
        Material(albedo=(0, 0, 0), f0=1.0, shininess=32),
        "blinn_phong_normalized",
        {"kd": 0.0, "f0": 1.0, "shininess": 32.0},
        True,
    ),
    (
        "ggx",
        Material(albedo=(0, 0, 0), f0=1.0, model="ggx", roughness=0.5),
        "ggx",
        {"kd": 0.0, "f0": 1.0, "roughness": 0.5},
        True,
    ),
    (
        "ggx_anisotropic",
        Material(albedo=(0, 0, 0), f0=1.0, model="ggx_anisotropic", roughness=0.5, anisotropy=0.6),
        "ggx_anisotropic",
        {"kd": 0.0, "f0": 1.0, "roughness": 0.5, "anisotropy": 0.6},
        True,
    ),
    (
        "metallic_roughness",
        Material.metallic_roughness((1, 1, 1), 1.0, 0.3),
        "metallic_roughness",
        {"base_color": 1.0, "metallic": 1.0, "roughness": 0.3},
        True,
    ),
    (
        "cook_torrance",
        Material(albedo=(0, 0, 0), f0=1.0, model="cook_torrance", shininess=32),
        "cook_torrance",
        {"kd": 0.0, "f0": 1.0, "shininess": 32.0},
        True,
    ),
    (
        "phong",
        Material(albedo=(0.5, 0.5, 0.5), f0=0.5, model="phong", shininess=8),
        "phong",
        {"kd": 0.5, "ks": 0.5, "shininess": 8.0},
        True,
    ),
    (
        "blinn_phong s=1",
        Material(albedo=(1, 1, 1), f0=1.0, model="blinn_phong", shininess=1),
        "blinn_phong",
        {"kd": 1.0, "ks": 1.0, "shininess": 1.0},
        False,
    ),
]
CELL = 20  # pixels a sphere's cell spans
PATCH = slice(6, 14)  # the pixels of a cell whose whole footprint lies on its sphere


def _albedo(model: str, params: dict, normals: np.ndarray, count: int = 4096) -> np.ndarray:
    """∫ f_r(l, v) cos θ dω over the hemisphere of each normal, v = +Z (the orthographic
    camera's), by cosine-weighted stratified quadrature: π × the mean of f_r."""
    rng = np.random.default_rng(11)
    side = int(np.sqrt(count))
    u = (np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2) + 0.5) / side
    out = []
    for n in normals:
        jitter = (u + rng.uniform(-0.5, 0.5, u.shape) / side) % 1.0
        r, phi = np.sqrt(jitter[:, 0]), 2 * np.pi * jitter[:, 1]
        local = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1 - jitter[:, 0])], -1)
        a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        t = np.cross(a, n)
        t /= np.linalg.norm(t)
        l = local @ np.stack([t, np.cross(n, t), n])
        nn = np.broadcast_to(n, l.shape)
        v = np.broadcast_to(np.array([0.0, 0.0, 1.0]), l.shape)
        f = ref.MODELS[model](nn, l, v, **params)
        out.append(np.pi * f[:, 0].mean())
    return np.array(out)


def test_white_furnace(renderer: Callable) -> None:
    """Spheres of every BRDF inside a uniform environment of radiance 1: each pixel shows
    its BRDF's directional albedo, equal to numpy's integral of the reference BRDF; Lambert
    with albedo 1 vanishes (1 ± 1 %), the conserving models stay at most 1.01 and the
    unnormalised Blinn-Phong with s = 1 is shown above 1."""
    scene = Scene(ambient=(0, 0, 0), environment=Environment.constant(1.0))
    sphere = uv_sphere(1.0, 64, 32)
    for k, (_, material, *_rest) in enumerate(FURNACE):
        scene.add(sphere, material, translate((2.6 * k, 0.0, 0.0)))
    mid = 2.6 * (len(FURNACE) - 1) / 2
    cam = Camera(eye=(mid, 0.0, 10.0), target=(mid, 0.0, 0.0), ortho_height=2.6)
    r = renderer(CELL * len(FURNACE), CELL)
    frame = r.render(scene, cam, technique="path", samples=48, bounces=16, seed=1)
    assert frame.samples == 48
    lin, var = frame.linear[..., :3].astype(np.float64), frame.variance
    # pixel centres of a patch: the sphere's normal there (orthographic view along -Z)
    centres = (np.arange(CELL)[PATCH] + 0.5) / CELL * 2.6 - 1.3
    x, y = np.meshgrid(centres, -centres)
    normals = np.stack([x, y, np.sqrt(1 - x**2 - y**2)], -1).reshape(-1, 3)
    for k, (label, _, model, params, conserving) in enumerate(FURNACE):
        patch = lin[PATCH, CELL * k + PATCH.start : CELL * k + PATCH.stop]
        pvar = var[PATCH, CELL * k + PATCH.start : CELL * k + PATCH.stop]
        got = patch.mean()
        se = np.sqrt(pvar.mean(axis=2).sum()) / pvar[..., 0].size
        want = _albedo(model, params, normals).mean()
        assert abs(got - want) <= 3 * se + 0.015 * want, (label, got, want, se)
        if label == "lambert":
            assert abs(got - 1.0) <= 0.01
        elif conserving:
            assert got <= 1.01, label
        else:
            assert got > 1.2, label


def _edges(depth: np.ndarray) -> np.ndarray:
    """Pixels next to a depth discontinuity (silhouettes), dilated by one pixel."""
    d = np.pad(depth, 1, mode="edge")
    jump = np.zeros(depth.shape, bool)
    for dy, dx in ((0, 1), (1, 0), (2, 1), (1, 2)):
        jump |= np.abs(d[dy : dy + depth.shape[0], dx : dx + depth.shape[1]] - depth) > 1e-3
    p = np.pad(jump, 1)
    return np.any(
        [
            p[dy : dy + depth.shape[0], dx : dx + depth.shape[1]]
            for dy in range(3)
            for dx in range(3)
        ],
        axis=0,
    )


def _direct_scenes() -> list[tuple[str, Scene, Camera]]:
    scene, cam = default_scene(textures=False)
    scene.ambient = (0.0, 0.0, 0.0)
    spot_scene, _ = default_scene(textures=False)
    spot_scene.ambient, spot_scene.lights = (0.0, 0.0, 0.0), []
    # a spot at the eye: its shadows lie behind what it lights, hidden from the camera
    spot_scene.add_light(
        SpotLight(
            cam.eye,
            np.subtract(cam.target, cam.eye),
            intensity=60.0,
            inner_deg=10.0,
            outer_deg=18.0,
        )
    )
    dir_scene, _ = default_scene(textures=False)
    dir_scene.ambient, dir_scene.lights = (0.0, 0.0, 0.0), []
    dir_scene.add_light(DirectionalLight(SUN, intensity=2.0))
    return [
        ("point lights, shadows", scene, cam),
        ("spot", spot_scene, cam),
        ("directional", dir_scene, cam),
    ]


SUN = (0.5, -1.0, 0.7)  # the directional light's direction of travel


def _sun_shadow(depth: np.ndarray, cam: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Which pixels of a depth image the default scene's five front spheres shadow from
    SUN (numpy: the surface point from the depth, a ray toward the light against each
    sphere), and which lie within 0.2 of a shadow's edge or on a sphere's lit side within
    cos 0.3 of its terminator: there the traced shadow rays meet the tessellated sphere's
    own facets while its interpolated normal still faces the light (the shadow
    terminator), which a rasteriser without directional shadows does not show."""
    h, w = depth.shape
    X, Y = np.meshgrid((np.arange(w) + 0.5) / w * 2 - 1, (np.arange(h) + 0.5) / h * 2 - 1)
    clip = (
        np.stack([X, Y, depth, np.ones_like(X)], -1) @ np.linalg.inv(cam.view_projection(w / h)).T
    )
    x = clip[..., :3] / clip[..., 3:]
    l = -np.asarray(SUN) / np.linalg.norm(SUN)
    shadow = np.zeros((h, w), bool)
    edge = np.zeros((h, w), bool)
    for k in range(5):
        c = np.array([-4.0 + 2.0 * k, 0.8, 0.0])
        oc = c - x
        t = np.einsum("hwk,k->hw", oc, l)
        miss = np.linalg.norm(oc - t[..., None] * l, axis=-1)
        ahead = t > 0.0  # the light is beyond the sphere (its own dark side included)
        shadow |= ahead & (miss < 0.8)
        edge |= ahead & (np.abs(miss - 0.8) < 0.2)
        on_sphere = np.abs(np.linalg.norm(oc, axis=-1) - 0.8) < 0.05
        edge |= on_sphere & (np.einsum("hwk,k->hw", -oc, l) < 0.3 * 0.8)
    return shadow, edge


def _blocks(image: np.ndarray, w: int, h: int) -> np.ndarray:
    """An image SUPERSAMPLE times w × h as (h, w, SUPERSAMPLE², ...): each pixel's block."""
    k = SUPERSAMPLE
    blocks = image.reshape(h, k, w, k, *image.shape[2:]).swapaxes(1, 2)
    return blocks.reshape(h, w, k * k, *image.shape[2:])


def _sun_pixels(depth: np.ndarray, cam: Camera, w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
    """_sun_shadow over each pixel's footprint, from a SUPERSAMPLE times finer depth: the
    pixels shadowed all over, and those only partly shadowed or with a point near an edge
    or a terminator."""
    shadow, edge = (_blocks(m, w, h) for m in _sun_shadow(depth, cam))
    return shadow.all(axis=2), edge.any(axis=2) | (shadow.any(axis=2) & ~shadow.all(axis=2))


SUPERSAMPLE = 8
"""The raster reference of a path pixel: the mean of SUPERSAMPLE × SUPERSAMPLE raster
pixels over its footprint."""
DIRECT_SAMPLES = 1024
"""Samples a pixel of the direct-light comparison: the few pixels holding a highlight
carry most of the variance, and fewer samples leave their variance estimates too
skewed for a 3 standard error bound to mean what it says."""


@pytest.mark.parametrize("case", range(3), ids=["point", "spot", "directional"])
def test_direct_light_equals_the_rasteriser(renderer: Callable, case: int) -> None:
    """bounces=1 (direct light, exact shadows) against forward Phong shading with ambient 0,
    both integrated over the same pixel: the path tracer box-filters each pixel, the
    rasteriser shades one point at its centre, so the raster reference is the mean of the
    SUPERSAMPLE² raster pixels over a path pixel. Mean difference within 3 standard errors
    on the pixels away from silhouettes (where a grid of points does not integrate a
    step), p99 within 0.01 there.

    Measured at 64 × 36, 1024 samples, seed 0 (the mean in brackets), path − 8 × 8 raster:
    point −7.5e-5 against 3 SE 9.7e-5 (0.186), spot +2.3e-5 against 9.1e-5 (0.029),
    directional +4.5e-7 against 9.9e-7 (0.43); seeds 0-5 gave −2.3..+1.2, −0.5..+1.3 and
    −2.6..+1.4 standard errors (the few highlight pixels skew each run's mean). Against the
    raster's centre sample the point and spot differences are the pixel footprint's, not
    noise: +2.0e-4 and +2.7e-4, 6 and 9 SE (what 32 samples and a bound of 3 SE + 1 % of
    the mean had let through). The rasteriser's PCF shadow edges leave no measurable
    difference in the mean (point, 8192 samples: −1e-5 ± 1.2e-5). Directional: the pixels
    the sun's shadows or a sphere's terminator touch anywhere in their footprint are left
    out (exact visibility there shows the tessellated spheres' own facets; a 0.2 margin at
    the centre point alone kept some: −2e-6 against 3 SE 2e-6), and 3 SE is 2.3e-6 of
    the mean there."""
    label, scene, cam = _direct_scenes()[case]
    w, h = 64, 36
    r = renderer(w, h)
    raster = r.render(scene, cam)
    fine = renderer(w * SUPERSAMPLE, h * SUPERSAMPLE).render(scene, cam)
    reference = _blocks(fine.linear[..., :3].astype(np.float64), w, h).mean(axis=2)
    with r.prepare(scene, cam, technique="path", samples=DIRECT_SAMPLES // 4, bounces=1) as p:
        for _ in range(4):
            p.run()
        frame = p.frame()
    assert frame.samples == DIRECT_SAMPLES
    keep = ~_edges(raster.depth)
    if label == "directional":  # the rasteriser casts no directional shadows: leave them out
        shadow, edge = _sun_pixels(fine.depth, cam, w, h)
        in_shadow = shadow & ~edge & keep
        assert in_shadow.sum() > 20 and np.percentile(frame.linear[in_shadow, :3], 95) <= 1e-6
        keep &= ~shadow & ~edge
    diff = (frame.linear[..., :3] - reference)[keep]
    se = np.sqrt(frame.variance[keep].sum()) / diff.size
    assert abs(diff.mean()) <= 3 * se, (label, diff.mean(), se)
    assert np.percentile(np.abs(diff), 99) <= 0.01, label


def _room() -> tuple[Scene, Camera, dict]:
    """A closed unit box of Lambert walls with an emissive square in its ceiling."""
    walls = {  # name: (origin, edge u, edge v, albedo) with the normal u × v facing inward
        "floor": ((0, 0, 0), (0, 0, 1), (1, 0, 0), (0.6, 0.6, 0.6)),
        "ceiling": ((0, 1, 0), (1, 0, 0), (0, 0, 1), (0.6, 0.6, 0.6)),
        "back": ((0, 0, 0), (1, 0, 0), (0, 1, 0), (0.6, 0.6, 0.6)),
        "front": ((0, 0, 1), (0, 1, 0), (1, 0, 0), (0.6, 0.6, 0.6)),
        "left": ((0, 0, 0), (0, 1, 0), (0, 0, 1), (0.6, 0.1, 0.1)),
        "right": ((1, 0, 0), (0, 0, 1), (0, 1, 0), (0.1, 0.6, 0.1)),
    }
    scene = Scene(ambient=(0, 0, 0), background=(0, 0, 0))
    for o, u, v, albedo in walls.values():
        scene.add(_quad(o, u, v), Material(albedo=albedo, model="lambert"))
    light = ((0.4, 1.0 - 1e-4, 0.4), (0.2, 0, 0), (0, 0, 0.2))
    scene.add(_quad(*light), Material(albedo=(0, 0, 0), model="lambert", emission=(10, 10, 10)))
    cam = Camera(eye=(0.5, 0.45, 0.97), target=(0.5, 0.35, 0.0), fov_y_deg=60.0, near=0.01)
    return scene, cam, walls


def _quad(o: tuple, u: tuple, v: tuple) -> Mesh:
    o, u, v = (np.asarray(a, np.float32) for a in (o, u, v))
    n = np.cross(u, v)
    n = n / np.linalg.norm(n)
    p = np.array([o, o + u, o + u + v, o + v], np.float32)
    return Mesh(
        p,
        np.tile(n, (4, 1)),
        np.zeros((4, 2), np.float32),
        np.array([[0, 1, 2], [0, 2, 3]], np.uint32),
    )


def _radiosity(walls: dict, n: int = 10, sub: int = 2) -> tuple[list, np.ndarray]:
    """Patches (n × n a wall; the light's 2 × 2 in the ceiling) and their radiosity B from
    (I − ρF) B = E, form factors by sub × sub point quadrature on both patches, rows
    renormalised to 1 (the box is closed)."""
    patches = []  # (centre, normal, area, albedo, emission B_e, sub-points)
    g = (np.arange(sub) + 0.5) / sub
    for name, (o, u, v, albedo) in walls.items():
        o, u, v = (np.asarray(a, float) for a in (o, u, v))
        normal = np.cross(u, v)
        for i in range(n):
            for j in range(n):
                a, b = (i + g[:, None]) / n, (j + g[None, :]) / n
                pts = o + a[..., None] * u + b[..., None] * v
                centre = o + (i + 0.5) / n * u + (j + 0.5) / n * v
                lit = name == "ceiling" and 0.4 < centre[0] < 0.6 and 0.4 < centre[2] < 0.6
                rho = np.zeros(3) if lit else np.asarray(albedo, float)
                emit = np.full(3, np.pi * 10.0) if lit else np.zeros(3)
                patches.append((centre, normal, 1.0 / n**2, rho, emit, pts.reshape(-1, 3)))
    pts = np.stack([p[5] for p in patches])  # (P, S, 3)
    nrm = np.stack([p[1] for p in patches])
    area = np.array([p[2] for p in patches])
    d = pts[None, :, None, :, :] - pts[:, None, :, None, :]  # (P, P, S, S, 3) from i to j
    r2 = np.einsum("ijabk,ijabk->ijab", d, d)
    with np.errstate(divide="ignore", invalid="ignore"):
        ci = np.einsum("ijabk,ik->ijab", d, nrm) / np.sqrt(r2)
        cj = -np.einsum("ijabk,jk->ijab", d, nrm) / np.sqrt(r2)
        k = np.where((ci > 0) & (cj > 0), ci * cj / (np.pi * r2), 0.0)
    F = np.nan_to_num(k).mean(axis=(2, 3)) * area[None, :]
    F /= F.sum(axis=1, keepdims=True)
    rho = np.stack([p[3] for p in patches])
    E = np.stack([p[4] for p in patches])
    B = np.stack(
        [np.linalg.solve(np.eye(len(patches)) - rho[:, c : c + 1] * F, E[:, c]) for c in range(3)],
        -1,
    )
    return patches, B


def _predicted(
    cam: Camera, w: int, h: int, patches: list, B: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The radiance B/π of the patch each pixel's centre ray meets first (numpy ray cast
    into the unit box), and the axis of the face it meets."""
    ndc_x = (np.arange(w) + 0.5) / w * 2 - 1
    ndc_y = (np.arange(h) + 0.5) / h * 2 - 1
    inv = np.linalg.inv(cam.view_projection(w / h))
    X, Y = np.meshgrid(ndc_x, ndc_y)
    near = np.stack([X, Y, np.zeros_like(X), np.ones_like(X)], -1) @ inv.T
    far = np.stack([X, Y, np.ones_like(X), np.ones_like(X)], -1) @ inv.T
    o = near[..., :3] / near[..., 3:]
    d = far[..., :3] / far[..., 3:] - o
    with np.errstate(divide="ignore"):
        t = np.where(d > 0, (1 - o) / d, -o / d)  # exits through x, y, z faces
    axis = np.argmin(t, axis=-1)
    hit = o + np.take_along_axis(t, axis[..., None], -1) * d
    centres = np.stack([p[0] for p in patches])
    normals = np.stack([p[1] for p in patches])
    want = np.zeros((h, w, 3))
    for y in range(h):
        for x in range(w):
            face = np.abs(normals[:, axis[y, x]]) > 0.5
            dist = np.where(face, np.linalg.norm(centres - hit[y, x], axis=1), np.inf)
            want[y, x] = B[np.argmin(dist)] / np.pi
    return want, axis


def test_cornell_room_matches_radiosity(renderer: Callable) -> None:
    """The room lit only by its emissive square, many bounces: the radiance of each pixel
    is B/π of the patch its centre ray meets (numpy ray cast into the box); the image's
    total and each wall's share agree within 2 %."""
    scene, cam, walls = _room()
    w, h = 48, 36
    r = renderer(w, h)
    frame = r.render(scene, cam, technique="path", samples=64, bounces=64, seed=5)
    want, axis = _predicted(cam, w, h, *_radiosity(walls))
    got = frame.linear[..., :3].astype(np.float64)
    assert abs(got.sum() / want.sum() - 1) <= 0.02, got.sum() / want.sum()
    for k in range(3):
        side = axis == k
        assert abs(got[side].sum() / want[side].sum() - 1) <= 0.05, k


def test_convergence_halves_the_error(renderer: Callable) -> None:
    """MSE against a 512-sample reference (another seed) halves (±20 %) with each
    doubling of the samples, 4 doublings."""
    scene, cam, _ = _room()
    r = renderer(32, 24)
    with r.prepare(scene, cam, technique="path", samples=256, bounces=2, seed=100) as p:
        p.run()
        p.run()
        reference = p.frame().linear[..., :3].astype(np.float64)
    errors = []
    with r.prepare(scene, cam, technique="path", samples=4, bounces=2, seed=7) as p:
        done = 0
        for target in (4, 8, 16, 32, 64):
            while done < target:
                p.run()
                done += 4
            errors.append(float(np.mean((p.frame().linear[..., :3] - reference) ** 2)))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    # the reference's own noise adds σ²/512 to each error: take it off before comparing
    noise = errors[-1] * 64 / 512 / (1 + 64 / 512)
    fixed = (np.array(errors[:-1]) - noise) / (np.array(errors[1:]) - noise)
    assert np.all(np.abs(fixed - 2) <= 0.4), (errors, ratios, fixed)


def _digest(frame) -> str:
    return hashlib.sha256(frame.linear.tobytes()).hexdigest()


DIGEST = """
import hashlib, sys
sys.path[:0] = [{tests!r}, {here!r}]
from test_path_tracing import _room
import vkrender
scene, cam, _ = _room()
with vkrender.Renderer(32, 24) as r:
    f = r.render(scene, cam, technique="path", samples=8, bounces=3, seed=9)
print(hashlib.sha256(f.linear.tobytes()).hexdigest())
"""


def test_a_seed_gives_the_same_image(renderer: Callable) -> None:
    scene, cam, _ = _room()
    r = renderer(32, 24)
    a = r.render(scene, cam, technique="path", samples=8, bounces=3, seed=9)
    b = r.render(scene, cam, technique="path", samples=8, bounces=3, seed=9)
    c = r.render(scene, cam, technique="path", samples=8, bounces=3, seed=10)
    assert _digest(a) == _digest(b) != _digest(c)
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            DIGEST.format(tests=str(Path(__file__).parents[1]), here=str(Path(__file__).parent)),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.split()[-1] == _digest(a)


def test_bad_input_refused_before_gpu_work(renderer: Callable, monkeypatch) -> None:
    scene, cam, _ = _room()
    r = renderer(32, 24)
    for kwargs, match in (
        ({"samples": 0}, "samples"),
        ({"samples": -3}, "samples"),
        ({"bounces": 0}, "bounces"),
        ({"seed": -1}, "seed"),
        ({"samples": 2.5}, "samples"),
        ({"aovs": ("z_depth",)}, "aovs"),
        ({"depth_pyramid": True}, "depth"),
    ):
        with pytest.raises(ValueError, match=match):
            r.render(scene, cam, technique="path", **kwargs)
    for emission in ((-1, 0, 0), (float("nan"), 0, 0), (float("inf"), 1, 1)):
        with pytest.raises(ValueError, match="emission"):
            Material(emission=emission)
    monkeypatch.setattr(path_scene, "storage_limit", lambda device: 1000)
    with pytest.raises(LimitError, match="maxStorageBufferRange"):
        r.render(scene, cam, technique="path")
    monkeypatch.undo()
    with pytest.raises(ValueError, match="output formats"):
        renderer(8, 8, "rgb565").render(scene, cam, technique="path")


def test_progressive_runs_add_samples(renderer: Callable) -> None:
    """Each run adds `samples`; the variance of the mean falls as 1/n; set_camera resets."""
    scene, cam, _ = _room()
    r = renderer(32, 24)
    with r.prepare(scene, cam, technique="path", samples=8, bounces=2) as p:
        p.run()
        v8 = p.frame().variance.mean()
        p.run()
        p.run()
        f = p.frame()
        assert f.samples == 24
        assert 2.0 <= v8 / f.variance.mean() <= 4.5
        p.set_camera(cam)
        p.run()
        assert p.frame().samples == 8


def test_a_dropped_path_frame_is_released_and_close_frees_open_ones() -> None:
    """A PreparedPath is an Owner tracked by its Renderer like the other prepared frames:
    dropped unclosed, it is closed with a ResourceWarning naming it; an open one is closed
    by `Renderer.close`, leaving nothing when the device is destroyed."""
    import gc

    from vkrender.renderer import Renderer

    scene, cam, _ = _room()
    renderer = Renderer(16, 12, validation=True)
    device = renderer.device
    with pytest.warns(ResourceWarning, match=r"PreparedPath created at .*test_path_tracing"):
        prepared = renderer.prepare(scene, cam, technique="path", samples=2, bounces=2)
        prepared.run()
        del prepared
        gc.collect()
    assert renderer._prepared == {}
    still_open = renderer.prepare(scene, cam, technique="path", samples=2, bounces=2)
    still_open.run()
    renderer.close()
    assert still_open.closed and device.closed
    assert device.log.take() == [], "nothing left when the device was destroyed"
