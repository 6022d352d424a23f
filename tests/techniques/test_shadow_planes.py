"""Shadows of directional and spot lights: a floor under a floating box, each floor pixel
classified lit or shadowed by a numpy ray test toward the light (the box's triangles),
against the frame with shadows on and off: at least 99 % agree, and where nothing is in
the way the frame with shadows equals the one without (no acne)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reference import raycast
from vkrender import Camera, DirectionalLight, Material, Scene, cube, plane
from vkrender.scene.lights import SpotLight
from vkrender.scene.transforms import transform_points, translate

W, H = 96, 72
CAMERA = Camera(eye=(2.5, 6.0, 6.5), target=(0.0, 0.0, 0.0), fov_y_deg=45.0)
BOX_AT = translate((0.3, 1.2, -0.2))
LIGHTS = {
    "directional": DirectionalLight((0.5, -1.0, 0.35), intensity=1.5, shadows=True),
    "spot": SpotLight((-0.8, 4.0, 0.5), (0.25, -1.0, -0.1), intensity=30.0,
                      inner_deg=45.0, outer_deg=55.0, shadows=True),
}  # fmt: skip


def scene_with(light, box: bool = True) -> Scene:
    scene = Scene(ambient=(0.05, 0.05, 0.05))
    scene.add(plane(8.0), Material(albedo=(0.8, 0.8, 0.8), model="lambert"))
    if box:
        scene.add(cube(1.0), Material(albedo=(0.6, 0.5, 0.4), model="lambert"), BOX_AT)
    scene.add_light(light)
    return scene


def predicted_shadow(kind: str) -> tuple[np.ndarray, np.ndarray]:
    """(floor pixels, shadowed): rays from the camera that hit the floor first, and whether
    the way from that floor point to the light crosses the box."""
    floor, box = plane(8.0), cube(1.0)
    box_p = transform_points(BOX_AT, box.positions)
    view = raycast.camera_view(CAMERA, W, H)
    o, d = raycast.camera_rays(view["eye"], view["target"], view["up"], view["fov_y_deg"], W, H)
    t_floor, tri_floor, _ = raycast.ray_mesh(o, d, floor.positions, floor.indices)
    t_box, _, _ = raycast.ray_mesh(o, d, box_p, box.indices)
    on_floor = (tri_floor >= 0) & ~(np.nan_to_num(t_box, nan=np.inf) < t_floor)
    x = o + np.nan_to_num(t_floor)[..., None] * d
    light = LIGHTS[kind]
    if kind == "directional":
        to_light = -np.asarray(light.direction, dtype=np.float64)
        to_light = np.broadcast_to(to_light / np.linalg.norm(to_light), x.shape)
        reach = np.full(x.shape[:2], np.inf)
    else:
        v = np.asarray(light.position) - x
        reach = np.linalg.norm(v, axis=-1)
        to_light = v / reach[..., None]
    t_hit, _, _ = raycast.ray_mesh(x + 1e-4 * to_light, to_light, box_p, box.indices)
    shadowed = np.nan_to_num(t_hit, nan=np.inf) < reach
    return on_floor, shadowed


@pytest.mark.parametrize("kind", ["directional", "spot"])
def test_shadow_falls_where_the_ray_test_says(renderer, kind):
    r = renderer(W, H)
    light = LIGHTS[kind]
    with_shadow = r.render(scene_with(light), CAMERA).linear[..., 0]
    without = r.render(scene_with(replace(light, shadows=False)), CAMERA).linear[..., 0]
    floor, shadowed = predicted_shadow(kind)
    ambient = 0.8 * 0.05
    lit_part = without - ambient
    judged = floor & (lit_part > 0.05)  # where the light reaches the floor at all
    assert judged.sum() > 0.4 * W * H and (judged & shadowed).sum() > 60
    dark = with_shadow < ambient + 0.5 * lit_part
    agree = float(np.mean(dark[judged] == shadowed[judged]))
    assert agree >= 0.99, agree
    # In the shadow, away from its edge (the filter's soft band), the floor keeps the
    # ambient term alone.
    core = judged & shadowed
    for _ in range(2):
        core = core & np.roll(core, 1, 0) & np.roll(core, -1, 0)
        core = core & np.roll(core, 1, 1) & np.roll(core, -1, 1)
    assert core.sum() > 20
    np.testing.assert_allclose(with_shadow[core], ambient, atol=2e-3)


@pytest.mark.parametrize("kind", ["directional", "spot"])
def test_no_acne_on_a_lit_plane(renderer, kind):
    r = renderer(W, H)
    light = LIGHTS[kind]
    with_shadow = r.render(scene_with(light, box=False), CAMERA).linear
    without = r.render(scene_with(replace(light, shadows=False), box=False), CAMERA).linear
    np.testing.assert_allclose(with_shadow, without, atol=1e-6, rtol=1e-6)


def test_deferred_matches_forward(renderer):
    r = renderer(W, H)
    scene = scene_with(LIGHTS["directional"])
    fwd = r.render(scene, CAMERA).linear[..., :3]
    dfr = r.render(scene, CAMERA, technique="deferred").linear[..., :3]
    # Deferred's albedo is 8-bit: compare the shadowed fraction, not the last bit.
    assert np.mean(np.abs(fwd - dfr) > 0.02) < 0.01
