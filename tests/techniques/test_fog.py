"""Exponential height fog (vkrender/scene/fog.py, glsl/lib/fog.glsl) against a numpy
quadrature of the single-scattering integral along every view ray, in forward and both
deferred lighting paths; scenes without fog unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from reference import raycast
from vkrender import Camera, DirectionalLight, Fog, Material, PointLight, Scene
from vkrender.scene import plane

W, H = 96, 64
CAMERA = Camera(eye=(0.0, 1.5, 6.0), target=(0.0, 0.6, 0.0), fov_y_deg=50.0, near=0.1, far=200.0)
SUN = DirectionalLight(direction=(-0.4, -0.5, -1.0), color=(1.0, 0.9, 0.7), intensity=0.8)
AMBIENT = (0.02, 0.03, 0.05)
BLACK = Material(albedo=(0.0, 0.0, 0.0), f0=0.0, shininess=16)
FOGS = {
    "uniform": Fog(density=0.08, height_falloff=0.0, albedo=(0.9, 0.8, 0.7), anisotropy=0.0),
    "height": Fog(
        density=0.3, height_falloff=0.9, albedo=(0.7, 0.8, 0.95), anisotropy=0.6, height=0.2
    ),
    "back": Fog(density=0.15, height_falloff=0.4, albedo=(1.0, 1.0, 1.0), anisotropy=-0.4),
}


def fog_scene(fog: Fog | None, ranged: bool = False) -> Scene:
    """A black ground (radiance 0: what reaches the eye is the fog's alone) under the sun."""
    scene = Scene(ambient=AMBIENT, background=(0.0, 0.0, 0.0), fog=fog)
    scene.add(plane(400.0), BLACK)
    scene.add_light(SUN)
    if ranged:  # a light with a range sends deferred through the tiled compute path
        scene.add_light(PointLight((0.0, 3.0, 0.0), intensity=0.5, range=4.0))
    return scene


def quadrature(fog: Fog, o: np.ndarray, d: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """∫₀^D σ_s(t) (p_HG E + A) exp(-∫₀^t σ_t) dt by the trapezoid rule on 4001 points per
    ray, float64, with the optical depth accumulated by the same rule."""
    n = 4001
    s = np.linspace(0.0, 1.0, n)
    t = dist[:, None] * s[None, :]  # (rays, n)
    y = o[:, 1:2] + t * d[:, 1:2]
    sigma_t = fog.density * np.exp(-fog.height_falloff * (y - fog.height))
    dt = dist[:, None] / (n - 1)
    tau = np.concatenate(
        [np.zeros((len(dist), 1)), np.cumsum(0.5 * (sigma_t[:, 1:] + sigma_t[:, :-1]) * dt, 1)],
        axis=1,
    )
    sun_dir = np.asarray(SUN.direction) / np.linalg.norm(SUN.direction)
    cos_theta = -(d @ sun_dir)
    g = fog.anisotropy
    phase = (1 - g * g) / (4 * np.pi * (1 + g * g - 2 * g * cos_theta) ** 1.5)
    lit = phase[:, None] * np.pi * SUN.radiance[None, :] + np.asarray(AMBIENT)[None, :]
    f = sigma_t * np.exp(-tau)
    integral = np.sum(0.5 * (f[:, 1:] + f[:, :-1]) * dt, axis=1)
    return np.asarray(fog.albedo)[None, :] * lit * integral[:, None]


def ground_hits() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pixel-centre rays and where they meet the ground y = 0 (mask, origins, dirs, t)."""
    o, d = raycast.camera_rays(CAMERA.eye, CAMERA.target, CAMERA.up, CAMERA.fov_y_deg, W, H)
    t = -o[..., 1] / d[..., 1]
    hit = (d[..., 1] < 0) & (t < 150.0)
    return hit, o[hit], d[hit], t[hit]


@pytest.mark.parametrize(
    "name,technique,ranged",
    [
        ("uniform", "forward", False),
        ("height", "forward", False),
        ("back", "deferred", False),
        ("height", "deferred", True),
    ],
    ids=["uniform-forward", "height-forward", "back-deferred-fullscreen", "height-deferred-tiled"],
)
def test_fog_matches_quadrature(renderer, name, technique, ranged):
    fog = FOGS[name]
    frame = renderer(W, H).render(fog_scene(fog, ranged), CAMERA, technique=technique)
    hit, o, d, t = ground_hits()
    # Pixels whose centre ray meets the ground far from the horizon (the rasterised
    # coverage there is the reference's too).
    assert np.all(frame.depth[hit] < 1.0)
    expected = quadrature(fog, o, d, t)
    got = frame.linear[hit][:, :3].astype(np.float64)
    err = np.abs(got - expected).max()
    assert expected.max() > 0.05, "the fog must contribute visibly for the test to mean anything"
    assert err < 1e-3, f"{name} fog, {technique}: max error {err:.2e} in linear radiance"
    print(f"{name} {technique} ranged={ranged}: max |error| {err:.2e}, max S {expected.max():.3f}")
    sky = frame.depth >= 1.0
    assert sky.any() and np.all(frame.linear[sky][:, :3] == 0.0)  # the background is not fogged


def test_fog_attenuates_a_lit_surface(renderer):
    """A white ground lit by the sun: L T + S, T from the closed-form optical depth."""
    fog = FOGS["height"]
    white = Material(albedo=(0.5, 0.5, 0.5), f0=0.0, shininess=16)
    scenes = []
    for f in (None, fog):
        scene = Scene(ambient=AMBIENT, background=(0.0, 0.0, 0.0), fog=f)
        scene.add(plane(400.0), white)
        scene.add_light(SUN)
        scenes.append(scene)
    r = renderer(W, H)
    clear, fogged = (r.render(s, CAMERA).linear[..., :3].astype(np.float64) for s in scenes)
    hit, o, d, t = ground_hits()
    y0, dy = o[:, 1], d[:, 1]
    k = fog.height_falloff
    tau = fog.density * (np.exp(-k * (y0 - fog.height)) - np.exp(-k * (y0 + t * dy - fog.height)))
    tau /= k * dy
    transmittance = np.exp(-tau)[:, None]
    expected = clear[hit] * transmittance + quadrature(fog, o, d, t)
    assert transmittance.min() < 0.7
    err = np.abs(fogged[hit] - expected).max()
    assert err < 1e-3, f"max error {err:.2e}"


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_frames_without_fog_are_unchanged(renderer, technique):
    """No fog compiles the code out; a fog of density 0 (compiled in) changes no bit either."""
    from vkrender.scene.fog import fog_constants

    assert fog_constants(None, [SUN]) == {}
    white = Material(albedo=(0.6, 0.4, 0.3), f0=0.04, shininess=32)
    frames = []
    for fog in (None, Fog(density=0.0)):
        scene = Scene(ambient=AMBIENT, background=(0.1, 0.1, 0.1), fog=fog)
        scene.add(plane(400.0), white)
        scene.add_light(SUN)
        frames.append(renderer(W, H).render(scene, CAMERA, technique=technique))
    assert np.array_equal(frames[0].color, frames[1].color)
    assert np.array_equal(frames[0].linear, frames[1].linear)


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"density": -0.1}, "density"),
        ({"height_falloff": -1.0}, "height_falloff"),
        ({"albedo": (1.2, 0.5, 0.5)}, "albedo"),
        ({"albedo": (-0.1, 0.5, 0.5)}, "albedo"),
        ({"anisotropy": 1.0}, "anisotropy"),
        ({"density": float("nan")}, "density"),
        ({"height": "up"}, "height"),
    ],
)
def test_bad_fog_is_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Fog(**kwargs)


def test_scene_refuses_a_fog_that_is_not_one():
    with pytest.raises(TypeError, match="fog"):
        Scene(fog=0.1)  # type: ignore[arg-type]
