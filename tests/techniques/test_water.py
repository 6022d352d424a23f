"""Water (vkrender/scene/water.py, vkrender/techniques/water.py) against numpy references:

* the surface's pixels composed in numpy from the two textures read back (`Frame.water`),
  the float64 Fresnel of tests/reference/fresnel.py and the path length under the surface
  from the frame's depth, within 1e-3 in linear radiance and ±1 LSB;
* a pool of known depth D over a lit floor: (1 − F) L_floor e^{−σ d}, d = D / |v_y| along
  each pixel's ray (cast in numpy, not from the depth buffer), within 1e-3.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from reference import fresnel, raycast
from vkrender import Camera, Material, PointLight, Scene, Water
from vkrender.color import encode_srgb8
from vkrender.scene import plane, uv_sphere
from vkrender.scene.transforms import translate

W, H = 128, 96
CAMERA = Camera(eye=(0.4, 1.6, 3.0), target=(0.0, -0.3, 0.0), fov_y_deg=50.0, near=0.1, far=50.0)
DEPTH = 0.6


def pool(water: Water | None, above: bool = True) -> Scene:
    """A floor DEPTH under the water (3 × 3), a sphere half under it, one above it."""
    scene = Scene(ambient=(0.05, 0.05, 0.05), background=(0.0, 0.0, 0.0), water=water)
    scene.add(plane(8.0), Material(albedo=(0.7, 0.65, 0.5), f0=0.0), translate((0, -DEPTH, 0)))
    if above:
        ball = uv_sphere(0.3, 32, 16)
        scene.add(ball, Material(albedo=(0.8, 0.3, 0.2)), translate((-0.5, 0.0, -0.3)))
        scene.add(ball, Material(albedo=(0.3, 0.5, 0.9)), translate((0.5, 0.6, -0.6)))
    scene.add_light(PointLight((0.5, 2.5, 1.0), intensity=4.0))
    return scene


def on_surface(
    water: Water, depth: np.ndarray, margin: float = 0.02, camera: Camera = CAMERA
) -> tuple:
    """Pixels whose ray meets the water's square (inside it by ``margin``) before the
    frame's surface: mask, the surface points x and the depth buffer's points b."""
    h, w = depth.shape
    o, d = raycast.camera_rays(camera.eye, camera.target, camera.up, camera.fov_y_deg, w, h)
    t = (water.height - o[..., 1]) / d[..., 1]
    x = o + t[..., None] * d
    half = water.size / 2 - margin
    cx, cz = water.centre
    inside = (d[..., 1] < 0) & (np.abs(x[..., 0] - cx) < half) & (np.abs(x[..., 2] - cz) < half)
    vp = camera.view_projection(w / h)
    i, j = np.meshgrid(np.arange(w), np.arange(h))
    ndc = np.stack([(2 * i + 1) / w - 1, (2 * j + 1) / h - 1, depth, np.ones_like(depth)], -1)
    hb = ndc @ np.linalg.inv(vp).T
    b = hb[..., :3] / hb[..., 3:]
    dist_b = np.linalg.norm(b - o, axis=-1)
    visible = inside & ((depth >= 1.0) | (t < dist_b * (1 - 1e-3)))
    return visible, x, b, d


def fresnel_mix(frame, water: Water, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """The surface's pixels and their colour composed in numpy from the frame's textures."""
    refl, refr = (frame.water[k][..., :3].astype(np.float64) for k in ("reflection", "refraction"))
    mask, x, b, d = on_surface(water, frame.depth.astype(np.float64), camera=camera)
    f = fresnel.fresnel_unpolarized(np.clip(-d[..., 1], 0, 1), water.ior)[..., None]
    path = np.linalg.norm(b - x, axis=-1)[..., None]
    sigma = np.asarray(water.absorption)
    t = np.where(frame.depth[..., None] < 1.0, np.exp(-sigma * path), 0.0)
    refracted = refr * t + np.asarray(water.scattering) * (1 - t)
    return mask, f * refl + (1 - f) * refracted


def test_flat_surface_is_the_fresnel_mix_of_its_textures(renderer):
    water = Water(height=0.0, size=3.0, absorption=(0.9, 0.35, 0.2), scattering=(0.0, 0.02, 0.03))
    frame = renderer(W, H).render(pool(water), CAMERA)
    assert frame.water is not None and set(frame.water) == {"reflection", "refraction"}
    refl, refr = (frame.water[k][..., :3].astype(np.float64) for k in ("reflection", "refraction"))
    mask, x, b, d = on_surface(water, frame.depth.astype(np.float64))
    assert mask.mean() > 0.2
    cos_theta = -d[..., 1]
    f = fresnel.fresnel_unpolarized(np.clip(cos_theta, 0, 1), water.ior)[..., None]
    path = np.linalg.norm(b - x, axis=-1)
    t = np.where(
        frame.depth[..., None] < 1.0, np.exp(-np.asarray(water.absorption) * path[..., None]), 0.0
    )
    refracted = refr * t + np.asarray(water.scattering) * (1 - t)
    want = f * refl + (1 - f) * refracted
    got = frame.linear[..., :3].astype(np.float64)
    err = np.abs(got - want)[mask].max()
    assert err < 1e-3, f"max error {err:.2e} in linear radiance"
    lsb = np.abs(frame.color[..., :3].astype(int) - encode_srgb8(want).astype(int))[mask]
    assert lsb.max() <= 1, lsb.max()
    assert refl[mask].max() > 0.05 and (f * refl)[mask].max() > 1e-3  # the reflection shows
    assert set(frame.gpu_ms) >= {"forward", "water"}


def test_pool_of_known_depth_attenuates_by_beer_lambert(renderer):
    """No reflection (nothing above the water, a black sky) and no in-scattering: the floor
    seen through D of water is (1 − F) L e^{−σ d}, d = D / |v_y|."""
    sigma = np.array([1.2, 0.5, 0.15])
    water = Water(height=0.0, size=3.0, absorption=tuple(sigma), scattering=(0.0, 0.0, 0.0))
    r = renderer(W, H)
    dry = r.render(pool(None, above=False), CAMERA).linear[..., :3].astype(np.float64)
    wet = r.render(pool(water, above=False), CAMERA).linear[..., :3].astype(np.float64)
    mask, _, _, d = on_surface(water, np.ones((H, W)))  # nothing above: every ray meets it
    v_y = -d[..., 1]
    f = fresnel.fresnel_unpolarized(v_y, water.ior)[..., None]
    want = (1 - f) * dry * np.exp(-sigma * (DEPTH / v_y)[..., None])
    assert mask.mean() > 0.3
    err = np.abs(wet - want)[mask].max()
    assert err < 1e-3, f"max error {err:.2e} in linear radiance"
    transmitted = np.exp(-sigma * (DEPTH / v_y)[..., None])[mask]
    assert transmitted.min() < 0.35  # the attenuation is large enough to mean something


def test_schlick_option(renderer):
    water = Water(
        size=3.0, absorption=(0.0, 0.0, 0.0), scattering=(0.0, 0.0, 0.0), fresnel="schlick"
    )
    frame = renderer(W, H).render(pool(water), CAMERA)
    mask, _, _, d = on_surface(water, frame.depth.astype(np.float64))
    cos_theta = np.clip(-d[..., 1], 0, 1)[..., None]
    f = water.f0 + (1 - water.f0) * (1 - cos_theta) ** 5
    refl, refr = (frame.water[k][..., :3].astype(np.float64) for k in ("reflection", "refraction"))
    want = f * refl + (1 - f) * refr
    assert np.abs(frame.linear[..., :3] - want)[mask].max() < 1e-3


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"ior": 0.0}, "ior"),
        ({"ior": -1.33}, "ior"),
        ({"absorption": (-0.1, 0.0, 0.0)}, "absorption"),
        ({"scattering": (0.0, math.nan, 0.0)}, "scattering"),
        ({"size": 0.0}, "size"),
        ({"fresnel": "fast"}, "fresnel"),
    ],
)
def test_bad_water_is_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Water(**kwargs)


def test_water_frames_that_cannot_be_drawn_are_refused(renderer):
    with pytest.raises(TypeError, match="water"):
        Scene(water=1.0)  # type: ignore[arg-type]
    for technique in ("deferred", "path"):
        with pytest.raises(ValueError, match="forward technique"):
            renderer(W, H).render(pool(Water()), CAMERA, technique=technique)
    both = pool(Water())
    both.add(plane(1.0), Material.mirror(), translate((0.0, 2.0, -2.0)))
    with pytest.raises(ValueError, match="not both"):
        renderer(W, H).render(both, CAMERA)


def test_builtin_water_scene(renderer):
    """``vkrender render water``: the pool scene, forward; its surface is the same mix."""
    from vkrender.io.scene_sources import load

    loaded = load("water")
    assert loaded.technique == "forward" and loaded.scene.water is not None
    frame = renderer(W, H).render(loaded.scene, loaded.camera)
    mask, want = fresnel_mix(frame, loaded.scene.water, loaded.camera)
    assert mask.mean() > 0.1
    assert np.abs(frame.linear[..., :3] - want)[mask].max() < 1e-3
