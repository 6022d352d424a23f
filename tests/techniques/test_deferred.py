"""Deferred shading: G-buffer contents, agreement with forward, tiled light culling (SPEC §6)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from reference import color as ref_color
from reference import raycast
from vkrender import Camera, Material, PointLight, Scene, default_scene, uv_sphere
from vkrender.errors import FormatError
from vkrender.gpu._vk import vk
from vkrender.gpu.renderpass import Attachment, RenderPass
from vkrender.scene import plane
from vkrender.scene.transforms import translate
from vkrender.scene.workloads import many_lights

W, H = 320, 180


def silhouette_edges(depth: np.ndarray) -> np.ndarray:
    """Pixels next to a depth discontinuity (object edges), where rasterisation of the
    forward pass and the G-buffer pass may differ in which surface covers the pixel."""
    d = np.pad(depth, 1, mode="edge")
    jump = np.zeros_like(depth, dtype=bool)
    for dy, dx in ((0, 1), (1, 0), (2, 1), (1, 2)):
        jump |= np.abs(d[dy : dy + depth.shape[0], dx : dx + depth.shape[1]] - depth) > 1e-3
    return jump


@pytest.mark.parametrize("shadows", [False, True], ids=["unshadowed", "shadowed"])
def test_forward_and_deferred_agree(renderer, shadows):
    """Several materials and lights: mean |Δ| < 0.5/255 over the image; the largest
    differences are explained as 1-LSB rounding (8-bit albedo in the G-buffer, position
    from depth) or object edges.

    Measured (untextured default scene without shadows, 320×180): mean 0.27 LSB, max 1 LSB
    everywhere including the 2.6% edge pixels, 48% of pixels 1 LSB off in some channel (the
    albedo quantisation); linear radiance off edges within 7e-4 of the peak. With the
    default scene's shadows: mean 0.33 LSB, and 3 of 56,102 pixels off edges 2-3 LSB apart,
    in penumbrae, where one of the 20 PCF taps falls on the other side (forward interpolates
    the position, deferred rebuilds it from depth); so there at most 0.1 % of them may
    differ by up to 3."""
    scene, camera = default_scene(textures=False)
    if not shadows:
        scene.lights = [dataclasses.replace(light, shadows=False) for light in scene.lights]
    r = renderer(W, H)
    fwd = r.render(scene, camera, technique="forward")
    dfr = r.render(scene, camera, technique="deferred")
    diff = np.abs(fwd.color[..., :3].astype(int) - dfr.color[..., :3].astype(int))
    edges = silhouette_edges(fwd.depth)
    assert diff.mean() < 0.5, diff.mean()
    if shadows:
        assert diff[~edges].max() <= 3, diff[~edges].max()
        assert (diff[~edges].max(-1) > 1).mean() < 1e-3
    else:
        assert diff[~edges].max() <= 1, diff[~edges].max()
    assert np.array_equal(fwd.depth, dfr.depth)
    lin_f, lin_d = fwd.linear[..., :3][~edges], dfr.linear[..., :3][~edges]
    assert np.abs(lin_f - lin_d).max() < 1e-2 * lin_f.max()


@pytest.mark.parametrize("fmt, tol", [("rgba16f", 1e-3), ("rgba32f", 1e-6)])
def test_float_outputs_hold_the_clamped_radiance(renderer, fmt, tol):
    """A float output of the lighting pass holds the clamped linear radiance (within the
    format's precision), not encoded; encoding it gives the rgba8 image within 1 LSB."""
    scene, camera = default_scene()
    f = renderer(W, H, fmt).render(scene, camera, technique="deferred")
    rgba8 = renderer(W, H).render(scene, camera, technique="deferred")
    shown = f.color[..., :3].astype(np.float64)
    assert np.abs(shown - np.clip(f.linear[..., :3], 0.0, 1.0)).max() <= tol
    encoded = np.round(ref_color.linear_to_srgb(shown) * 255)
    assert np.abs(encoded - rgba8.color[..., :3]).max() <= 1


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_baked_lights_shade_like_the_light_buffer(renderer, technique):
    """Lights compiled into the pipeline (the default for up to 32) and read from the light
    buffer give the same image: the same maths on the same float32 values. Measured: equal
    to ~1e-7 of the peak in linear radiance, identical 8-bit colour."""
    scene, camera = default_scene()
    r = renderer(W, H)
    baked = r.render(scene, camera, technique=technique)
    buffer = r.render(scene, camera, technique=technique, bake_lights=False)
    peak = baked.linear[..., :3].max()
    assert peak > 0.1
    assert np.abs(baked.linear - buffer.linear).max() < 1e-5 * peak
    assert np.abs(baked.color.astype(int) - buffer.color.astype(int)).max() <= 1
    if technique == "deferred":
        count = baked.gbuffer["light_count"]
        assert np.array_equal(count, buffer.gbuffer["light_count"])
        assert count.max() == len(scene.lights)


def test_gbuffer_matches_reference(renderer):
    """A sphere over a plane: normals of the sphere, depth of the plane, albedo, ids."""
    sphere = uv_sphere(1.0, 32, 16)
    floor = plane(8.0)
    red = Material(albedo=(0.7, 0.1, 0.05))
    grey = Material(albedo=(0.5, 0.5, 0.5))
    scene = Scene()
    scene.add(sphere, red, translate((0.0, 1.0, 0.0)))
    scene.add(floor, grey)
    scene.add_light(PointLight((2.0, 4.0, 3.0), intensity=5.0))
    camera = Camera(eye=(0.0, 2.5, 5.0), target=(0.0, 0.7, 0.0), fov_y_deg=50.0)
    frame = renderer(W, H).render(scene, camera, technique="deferred")
    g = frame.gbuffer
    assert set(g) == {"albedo", "normal", "instance", "depth", "light_count"}

    o, d = raycast.camera_rays(camera.eye, camera.target, camera.up, camera.fov_y_deg, W, H)
    pos = sphere.positions.astype(np.float64) + (0.0, 1.0, 0.0)
    t_s, tri, bary = raycast.ray_mesh(o, d, pos, sphere.indices)
    t_p = raycast.ray_plane(o, d, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    t_p = np.where(np.abs((o + t_p[..., None] * d)[..., [0, 2]]).max(axis=-1) <= 4.0, t_p, np.nan)
    on_sphere = tri >= 0
    on_plane = ~on_sphere & np.isfinite(t_p)
    interior = ~silhouette_edges(frame.depth)

    # Normals: barycentric interpolation of the sphere's vertex normals, normalised.
    n_ref = np.einsum(
        "...k,...kc->...c",
        bary[on_sphere],
        sphere.normals.astype(np.float64)[sphere.indices[tri[on_sphere]]],
    )
    n_ref /= np.linalg.norm(n_ref, axis=-1, keepdims=True)
    err = np.degrees(np.arccos(np.clip(np.sum(g["normal"][on_sphere] * n_ref, -1), -1, 1)))
    assert np.percentile(err, 99) < 0.05 and err.max() < 0.5, (np.percentile(err, 99), err.max())
    plane_px = on_plane & interior
    assert np.abs(g["normal"][plane_px] - (0.0, 1.0, 0.0)).max() < 1e-4

    # Depth of the plane: exact perspective depth of the ray-plane hit.
    want = raycast.depth_ndc(t_p, d, camera.eye, camera.target, camera.near, camera.far)
    assert np.abs(g["depth"][plane_px] - want[plane_px]).max() < 1e-6

    # Albedo rounded to 8-bit linear (half a step), ids by instance, background empty.
    for px, mat in ((on_sphere & interior, red), (plane_px, grey)):
        assert np.all(np.abs(g["albedo"][px] - mat.albedo) <= 0.5 / 255 + 1e-6)
    assert np.all(g["instance"][on_sphere & interior] == 0)
    assert np.all(g["instance"][plane_px] == 1)
    assert np.all(g["depth"][~on_sphere & ~np.isfinite(t_p) & interior] == 1.0)


@pytest.mark.parametrize("light_range", [None, 20.0], ids=["full-screen", "tiled"])
def test_only_pixels_showing_a_surface_are_lit(renderer, light_range):
    """A small ball off-centre; every pixel that shows no surface holds the background in
    colour and linear radiance and counts no lights. A light with a range takes the tiled
    compute pass, which runs over exactly the tiles (32×8) that show a surface (counted from
    the depth in numpy); without one, the full-screen fragment pass, whose depth test
    against the G-buffer keeps the sky unshaded."""
    from vkrender.techniques.deferred import TILE_H, TILE_W

    background = (0.05, 0.1, 0.2)
    scene = Scene(ambient=(0.03, 0.03, 0.03), background=background)
    scene.add(uv_sphere(0.3, 24, 12), Material(albedo=(0.8, 0.4, 0.1)), translate((1.2, 0.5, 0.0)))
    scene.add_light(PointLight((0.0, 3.0, 2.0), intensity=5.0, range=light_range))
    camera = Camera(eye=(0.0, 0.5, 4.0), target=(0.0, 0.5, 0.0), fov_y_deg=50.0)
    r = renderer(W, H)
    prepared = r.prepare(scene, camera, technique="deferred")
    try:
        assert prepared.binding.cull == (light_range is not None)
        prepared.run()
        frame = prepared.frame()
        lit = prepared.pass_.lit_tiles()
    finally:
        prepared.close()
    surface = frame.depth < 1.0
    if light_range is not None:
        padded = np.zeros((-(-H // TILE_H) * TILE_H, -(-W // TILE_W) * TILE_W), bool)
        padded[:H, :W] = surface
        tiles = padded.reshape(padded.shape[0] // TILE_H, TILE_H, -1, TILE_W).any(axis=(1, 3))
        assert 0 < tiles.sum() < 0.2 * tiles.size
        assert lit == tiles.sum()
    sky = ~surface
    sky_linear = np.tile(np.float32((*background, 1.0)), (sky.sum(), 1))
    assert np.array_equal(frame.linear[sky], sky_linear)
    want = np.round(ref_color.linear_to_srgb(np.array(background)) * 255)
    assert np.abs(frame.color[sky][:, :3].astype(int) - want).max() <= 1
    assert frame.gbuffer["light_count"][sky].max() == 0
    assert frame.gbuffer["light_count"][surface].min() == 1


@pytest.mark.parametrize("count", [256, 1024])
def test_tiled_culling_matches_brute_force(renderer, count):
    """Culling is exact where light ranges are (attenuation reaches 0 at the range), so the
    image must equal brute force up to float summation order: ≤ 1 LSB, mean < 0.01 LSB.
    Tiles must also skip most lights, or there was no culling."""
    scene, camera = many_lights(count)
    r = renderer(W, H)
    tiled = r.render(scene, camera, technique="deferred", culling="tiled")
    brute = r.render(scene, camera, technique="deferred", culling="none")
    diff = np.abs(tiled.color.astype(int) - brute.color.astype(int))
    assert diff.max() <= 1 and diff.mean() < 0.01, (diff.max(), diff.mean())
    lin = np.abs(tiled.linear - brute.linear).max()
    assert lin < 1e-4 * max(1.0, brute.linear.max()), lin
    covered = tiled.depth < 1.0
    per_pixel = tiled.gbuffer["light_count"][covered]
    assert np.all(brute.gbuffer["light_count"][covered] == count)
    assert per_pixel.mean() < 0.2 * count, per_pixel.mean()
    # Conservative: every light whose range reaches a pixel's surface was kept for it.
    pos = world_positions(tiled.depth, camera, W, H)
    lights = np.array([l.position for l in scene.lights])
    sample = np.argwhere(covered)[::97]
    for y, x in sample:
        reach = np.linalg.norm(lights - pos[y, x], axis=1) < 2.5
        assert tiled.gbuffer["light_count"][y, x] >= reach.sum()


def world_positions(depth: np.ndarray, camera: Camera, w: int, h: int) -> np.ndarray:
    """World position of each pixel from depth, by the reference ray caster's geometry."""
    o, d = raycast.camera_rays(camera.eye, camera.target, camera.up, camera.fov_y_deg, w, h)
    fwd = np.asarray(camera.target, float) - np.asarray(camera.eye, float)
    fwd /= np.linalg.norm(fwd)
    n, f = camera.near, camera.far
    dist = n * f / (f - depth.astype(np.float64) * (f - n))
    t = dist / np.sum(d * fwd, axis=-1)
    return o + t[..., None] * d


def test_deferred_rejects_shading_modes_it_cannot_do(renderer):
    scene, camera = default_scene()
    with pytest.raises(ValueError, match="forward"):
        renderer(32, 32).render(scene, camera, shading="flat", technique="deferred")
    with pytest.raises(ValueError, match="culling 'clustered'"):
        renderer(32, 32).render(scene, camera, technique="deferred", culling="clustered")


def test_output_format_without_storage_fails_clearly(renderer):
    scene, camera = default_scene()
    with pytest.raises(FormatError, match="attachment 'color'.*rgb565"):
        renderer(32, 32, "rgb565").render(scene, camera, technique="deferred")


def test_unrenderable_attachment_fails_before_any_vulkan_object(renderer, monkeypatch):
    """RGB8 is not a colour-attachment format on lavapipe: the check names the attachment
    and runs before vkCreateRenderPass (nothing is created)."""
    device = renderer(32, 32).device
    created = []
    monkeypatch.setattr(vk, "vkCreateRenderPass", lambda *a: created.append(a))
    with pytest.raises(FormatError, match="attachment 'albedo'.*rgb8.*colour attachment"):
        RenderPass(device, colors=[Attachment("albedo", vk.VK_FORMAT_R8G8B8_UNORM)])
    assert not created


def test_debug_views_cli(tmp_path):
    import subprocess
    import sys

    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "vkrender",
            "render",
            "--technique",
            "deferred",
            "--debug-views",
            "--width",
            "96",
            "--height",
            "64",
            "--out",
            str(tmp_path / "r.png"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [
        "r.albedo.png",
        "r.depth.png",
        "r.instance.png",
        "r.light_count.png",
        "r.normal.png",
        "r.png",
    ]
