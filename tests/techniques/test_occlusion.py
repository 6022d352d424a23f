"""Two-phase GPU occlusion culling: the culled render equals the unculled one pixel for
pixel while drawing fewer instances, over frames of a moving camera (so the early phase
draws last frame's visible set from a new view)."""

from __future__ import annotations

import numpy as np
import pytest

from vkrender.scene.workloads import occluded_city, occluded_city_camera
from vkrender.techniques.occlusion import instance_spheres

W, H = 160, 90


def test_culled_frames_equal_unculled_frames_and_draw_fewer(renderer) -> None:
    r = renderer(W, H)
    scene, camera = occluded_city()
    n = len(scene.instances)
    with (
        r.prepare(scene, camera) as plain,
        r.prepare(scene, camera, occlusion_culling=True) as culled,
    ):
        for f, t in enumerate((0.0, 0.35, 0.7, 1.05, 1.4)):
            cam = occluded_city_camera(t)
            got, want = [], []
            for prepared, out in ((culled, got), (plain, want)):
                prepared.set_camera(cam)
                prepared.run()
                out.append(prepared.frame())
            a, b = got[0], want[0]
            np.testing.assert_array_equal(a.color, b.color, err_msg=f"frame {f}")
            np.testing.assert_array_equal(a.linear, b.linear, err_msg=f"frame {f}")
            np.testing.assert_array_equal(a.depth, b.depth, err_msg=f"frame {f}")
            stats = a.culling
            assert stats["instances"] == n
            assert stats["drawn"] + stats["culled"] == n
            assert stats["drawn"] == stats["early"] + stats["late"]
            if f == 0:
                assert stats["early"] == 0  # nothing was visible before the first frame
            elif f >= 2:
                # the early phase draws last frame's visible set; most towers are culled
                assert stats["early"] > 0 and stats["culled"] > n // 2, stats
            # the towers seen through the gaps are drawn: the walls and ground at least
            assert stats["drawn"] >= 4


def test_culling_is_forward_only(renderer) -> None:
    r = renderer(W, H)
    scene, camera = occluded_city(count=8)
    with pytest.raises(ValueError, match="occlusion_culling.*forward"):
        r.prepare(scene, camera, technique="deferred", occlusion_culling=True)


def test_instance_spheres_bound_every_transformed_vertex(renderer) -> None:
    """Each instance's world-space sphere contains its mesh's vertices after its matrix
    (checked in float64 from the scene, independently of the uploaded buffers)."""
    from vkrender.gpu_scene.prepared import PreparedScene

    scene, _ = occluded_city(count=30)
    r = renderer(W, H)
    buffers = PreparedScene(r.device, scene)
    try:
        spheres = instance_spheres(buffers).astype(np.float64)
    finally:
        buffers.close()
    by_mesh: dict[int, list] = {}
    for inst in scene.instances:  # the upload order: instances grouped by mesh
        by_mesh.setdefault(id(inst.mesh), []).append(inst)
    ordered = [inst for group in by_mesh.values() for inst in group]
    for inst, sphere in zip(ordered, spheres, strict=True):
        p = np.c_[inst.mesh.positions, np.ones(len(inst.mesh.positions))] @ inst.transform.T
        assert (np.linalg.norm(p[:, :3] - sphere[:3], axis=1) <= sphere[3]).all()


def test_a_camera_among_the_instances_culls_nothing_it_sees(renderer) -> None:
    """spheres-1080p seen from among the spheres, moving: the eye is inside the bounding box
    of sphere (1, 1) (centre (-3.75, 0.5, -3.75), not inside the sphere), whose box reaches
    behind the near plane, and spheres near and far hide others; the same images, and the
    hidden spheres are culled."""
    from vkrender import Camera
    from vkrender.scene.workloads import spheres_1080p

    r = renderer(W, H)
    scene, _ = spheres_1080p()
    cams = [
        Camera(eye=(-4.15 + 0.02 * k, 0.9, -4.15), target=(-3.4, 0.2 + 0.1 * k, -3.0), near=0.05)
        for k in range(4)
    ]
    with (
        r.prepare(scene, cams[0]) as plain,
        r.prepare(scene, cams[0], occlusion_culling=True) as culled,
    ):
        for k, cam in enumerate(cams):
            frames = []
            for prepared in (culled, plain):
                prepared.set_camera(cam)
                prepared.run()
                frames.append(prepared.frame())
            np.testing.assert_array_equal(frames[0].color, frames[1].color, err_msg=f"{k}")
            np.testing.assert_array_equal(frames[0].depth, frames[1].depth, err_msg=f"{k}")
            if k:
                assert 0 < frames[0].culling["culled"], frames[0].culling


@pytest.mark.parametrize("transparent", [False, True])
def test_textured_and_transparent_scenes_cull_to_the_unculled_image(renderer, transparent) -> None:
    """A scene with texture maps draws each group of maps with its own set and constants,
    in the culled passes too (one indirect call a group; without them lavapipe crashed on
    the unbound set); transparent instances are drawn after the late pass, unculled."""
    from dataclasses import replace

    from vkrender import default_scene

    scene, camera = default_scene()  # textured: albedo and normal maps
    assert any(inst.material.albedo_texture is not None for inst in scene.instances)
    if transparent:
        first = scene.instances[0]
        scene.instances[0] = replace(first, material=replace(first.material, opacity=0.5))
    r = renderer(W, H)
    with (
        r.prepare(scene, camera) as plain,
        r.prepare(scene, camera, occlusion_culling=True) as culled,
    ):
        for t in (0.0, 0.5):
            cam = replace(camera, eye=tuple(np.asarray(camera.eye) + (t, 0.0, 0.0)))
            frames = []
            for prepared in (culled, plain):
                prepared.set_camera(cam)
                prepared.run()
                frames.append(prepared.frame())
            np.testing.assert_array_equal(frames[0].color, frames[1].color, err_msg=f"t={t}")
            assert frames[0].culling["drawn"] + frames[0].culling["culled"] == len(scene.instances)
