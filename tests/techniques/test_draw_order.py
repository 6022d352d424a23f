"""Opaque instances drawn nearest first (`vkrender.gpu_scene.draw_order`): the order the
draws are recorded in, and that the order changes no image.

The frames of a row of overlapping spheres listed near to far and far to near must agree
exactly (the depth test decides what shows, whatever comes first), and their depth must
match an independent ray cast of the spheres' triangles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from reference import raycast
from vkrender import Camera, Material, PointLight, Scene, uv_sphere
from vkrender.gpu_scene.draw_order import Run, front_to_back
from vkrender.scene.transforms import translate

SIZE = 160
CAMERA = Camera(eye=(0.0, 1.0, 6.0), target=(0.0, 0.0, 0.0), fov_y_deg=45.0, near=0.1, far=30.0)
SPHERE = uv_sphere(0.6, 24, 12)
# Four spheres in a receding row, each hiding part of the next.
CENTRES = [(0.3 * k, 0.0, 2.0 - 1.2 * k) for k in range(4)]


@dataclass(frozen=True)
class FakeDraw:
    instance_count: int
    first_index: int
    vertex_offset: int
    first_instance: int


def test_each_mesh_nearest_first_meshes_in_scene_order():
    a = FakeDraw(3, 0, 0, 0)  # mesh A: instances 0-2
    b = FakeDraw(2, 60, 10, 3)  # mesh B: instances 3-4
    a2 = FakeDraw(1, 0, 0, 5)  # mesh A again, another group of maps: instance 5
    centres = np.array(
        [[0, 0, -3], [0, 0, -1], [0, 0, -2], [0, 0, -9], [0, 0, -8], [0, 0, -0.5]], float
    )
    runs = front_to_back([a, b, a2], centres, (0.0, 0.0, 0.0))
    assert runs == [
        Run(a2, 5, 1),
        Run(a, 1, 2),  # instances 1 and 2, consecutive: one draw
        Run(a, 0, 1),
        Run(b, 4, 1),
        Run(b, 3, 1),
    ]


def test_consecutive_instances_stay_one_draw_and_large_meshes_keep_their_draws():
    d = FakeDraw(4, 0, 0, 0)
    centres = np.array([[0, 0, -k] for k in range(4)], float)
    assert front_to_back([d], centres, (0.0, 0.0, 1.0)) == [Run(d, 0, 4)]
    assert front_to_back([d], centres, (0.0, 0.0, -9.0)) == [Run(d, k, 1) for k in (3, 2, 1, 0)]
    assert front_to_back([d], centres, (0.0, 0.0, -9.0), limit=3) == [Run(d, 0, 4)]


def row_scene(order) -> Scene:
    scene = Scene(ambient=(0.05, 0.05, 0.05), background=(0.0, 0.0, 0.0))
    for k in order:
        albedo = (0.2 + 0.2 * k, 0.5, 0.8 - 0.15 * k)
        scene.add(SPHERE, Material(albedo=albedo, f0=0.04, shininess=32), translate(CENTRES[k]))
    scene.add_light(PointLight((2.0, 3.0, 4.0), color=(1.0, 1.0, 1.0), intensity=20.0))
    return scene


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_instance_order_changes_no_image(renderer, technique):
    r = renderer(SIZE, SIZE)
    near_first = r.render(row_scene([0, 1, 2, 3]), CAMERA, technique=technique, readback=True)
    far_first = r.render(row_scene([3, 2, 1, 0]), CAMERA, technique=technique, readback=True)
    assert np.array_equal(near_first.color, far_first.color)
    assert np.array_equal(near_first.depth, far_first.depth)
    o, d = raycast.camera_rays(CAMERA.eye, CAMERA.target, CAMERA.up, CAMERA.fov_y_deg, SIZE, SIZE)
    base = SPHERE.positions.astype(np.float64)
    positions = np.concatenate([base + np.asarray(c) for c in CENTRES])
    indices = np.concatenate([SPHERE.indices + k * SPHERE.vertex_count for k in range(4)])
    t, tri, _ = raycast.ray_mesh(o, d, positions, indices)
    want = raycast.depth_ndc(t, d, CAMERA.eye, CAMERA.target, CAMERA.near, CAMERA.far)
    hit = tri >= 0
    assert hit.mean() > 0.1  # the row fills a good part of the frame
    close = np.abs(far_first.depth[hit] - want[hit]) < 2e-5
    assert close.mean() > 0.98  # all but silhouette pixels
