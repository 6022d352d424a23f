"""Transparent materials (SPEC §1, §5): drawn after the opaque ones (in deferred: after the
lighting), back to front, blended "over" in linear space into the linear target, and encoded
to the display colour once."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reference.color import encode_srgb8
from vkrender import Camera, Material, PointLight, Scene, default_scene, plane
from vkrender.scene.transforms import translate

TOP = Camera(eye=(0.0, 4.0, 0.0), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), fov_y_deg=40.0)
W, H = 64, 48
CENTRE = (H // 2, W // 2)


def layered(*layers: tuple[tuple[float, float, float], float, float]) -> Scene:
    """An opaque green floor and square sheets above it: (colour, opacity, height) each, in
    the order given. Ambient 1 and Lambert, no lights: each surface's radiance is its k_d."""
    scene = Scene(ambient=(1.0, 1.0, 1.0), background=(0.0, 0.0, 0.0))
    scene.add(plane(2.0), Material(albedo=(0.0, 1.0, 0.0), model="lambert"))
    for colour, opacity, height in layers:
        sheet = Material(albedo=colour, model="lambert", opacity=opacity)
        scene.add(plane(1.0), sheet, translate((0.0, height, 0.0)))
    return scene


TECHNIQUES = ["forward", "deferred"]


@pytest.mark.parametrize("technique", TECHNIQUES)
def test_half_red_over_green_is_the_linear_mix(renderer, technique) -> None:
    """50 % red over green: linear (0.5, 0.5, 0), shown as sRGB(0.5) = 188, not the mix of
    the sRGB bytes (128)."""
    frame = renderer(W, H).render(layered(((1.0, 0.0, 0.0), 0.5, 0.5)), TOP, technique=technique)
    np.testing.assert_allclose(frame.linear[CENTRE][:3], (0.5, 0.5, 0.0), atol=1e-6)
    want = encode_srgb8(np.array([0.5, 0.5, 0.0]))
    np.testing.assert_array_equal(frame.color[CENTRE][:3], want)
    assert want[0] == 188 and abs(int(frame.color[CENTRE][0]) - 128) > 50
    # outside the sheet: the opaque floor, untouched
    np.testing.assert_allclose(frame.linear[CENTRE[0], 18][:3], (0.0, 1.0, 0.0), atol=1e-6)


@pytest.mark.parametrize("technique", TECHNIQUES)
@pytest.mark.parametrize("order", ["near_first", "far_first"])
def test_transparent_sheets_are_sorted_back_to_front(renderer, order, technique) -> None:
    """Red (α 0.5, higher: nearer) and blue (α 0.5, lower) sheets over green: drawn far to
    near whatever the scene's order, L = 0.5 red + 0.5 (0.5 blue + 0.5 green)."""
    red = ((1.0, 0.0, 0.0), 0.5, 0.6)
    blue = ((0.0, 0.0, 1.0), 0.5, 0.3)
    layers = (red, blue) if order == "near_first" else (blue, red)
    frame = renderer(W, H).render(layered(*layers), TOP, technique=technique)
    np.testing.assert_allclose(frame.linear[CENTRE][:3], (0.5, 0.25, 0.25), atol=1e-6)


def test_a_sheet_below_the_floor_is_hidden(renderer) -> None:
    """Deferred tests the transparent draws against the G-buffer's depth: a red sheet under
    the opaque floor leaves the floor as it was."""
    scene = layered(((1.0, 0.0, 0.0), 0.5, -0.5))
    frame = renderer(W, H).render(scene, TOP, technique="deferred")
    np.testing.assert_allclose(frame.linear[CENTRE][:3], (0.0, 1.0, 0.0), atol=1e-6)


@pytest.mark.parametrize(("lighting", "readback"), [("fullscreen", True), ("tiled", "color")])
def test_transparent_default_scene_forward_and_deferred_agree(renderer, lighting, readback) -> None:
    """The textured default scene with three of its spheres made transparent (one with an
    albedo map, whose alpha is 1): forward and deferred within 0.5 LSB mean, through either
    lighting pass (a light with a range takes the tiled compute one), also when deferred
    reads back the display colour alone (its lighting then writes the linear target for the
    blend all the same); the transparent spheres show the floor through."""
    scene, camera = default_scene()
    for i in (1, 3, 6):
        inst = scene.instances[i]
        scene.instances[i] = replace(inst, material=replace(inst.material, opacity=0.4))
    if lighting == "tiled":
        scene.add_light(
            PointLight((1.0, 2.0, 2.0), color=(1.0, 0.5, 0.2), intensity=6.0, range=6.0)
        )
    r = renderer(320, 180)
    fwd = r.render(scene, camera)
    prepared = r.prepare(scene, camera, technique="deferred", readback=readback)
    with prepared:
        prepared.run()
        dfr = prepared.frame()
        assert ("tiles" in prepared.gpu_ms()) == (lighting == "tiled")
        assert "transparent" in prepared.gpu_ms()
    diff = np.abs(fwd.color.astype(np.int16) - dfr.color)[..., :3]
    assert diff.mean() < 0.5, diff.mean()
    opaque, _ = default_scene()
    if lighting == "tiled":
        opaque.lights = scene.lights
    before = r.render(opaque, camera, technique="deferred")
    assert np.abs(before.color.astype(np.int16) - dfr.color)[..., :3].mean() > 1.0


def test_opacity_is_checked() -> None:
    with pytest.raises(ValueError, match="opacity must be a number in \\[0.0, 1.0\\]"):
        Material(opacity=1.5)
