"""The forward renderer against independent numpy ray-cast references (SPEC §3, §4).

Geometry is compared exactly: the reference ray-casts the very triangles the GPU rasterises
(world space, float64), and shades with the formulas in tests/reference/shading.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from reference import color as ref_color
from reference import raycast
from reference import shading as ref_shading
from vkrender import Camera, Material, PointLight, Scene, uv_sphere
from vkrender.scene import plane
from vkrender.scene.transforms import rotate_y, scale, translate

SIZE = 256
CAMERA = Camera(eye=(0.0, 0.4, 3.2), target=(0.0, 0.0, 0.0), fov_y_deg=45.0, near=0.1, far=20.0)
LIGHT = PointLight((1.5, 2.0, 2.5), color=(1.0, 0.9, 0.8), intensity=6.0)
MATERIAL = Material(albedo=(0.6, 0.3, 0.2), f0=0.04, shininess=32)
AMBIENT = (0.03, 0.04, 0.05)


def world_mesh(mesh, transform):
    """Positions and normals in world space, written here from the formulas (not vkrender)."""
    p = np.c_[mesh.positions.astype(np.float64), np.ones(mesh.vertex_count)] @ transform.T
    normal_m = np.linalg.inv(transform[:3, :3]).T
    n = mesh.normals.astype(np.float64) @ normal_m.T
    return p[:, :3], n / np.linalg.norm(n, axis=1, keepdims=True)


def reference(mesh, transform, shading, material=MATERIAL, lights=(LIGHT,)):
    pos, nrm = world_mesh(mesh, transform)
    return raycast.render_reference(
        pos,
        nrm,
        mesh.indices,
        **raycast.camera_view(CAMERA, SIZE, SIZE),
        kd=material.albedo,
        f0=material.f0,
        shininess=material.shininess,
        lights=[ref_shading.PointLight(l.position, l.radiance, l.range) for l in lights],
        ambient=AMBIENT,
        shading=shading,
    )


def one_object_scene(mesh, transform, material=MATERIAL) -> Scene:
    scene = Scene(ambient=AMBIENT, background=(0.0, 0.0, 0.0))
    scene.add(mesh, material, transform)
    scene.add_light(LIGHT)
    return scene


def corner_triangles(mesh, transform) -> np.ndarray:
    """Triangle hit through each pixel corner (H, W, 4), to find pixels inside one triangle."""
    pos, _ = world_mesh(mesh, transform)
    out = []
    for corner in raycast.PIXEL_CORNERS:
        o, d = raycast.camera_rays(
            CAMERA.eye, CAMERA.target, CAMERA.up, CAMERA.fov_y_deg, SIZE, SIZE, corner
        )
        out.append(raycast.ray_mesh(o, d, pos, mesh.indices)[1])
    return np.stack(out, axis=-1)


SPHERE = uv_sphere(1.0, 32, 16)


@pytest.fixture(scope="module")
def sphere_frames(renderer):
    r = renderer(SIZE, SIZE)
    scene = one_object_scene(SPHERE, np.eye(4))
    return {mode: r.render(scene, CAMERA, shading=mode) for mode in ("flat", "gouraud", "phong")}


@pytest.fixture(scope="module")
def sphere_refs():
    return {mode: reference(SPHERE, np.eye(4), mode) for mode in ("flat", "gouraud", "phong")}


@pytest.fixture(scope="module")
def sphere_corners():
    return corner_triangles(SPHERE, np.eye(4))


def test_phong_sphere_matches_raycast(sphere_frames, sphere_refs, sphere_corners):
    """Phong: per-pixel lighting with interpolated normals, on pixels fully inside the
    silhouette. Tolerance: 2e-3 relative to the peak (float32 vs float64, 8-bit free)."""
    frame, ref = sphere_frames["phong"], sphere_refs["phong"].color
    inside = np.all(sphere_corners >= 0, axis=-1)
    assert inside.sum() > 0.3 * SIZE * SIZE
    err = np.abs(frame.linear[..., :3][inside] - ref[inside])
    assert err.max() < 2e-3 * ref[inside].max(), err.max()
    # Displayed bytes: the exact sRGB encode of the same radiance, within 1 LSB.
    want = ref_color.encode_srgb8(ref[inside])
    got = frame.color[..., :3][inside].astype(int)
    assert np.abs(got - want).max() <= 1
    assert np.all(frame.color[..., 3][inside] == 255)


def test_phong_sphere_matches_analytic_sphere(renderer):
    """A fine UV sphere (96×48) against the exact analytic sphere: only tessellation differs."""
    r = renderer(SIZE, SIZE)
    frame = r.render(one_object_scene(uv_sphere(1.0, 96, 48), np.eye(4)), CAMERA, shading="phong")
    ref = raycast.sphere_reference(
        (0.0, 0.0, 0.0),
        1.0,
        **raycast.camera_view(CAMERA, SIZE, SIZE),
        kd=MATERIAL.albedo,
        f0=MATERIAL.f0,
        shininess=MATERIAL.shininess,
        lights=[ref_shading.PointLight(LIGHT.position, LIGHT.radiance)],
        ambient=AMBIENT,
    )
    inside = ref.inside_mask
    err = np.abs(frame.linear[..., :3][inside] - ref.color[inside])
    peak = ref.color[inside].max()
    assert np.median(err) < 2e-3 * peak and err.max() < 3e-2 * peak, (np.median(err), err.max())


def test_depth_matches_raycast(sphere_frames, sphere_corners):
    o, d = raycast.camera_rays(CAMERA.eye, CAMERA.target, CAMERA.up, CAMERA.fov_y_deg, SIZE, SIZE)
    t, tri, _ = raycast.ray_mesh(o, d, SPHERE.positions.astype(np.float64), SPHERE.indices)
    want = raycast.depth_ndc(t, d, CAMERA.eye, CAMERA.target, CAMERA.near, CAMERA.far)
    depth = sphere_frames["phong"].depth
    hit = tri >= 0
    assert np.abs(depth[hit] - want[hit]).max() < 2e-5
    outside = np.all(sphere_corners < 0, axis=-1)
    assert np.all(depth[outside] == 1.0)
    # Coverage: the rasteriser and the ray caster disagree at most on silhouette pixels.
    silhouette = ~outside & ~np.all(sphere_corners >= 0, axis=-1)
    assert np.all((depth < 1.0)[~silhouette] == hit[~silhouette])


def test_gouraud_is_interpolated_vertex_lighting(sphere_frames, sphere_refs, sphere_corners):
    frame, ref = sphere_frames["gouraud"], sphere_refs["gouraud"].color
    inside = np.all(sphere_corners >= 0, axis=-1)
    err = np.abs(frame.linear[..., :3][inside] - ref[inside])
    assert err.max() < 2e-3 * ref[inside].max(), err.max()


def test_flat_is_constant_per_triangle(sphere_frames, sphere_refs, sphere_corners):
    """Flat: lit once per triangle (centroid, face normal); pixels whose four corners lie in
    the same triangle must equal that triangle's colour."""
    frame, ref = sphere_frames["flat"], sphere_refs["flat"]
    one_tri = np.all(sphere_corners == sphere_corners[..., :1], axis=-1) & (
        sphere_corners[..., 0] >= 0
    )
    assert one_tri.sum() > 0.2 * SIZE * SIZE
    got = frame.linear[..., :3][one_tri]
    err = np.abs(got - ref.color[one_tri])
    assert err.max() < 2e-3 * ref.color[one_tri].max(), err.max()
    tris = sphere_corners[..., 0][one_tri]
    for t in np.unique(tris)[:200]:
        block = got[tris == t]
        assert np.ptp(block, axis=0).max() == 0.0, f"triangle {t} not constant"


