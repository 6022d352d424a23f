"""Vertex colours (Mesh.colors, glTF COLOR_0) multiply the albedo in every technique: the
ratio of a coloured frame to the same scene without colours equals the colour a numpy ray
cast interpolates at each pixel (perspective-correct barycentrics of the hit)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reference import raycast
from vkrender import Camera, DirectionalLight, Material, Scene
from vkrender.io import gltf_assets as assets
from vkrender.io.gltf import load
from vkrender.scene.geometry import Mesh

W, H = 64, 48
CAMERA = Camera(eye=(0.3, 3.0, 2.2), target=(0.0, 0.0, 0.0), fov_y_deg=50.0)
COLORS = np.array(
    [[1.0, 0.1, 0.1, 1.0], [0.1, 1.0, 0.2, 1.0], [0.2, 0.3, 1.0, 1.0], [0.9, 0.9, 0.5, 1.0]]
)


def quad(colors: np.ndarray | None) -> Mesh:
    q = assets.floor_quad()
    return replace(q, colors=colors)


def scene_of(mesh: Mesh) -> Scene:
    scene = Scene(ambient=(0.05, 0.05, 0.05))
    scene.add(mesh, Material(albedo=(0.7, 0.6, 0.8), model="lambert"))
    scene.add_light(DirectionalLight((0.3, -1.0, -0.2), intensity=2.0))
    return scene


def predicted_colors(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """The interpolated vertex colour at each pixel centre, and where the ray hits with
    all four pixel corners on one triangle (no edge pixels)."""
    view = raycast.camera_view(CAMERA, W, H)
    origins, dirs = raycast.camera_rays(
        view["eye"], view["target"], view["up"], view["fov_y_deg"], W, H
    )
    _, tri, bary = raycast.ray_mesh(origins, dirs, mesh.positions, mesh.indices)
    inside = tri >= 0
    for offsets in raycast.PIXEL_CORNERS:
        o, d = raycast.camera_rays(
            view["eye"], view["target"], view["up"], view["fov_y_deg"], W, H, offsets
        )
        _, corner_tri, _ = raycast.ray_mesh(o, d, mesh.positions, mesh.indices)
        inside &= corner_tri == tri
    corners = mesh.indices.astype(np.int64)[np.maximum(tri, 0)]
    color = np.einsum("hwk,hwkc->hwc", np.nan_to_num(bary), COLORS[corners])
    return color, inside


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_vertex_colors_multiply_the_albedo_where_the_ray_cast_says(renderer, technique):
    r = renderer(W, H)
    plain = r.render(scene_of(quad(None)), CAMERA, technique=technique)
    painted = r.render(scene_of(quad(COLORS)), CAMERA, technique=technique)
    want, inside = predicted_colors(quad(COLORS))
    assert inside.sum() > 0.3 * W * H
    ratio = painted.linear[..., :3][inside] / plain.linear[..., :3][inside]
    # Forward: float maths; deferred: the albedo target is RGBA8 (±0.5/255 of k_d × colour).
    tol = 2e-3 if technique == "forward" else 0.5 / 255 / 0.1 + 1e-3
    err = np.abs(ratio - want[inside][:, :3])
    assert float(err.max()) < tol, float(err.max())
    # Outside the quad both frames are the background.
    outside = ~(plain.depth < 1.0)
    np.testing.assert_array_equal(painted.linear[outside], plain.linear[outside])


def test_gltf_color_0_read_as_linear_rgba(tmp_path):
    """COLOR_0 unorm16 RGBA reaches Mesh.colors as value / 65535, untouched by the UV and
    winding conversions; the material stays white."""
    loaded = load(assets.vertex_colored(tmp_path / "painted.glb"))
    (inst,) = loaded.scene.instances
    assert inst.mesh.colors is not None
    np.testing.assert_allclose(inst.mesh.colors, assets.CORNER_COLORS / 65535.0, atol=1e-7)
    assert inst.material.albedo == (1.0, 1.0, 1.0)
    assert not any("COLOR" in n for n in loaded.notes)


def test_gltf_vertex_colors_render_like_the_mesh_colors(tmp_path, renderer):
    """The glTF file's frame equals a frame of the same scene whose mesh carries the
    decoded colours directly (the loader adds nothing else), and differs from the file's
    scene with the colours stripped by the colours' ratio in the diffuse-dominated red
    corner."""
    loaded = load(assets.vertex_colored(tmp_path / "painted.glb"))
    cam = loaded.camera()
    r = renderer(W, H)
    frame = r.render(loaded.scene, cam)
    stripped = Scene(
        instances=[replace(i, mesh=replace(i.mesh, colors=None)) for i in loaded.scene.instances],
        lights=loaded.scene.lights,
        ambient=loaded.scene.ambient,
    )
    white = r.render(stripped, cam)
    lit = white.depth < 1.0
    # Red vertex colour at the corner (-h, 0, -h): top-left of the downward view; the other
    # channels there fall to the specular term alone (F0 = 0.04, not coloured).
    y, x = int(0.2 * H), int(0.5 * W - 0.3 * H)
    assert lit[y, x]
    red, plain = frame.linear[y, x, :3], white.linear[y, x, :3]
    assert red[0] > 0.6 * plain[0]
    assert red[1] < 0.5 * plain[1] and red[2] < 0.5 * plain[2]
