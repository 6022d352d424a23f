"""Omnidirectional shadows: a point light's distance cube map, sampled with bias and PCF.

The reference is geometry in numpy: each plane pixel's point (the camera ray through the
pixel centre meets the plane) is in shadow when the segment from it to the light passes
through the sphere (analytic). The GPU's shadow is read from the linear radiance against
the same frame rendered without shadows.
"""

from __future__ import annotations

import numpy as np
import pytest

from vkrender import Camera, Material, PointLight, Scene, plane, uv_sphere
from vkrender.scene.transforms import translate

W, H = 160, 120
CENTRE, RADIUS = np.array([0.0, 1.0, 0.0]), 0.5
LIGHT = np.array([0.4, 3.0, 0.3])
CAMERA = Camera(eye=(0.0, 5.0, 5.0), target=(0.0, 0.0, -0.5), fov_y_deg=50.0)
# Where light and shade may disagree: segments passing within BAND of the sphere's surface
# (PCF reaches 1.5 texels of a 512² face, ~0.01 here; the tessellated sphere is inscribed,
# 0.004 inside; plus a pixel's footprint).
BAND = 0.04


def _scene(shadows: bool, sphere: bool = True) -> Scene:
    scene = Scene(ambient=(0.02, 0.02, 0.02), background=(0.0, 0.0, 0.0))
    scene.add(plane(8.0), Material(albedo=(0.6, 0.6, 0.6), shininess=16))
    if sphere:
        scene.add(uv_sphere(RADIUS, 48, 24), Material(albedo=(0.8, 0.3, 0.2)), translate(CENTRE))
    scene.add_light(PointLight(tuple(LIGHT), intensity=12.0, shadows=shadows))
    return scene


def _plane_points() -> tuple[np.ndarray, np.ndarray]:
    """(H, W, 3) points where each pixel-centre ray meets the plane y = 0, and (H, W) the
    pixels whose nearest hit is that plane (not the sphere, not the sky)."""
    inv = np.linalg.inv(CAMERA.view_projection(W / H))
    x = (np.arange(W) + 0.5) / W * 2 - 1
    y = (np.arange(H) + 0.5) / H * 2 - 1
    nx, ny = np.meshgrid(x, y)
    ends = []
    for z in (0.0, 1.0):
        p = np.stack([nx, ny, np.full_like(nx, z), np.ones_like(nx)], -1) @ inv.T
        ends.append(p[..., :3] / p[..., 3:])
    o, d = ends[0], ends[1] - ends[0]
    t = -o[..., 1] / d[..., 1]
    points = o + t[..., None] * d
    on_plane = (t > 0) & (np.abs(points[..., 0]) < 4) & (np.abs(points[..., 2]) < 4)
    # The sphere in front of the plane hides it.
    oc = o - CENTRE
    a = np.sum(d * d, -1)
    b = np.sum(oc * d, -1)
    disc = b * b - a * (np.sum(oc * oc, -1) - RADIUS**2)
    hidden = (disc > 0) & ((-b - np.sqrt(np.maximum(disc, 0))) / a < t)
    return points, on_plane & ~hidden


def _occlusion(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Whether the segment point → light passes through the sphere, and whether it passes
    within BAND of its surface (either answer is right there)."""
    seg = LIGHT - points
    length2 = np.sum(seg * seg, -1)
    s = np.clip(np.sum((CENTRE - points) * seg, -1) / length2, 0.0, 1.0)
    closest = np.linalg.norm(points + s[..., None] * seg - CENTRE, axis=-1)
    return closest < RADIUS, np.abs(closest - RADIUS) < BAND


@pytest.mark.parametrize(
    "technique,bake", [("forward", True), ("deferred", True), ("forward", False)]
)
def test_the_sphere_shadows_what_a_ray_test_marks_occluded(renderer, technique, bake) -> None:
    r = renderer(W, H)
    lit = r.render(_scene(False), CAMERA, technique=technique, bake_lights=bake).linear
    shaded = r.render(_scene(True), CAMERA, technique=technique, bake_lights=bake).linear
    points, on_plane = _plane_points()
    occluded, band = _occlusion(points)
    ratio = shaded[..., :3].sum(-1) / np.maximum(lit[..., :3].sum(-1), 1e-12)
    dark = ratio < 0.5  # what is left is the ambient term (~3 % of the direct light here)
    agree = (dark == occluded) | band
    plane_px = on_plane.sum()
    assert occluded[on_plane].sum() > 100  # the shadow is in view
    assert (dark == occluded)[on_plane].mean() >= 0.99
    assert agree[on_plane].all(), np.argwhere(on_plane & ~agree)[:5]
    # Outside the shadow and its band the light is untouched: no acne on the lit plane.
    clear = on_plane & ~occluded & ~band
    assert np.abs(ratio[clear] - 1.0).max() < 1e-4, plane_px


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_no_shadow_acne_on_a_plane_with_nothing_above_it(renderer, technique) -> None:
    """A shadow-casting light over an empty plane: the plane's pixels are the same bytes
    as without shadows, so no dark speckle (zero pixels darker by more than 1 LSB)."""
    r = renderer(W, H)
    lit = r.render(_scene(False, sphere=False), CAMERA, technique=technique).color
    shaded = r.render(_scene(True, sphere=False), CAMERA, technique=technique).color
    _, on_plane = _plane_points()
    darker = lit[..., :3].astype(int) - shaded[..., :3].astype(int)
    assert on_plane.sum() > 0.3 * W * H
    assert int((darker.max(-1) > 1)[on_plane].sum()) == 0