def test_shading_modes_differ_where_they_must(sphere_frames, sphere_corners):
    inside = np.all(sphere_corners >= 0, axis=-1)
    lin = {m: f.linear[..., :3][inside] for m, f in sphere_frames.items()}
    peak = lin["phong"].max()
    for a, b in (("flat", "gouraud"), ("flat", "phong"), ("gouraud", "phong")):
        assert np.abs(lin[a] - lin[b]).mean() > 1e-3 * peak, (a, b)
    # Flat shows one colour per visible triangle; smooth modes vary inside triangles.
    n_flat = len(np.unique(lin["flat"].round(6), axis=0))
    n_phong = len(np.unique(lin["phong"].round(6), axis=0))
    assert n_flat <= SPHERE.triangle_count < n_phong


def test_plane_highlight_phong_vs_gouraud(renderer):
    """A 2-triangle plane under a close light: Phong shows the highlight between vertices,
    Gouraud cannot (its maximum sits in the interpolation of four vertex colours)."""
    r = renderer(SIZE, SIZE)
    mesh = plane(2.0)
    transform = translate((0.0, -0.5, 0.0))
    shiny = Material(albedo=(0.2, 0.2, 0.2), f0=0.5, shininess=200)
    light = PointLight((0.0, 0.2, 0.6), intensity=1.0)
    scene = Scene(ambient=AMBIENT)
    scene.add(mesh, shiny, transform)
    scene.add_light(light)
    for mode in ("phong", "gouraud"):
        frame = r.render(scene, CAMERA, shading=mode)
        ref = reference(mesh, transform, mode, material=shiny, lights=(light,)).color
        hit = np.isfinite(ref[..., 0])
        err = np.abs(frame.linear[..., :3][hit] - ref[hit])
        assert err.max() < 2e-3 * ref[hit].max(), (mode, err.max())
        if mode == "phong":
            phong_peak = frame.linear[..., :3][hit].max()
        else:
            assert frame.linear[..., :3][hit].max() < 0.5 * phong_peak


