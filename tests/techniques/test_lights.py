"""Spot and directional lights (SPEC §3) rendered by the forward pass against the ray-cast
reference (tests/reference/raycast.py with tests/reference/shading.py's light terms).

The reference ray-casts the very triangles the GPU rasterises. Metric: the linear radiance's
relative error against max(|ref|, 1% of the image's peak), over pixels whose 8 neighbours also
hit the same surface (the silhouette and the horizon of the floor are left out).
"""

from __future__ import annotations

import numpy as np
import pytest

from reference import raycast
from reference import shading as ref_shading
from vkrender import Camera, DirectionalLight, Material, PointLight, Scene, SpotLight, uv_sphere
from vkrender.scene import plane
from vkrender.scene.transforms import translate

SIZE = 96
TOL = 1e-4
CAMERA = Camera(eye=(0.0, 2.2, 3.4), target=(0.0, 0.2, 0.0), fov_y_deg=50.0, near=0.1, far=30.0)
AMBIENT = (0.02, 0.02, 0.02)
FLOOR = Material(albedo=(0.6, 0.6, 0.55), f0=0.04, shininess=16)
BALL = Material(albedo=(0.7, 0.25, 0.15), f0=0.04, shininess=48)


def reference_light(light: PointLight | SpotLight | DirectionalLight) -> ref_shading.Light:
    """The same light in the reference's terms (cosines of the cone half-angles)."""
    if isinstance(light, DirectionalLight):
        return ref_shading.DirectionalLight(light.direction, light.radiance)
    if isinstance(light, SpotLight):
        return ref_shading.SpotLight(
            light.position,
            light.direction,
            light.radiance,
            np.cos(np.radians(light.inner_deg)),
            np.cos(np.radians(light.outer_deg)),
            light.range,
        )
    return ref_shading.PointLight(light.position, light.radiance, light.range)


def render_and_compare(
    renderer, lights: list, with_ball: bool, model: str | None = None, bake_lights: bool = True
) -> tuple[float, np.ndarray]:
    """Render a floor (and a ball) under ``lights``; (max relative error, reference image).
    ``bake_lights``: the lights compiled into the pipeline, or read from the light buffer."""
    scene = Scene(ambient=AMBIENT, background=(0.0, 0.0, 0.0))
    floor = plane(6.0)
    scene.add(floor, FLOOR)
    objects = [(floor, FLOOR, np.eye(4))]
    if with_ball:
        ball = uv_sphere(0.5, 48, 24)
        ball_mat = (
            BALL
            if model is None
            else Material(albedo=BALL.albedo, f0=0.5, roughness=0.4, model=model)
        )
        scene.add(ball, ball_mat, translate((0.3, 0.5, 0.2)))
        objects.append((ball, ball_mat, translate((0.3, 0.5, 0.2))))
    for light in lights:
        scene.add_light(light)
    frame = renderer(SIZE, SIZE).render(scene, CAMERA, bake_lights=bake_lights)
    ref_lights = [reference_light(light) for light in lights]
    rays = raycast.camera_rays(CAMERA.eye, CAMERA.target, CAMERA.up, CAMERA.fov_y_deg, SIZE, SIZE)
    want = np.full((SIZE, SIZE, 3), np.nan)
    depth = np.full((SIZE, SIZE), np.inf)
    nearest = np.full((SIZE, SIZE), -1)
    for k, (mesh, mat, transform) in enumerate(objects):
        pos = mesh.positions.astype(np.float64) + transform[:3, 3]
        common = dict(
            **raycast.camera_view(CAMERA, SIZE, SIZE),
            lights=ref_lights,
            ambient=AMBIENT,
        )
        if mat.model == "blinn_phong_normalized":
            material = dict(kd=mat.albedo, f0=mat.f0, shininess=mat.shininess)
        else:
            material = dict(
                model=mat.model, params=dict(kd=mat.albedo, f0=mat.f0, roughness=mat.roughness)
            )
        r = raycast.render_reference(
            pos, mesh.normals.astype(np.float64), mesh.indices, **common, **material
        )
        t = raycast.ray_mesh(*rays, pos, mesh.indices)[0]
        nearer = np.isfinite(t) & (t < depth)
        want[nearer], depth[nearer], nearest[nearer] = r.color[nearer], t[nearer], k
    same = np.zeros((SIZE, SIZE), bool)
    for k in range(len(objects)):
        same |= raycast.interior(nearest == k)
    got = frame.linear[..., :3].astype(np.float64)
    scale = np.maximum(np.abs(want[same]), 0.01 * np.max(want[same]))
    return float(np.max(np.abs(got[same] - want[same]) / scale)), want


def test_spot_light_cone_on_the_floor(renderer) -> None:
    """A spot light pointing down: full inside the inner cone, t² falloff to the outer cone,
    dark outside — the cone edge lies inside the image."""
    spot = SpotLight(
        (0.2, 2.5, 0.0), direction=(0.0, -1.0, -0.1), intensity=8.0, inner_deg=12.0, outer_deg=25.0
    )
    err, want = render_and_compare(renderer, [spot], with_ball=False)
    assert err < TOL, f"max relative error {err:.2e}"
    red = want[np.isfinite(want[..., 0])][:, 0]
    dark = AMBIENT[0] * FLOOR.albedo[0]
    falloff = (red > dark + 0.05 * (red.max() - dark)) & (red < dark + 0.5 * (red.max() - dark))
    assert red.max() > 0.5 and np.sum(red <= dark + 1e-9) > 100 and np.sum(falloff) > 50


def test_spot_light_with_range_and_a_ball(renderer) -> None:
    """A slanted spot with a range window (clamp(1-(d/r)^4, 0, 1)^2 / d²) lighting a ball."""
    spot = SpotLight(
        (-1.5, 2.0, 1.5),
        direction=(1.0, -1.2, -1.0),
        color=(1.0, 0.8, 0.6),
        intensity=10.0,
        inner_deg=10.0,
        outer_deg=35.0,
        range=5.0,
    )
    err, _ = render_and_compare(renderer, [spot], with_ball=True)
    assert err < TOL, f"max relative error {err:.2e}"


def test_directional_light(renderer) -> None:
    """A directional light: l = -direction everywhere, no falloff."""
    sun = DirectionalLight(direction=(-0.6, -1.0, -0.4), color=(1.0, 0.95, 0.85), intensity=1.2)
    err, want = render_and_compare(renderer, [sun], with_ball=True)
    assert err < TOL, f"max relative error {err:.2e}"


@pytest.mark.parametrize("bake_lights", [True, False], ids=["baked", "buffer"])
@pytest.mark.parametrize("model", [None, "ggx"])
def test_point_spot_and_directional_together(
    renderer, model: str | None, bake_lights: bool
) -> None:
    """Lights sum: one of each kind, with the lecture model and with GGX on the ball, the
    lights compiled into the pipeline and read from the light buffer."""
    lights = [
        PointLight((1.5, 1.5, 1.0), color=(0.4, 0.6, 1.0), intensity=3.0, range=6.0),
        SpotLight(
            (-1.0, 3.0, 0.0),
            direction=(0.3, -1.0, 0.0),
            intensity=9.0,
            inner_deg=15.0,
            outer_deg=30.0,
        ),
        DirectionalLight(direction=(0.0, -1.0, -1.0), intensity=0.5),
    ]
    err, _ = render_and_compare(
        renderer, lights, with_ball=True, model=model, bake_lights=bake_lights
    )
    assert err < TOL, f"max relative error {err:.2e}"
