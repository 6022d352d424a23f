"""Planar mirrors through the stencil (vkrender/techniques/mirror.py) against references
built independently of the mirror's passes:

* stencil: the mirror's visible pixels, from a deferred frame of the same scene with the
  mirror given an ordinary material (G-buffer instance id of the mirror, depth < 1);
* inside it: the mirrored world, built in numpy (every other instance's vertices and
  normals reflected about the plane, triangles re-wound, lights reflected) and rendered by
  the unreflected camera, times the tint;
* outside it: the scene without the mirror.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from vkrender import Camera, Material, PointLight, Scene
from vkrender.color import encode_srgb8
from vkrender.errors import FormatError
from vkrender.scene import plane, uv_sphere
from vkrender.scene.geometry import Mesh
from vkrender.scene.mirror import mirror_plane
from vkrender.scene.transforms import rotate_x, scale, translate

W, H = 160, 120
CAMERA = Camera(eye=(1.6, 1.4, 3.5), target=(-0.2, 0.8, -2.0), fov_y_deg=55.0, near=0.1, far=50.0)
TINT = (0.9, 0.85, 0.7)
MIRROR_Z = -2.0


def mirror_scene(tint: tuple[float, float, float] | None = TINT) -> Scene:
    """A 3×2 wall mirror at z = -2 facing +z (instance 0), a floor in front of it, spheres
    in front (one hiding part of the mirror), a red sphere behind it (never reflected)."""
    scene = Scene(ambient=(0.04, 0.04, 0.05), background=(0.1, 0.15, 0.2))
    wall = translate((0.0, 1.0, MIRROR_Z)) @ rotate_x(math.pi / 2) @ scale((1.5, 1.0, 1.0))
    mirror = Material.mirror(tint) if tint is not None else Material(albedo=(0.3, 0.3, 0.3))
    scene.add(plane(2.0, name="mirror"), mirror, wall)
    scene.add(plane(3.8, name="floor"), Material(albedo=(0.5, 0.45, 0.4)), translate((0, 0, 0.05)))
    ball = uv_sphere(0.35, 32, 16)
    for x, z, albedo in ((-0.8, -1.0, (0.8, 0.2, 0.2)), (0.6, -0.6, (0.2, 0.7, 0.3))):
        scene.add(ball, Material(albedo=albedo, shininess=32), translate((x, 0.35, z)))
    scene.add(ball, Material(albedo=(0.2, 0.3, 0.9)), translate((0.9, 1.2, 1.2)))  # hides a part
    scene.add(ball, Material(albedo=(1.0, 0.0, 0.0)), translate((0.0, 1.0, -3.0)))  # behind
    scene.add_light(PointLight((1.0, 2.5, 0.5), color=(1.0, 0.95, 0.9), intensity=3.0))
    scene.add_light(PointLight((-1.5, 1.5, 1.5), color=(0.6, 0.7, 1.0), intensity=1.5))
    return scene


def reflect_points(p: np.ndarray) -> np.ndarray:
    """About z = MIRROR_Z: (x, y, z) ↦ (x, y, 2·MIRROR_Z − z)."""
    out = np.array(p, dtype=np.float64)
    out[..., 2] = 2.0 * MIRROR_Z - out[..., 2]
    return out


def mirrored_world(scene: Scene) -> Scene:
    """Every instance in front of the mirror, reflected about its plane in world space, its
    triangles re-wound so their front faces stay front; the lights reflected too."""
    world = Scene(ambient=scene.ambient, background=scene.background)
    for inst in scene.instances[1:]:
        m = np.asarray(inst.transform, dtype=np.float64)
        p = inst.mesh.positions @ m[:3, :3].T + m[:3, 3]
        if p[:, 2].max() < MIRROR_Z:
            continue  # behind the mirror: clipped away in its reflection
        n = inst.mesh.normals @ np.linalg.inv(m[:3, :3])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        n[:, 2] = -n[:, 2]
        mesh = Mesh(reflect_points(p), n, inst.mesh.uvs, inst.mesh.indices[:, ::-1].copy())
        world.add(mesh, inst.material)
    for light in scene.lights:
        world.add_light(dataclasses.replace(light, position=tuple(reflect_points(light.position))))
    return world


def test_mirror_plane_of_the_scene():
    found = mirror_plane(mirror_scene())
    assert found is not None and found.instance == 0
    np.testing.assert_allclose(found.plane, (0.0, 0.0, 1.0, -MIRROR_Z), atol=1e-6)
    x = np.array([0.3, -0.2, 0.7, 1.0])
    np.testing.assert_allclose(found.reflection() @ x, [0.3, -0.2, 2 * MIRROR_Z - 0.7, 1.0])


def test_mirror_shows_the_reflected_scene_inside_its_stencil(renderer):
    r = renderer(W, H)
    scene = mirror_scene()
    frame = r.render(scene, CAMERA)
    assert frame.stencil is not None and frame.stencil.dtype == np.uint8
    marked = frame.stencil == 1
    assert set(np.unique(frame.stencil)) <= {0, 1}
    assert set(frame.gpu_ms) == {"forward", "mirror", "readback"}

    plain = r.render(mirror_scene(tint=None), CAMERA, technique="deferred")
    visible = (plain.gbuffer["instance"] == 0) & (plain.depth < 1.0)
    np.testing.assert_array_equal(marked, visible)
    assert 0.05 < marked.mean() < 0.6
    plain_scene = mirror_scene(tint=None)
    alone = dataclasses.replace(plain_scene, instances=plain_scene.instances[:1])
    whole = r.render(alone, CAMERA, technique="deferred").depth < 1.0
    assert np.all(whole[marked]) and whole.sum() > marked.sum() + 100  # the blue ball hides some

    reflected = r.render(mirrored_world(scene), CAMERA)
    want = np.asarray(TINT) * reflected.linear[..., :3].astype(np.float64)
    got = frame.linear[..., :3].astype(np.float64)
    err = np.abs(got - want)[marked].max(axis=-1)
    lsb = np.abs(frame.color[..., :3].astype(int) - encode_srgb8(want).astype(int))[marked]
    # Both routes project the same points (view V·R of x against V of R(x)): they agree to
    # float rounding (measured: 2.6e-6 at most, 0 LSB).
    assert err.max() < 1e-5, f"max error {err.max():.2e} in linear radiance"
    assert lsb.max() <= 1, f"{lsb.max()} LSB"
    assert reflected.linear[..., 0][marked].max() > 0.05  # the reflection shows something


def test_outside_the_stencil_the_frame_is_the_scene_without_the_mirror(renderer):
    r = renderer(W, H)
    scene = mirror_scene()
    frame = r.render(scene, CAMERA)
    without = dataclasses.replace(scene, instances=scene.instances[1:])
    plain = r.render(without, CAMERA)
    outside = frame.stencil == 0
    d = np.abs(frame.color[..., :3].astype(int) - plain.color[..., :3].astype(int))[outside]
    assert d.max() <= 1, d.max()
    np.testing.assert_allclose(frame.linear[outside], plain.linear[outside], rtol=1e-5, atol=1e-6)


def test_bad_mirrors_are_refused_before_any_gpu_work(renderer, monkeypatch):
    with pytest.raises(ValueError, match="not planar"):
        bent = Scene()
        bent.add(uv_sphere(1.0, 8, 4), Material.mirror())
        mirror_plane(bent)
    two = mirror_scene()
    two.add(plane(1.0), Material.mirror(), translate((0.0, 0.01, 0.0)))
    with pytest.raises(ValueError, match="one mirror"):
        renderer(W, H).render(two, CAMERA)
    with pytest.raises(ValueError, match="forward technique"):
        renderer(W, H).render(mirror_scene(), CAMERA, technique="deferred")
    r = renderer(W, H)
    offered = r.device.format_features
    monkeypatch.setattr(r.device, "format_features", lambda fmt: 0)
    with pytest.raises(FormatError, match="d32f_s8, d24_s8"):
        r.prepare(mirror_scene(), CAMERA)
    monkeypatch.setattr(r.device, "format_features", offered)
    with pytest.raises(ValueError, match="mirror_tint"):
        Material.mirror((1.2, 0.5, 0.5))
    with pytest.raises(ValueError, match="mirror_tint"):
        Material.mirror((-0.1, 0.5, 0.5))