@pytest.mark.parametrize("blue_shininess", [16, 32], ids=["own-material", "shared-material"])
def test_instances_and_nonuniform_scale(renderer, blue_shininess):
    """Two instances of one mesh (one instanced draw), one squashed: the normal matrix
    (M^T)^-1 must keep its shading equal to the reference's transformed normals. With equal
    shininess the two materials differ in albedo only, and the pass compiles the shared rest
    in (SHARED_MATERIAL); each instance must still get its own albedo."""
    r = renderer(SIZE, SIZE)
    mesh = uv_sphere(1.0, 32, 16)
    left = translate((-0.9, 0.0, 0.0)) @ rotate_y(0.4) @ scale((0.5, 0.9, 0.35))
    right = translate((0.9, 0.0, 0.0)) @ scale(0.6)
    blue = Material(albedo=(0.1, 0.2, 0.7), f0=0.04, shininess=blue_shininess)
    scene = Scene(ambient=AMBIENT)
    scene.add(mesh, MATERIAL, left)
    scene.add(mesh, blue, right)
    scene.add_light(LIGHT)
    refs = []
    for transform, mat in ((left, MATERIAL), (right, blue)):
        inside = np.all(corner_triangles(mesh, transform) >= 0, axis=-1)
        assert inside.sum() > 1000
        refs.append((reference(mesh, transform, "phong", material=mat).color, inside))
    for technique in ("forward", "deferred"):
        frame = r.render(scene, CAMERA, technique=technique)
        for ref, inside in refs:
            err = np.abs(frame.linear[..., :3][inside] - ref[inside])
            # deferred: albedo stored in 8-bit sRGB (≤ half a step, 0.2% of dark tones)
            tol = 2e-3 if technique == "forward" else 8e-3
            assert err.max() < tol * ref[inside].max(), (technique, err.max())


def test_background_and_linear_output(renderer):
    r = renderer(64, 48)
    scene = Scene(ambient=AMBIENT, background=(0.2, 0.1, 0.0))
    scene.add(uv_sphere(0.1, 8, 4), MATERIAL, translate((0.0, 0.0, -50.0)))
    frame = r.render(scene, CAMERA)
    corner = frame.color[0, 0]
    want = ref_color.encode_srgb8(np.array([0.2, 0.1, 0.0]))
    assert np.abs(corner[:3].astype(int) - want).max() <= 1
    assert np.allclose(frame.linear[0, 0, :3], (0.2, 0.1, 0.0))
    assert frame.color.shape == (48, 64, 4) and frame.linear.shape == (48, 64, 4)
    assert frame.depth.shape == (48, 64)


def test_prepared_frame_resubmits_without_rerecording(renderer):
    r = renderer(64, 64)
    scene = one_object_scene(SPHERE, np.eye(4))
    prepared = r.prepare(scene, CAMERA)
    try:
        prepared.run()
        first = prepared.frame()
        prepared.run()
        second = prepared.frame()
        assert np.array_equal(first.color, second.color)
        moved = Camera(eye=(0.0, 3.0, 0.5), target=(0.0, 0.0, 0.0))
        prepared.set_camera(moved)
        prepared.run()
        assert not np.array_equal(prepared.frame().color, first.color)
        assert set(first.gpu_ms) == {"forward", "readback"}
    finally:
        prepared.close()
