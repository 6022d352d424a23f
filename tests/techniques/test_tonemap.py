"""Tone mapping and exposure (vkrender.tonemap, lib/tonemap.glsl): the display colour is the
frame's linear radiance, exposed by 2^EV, tone mapped and encoded, for every pixel of every
path that writes it (forward, both deferred lighting passes, the sky, the display encode of
transparent frames), against curves written from their papers (tests/reference/color.py)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reference.color import encode_srgb8, tone_aces, tone_reinhard
from vkrender import tonemap
from vkrender.renderer import Renderer
from vkrender.scene.camera import Camera
from vkrender.scene.geometry import plane, uv_sphere
from vkrender.scene.lights import PointLight
from vkrender.scene.materials import Material
from vkrender.scene.scene import Scene, default_scene
from vkrender.scene.transforms import translate

CURVES = {"clamp": lambda x: np.clip(x, 0.0, 1.0), "reinhard": tone_reinhard, "aces": tone_aces}


def hdr_scene() -> tuple[Scene, Camera]:
    """A sphere and a floor under a light bright enough that most lit pixels exceed 1, and
    a background above 1 too; one transparent sphere, so the display encode runs."""
    scene = Scene(ambient=(0.05, 0.05, 0.05), background=(1.5, 0.4, 0.1))
    scene.add(plane(8.0), Material(albedo=(0.8, 0.7, 0.6), shininess=32))
    scene.add(uv_sphere(0.8, 32, 16), Material(albedo=(0.9, 0.9, 0.9)), translate((0, 0.8, 0)))
    scene.add(
        uv_sphere(0.4, 24, 12),
        Material(albedo=(0.2, 0.4, 0.9), opacity=0.5),
        translate((1.2, 0.5, 1.0)),
    )
    scene.add_light(PointLight((1.0, 3.0, 2.0), (1.0, 0.9, 0.8), 60.0))
    return scene, Camera((0.0, 2.5, 5.0), (0.0, 0.5, 0.0))


def display_of(linear: np.ndarray, curve: str, ev: float) -> np.ndarray:
    return encode_srgb8(CURVES[curve](np.maximum(linear[..., :3], 0.0) * 2.0**ev))


@pytest.mark.parametrize(
    "technique, culling", [("forward", None), ("deferred", "none"), ("deferred", "tiled")]
)
@pytest.mark.parametrize(
    "curve, ev", [("clamp", 0.0), ("clamp", -1.5), ("reinhard", 0.0), ("aces", 1.0)]
)
def test_display_is_the_tone_mapped_linear_radiance(technique, culling, curve, ev) -> None:
    scene, camera = hdr_scene()
    if technique == "deferred" and culling == "tiled":
        scene.lights = [replace(scene.lights[0], range=20.0)]  # the tiled path needs ranges
    options = {} if culling is None else {"culling": culling}
    with Renderer(96, 64, tonemap=curve, exposure=ev, validation=True) as r:
        f = r.render(scene, camera, technique=technique, **options)
    hdr = f.linear[..., :3].max(axis=-1) > 1.0
    assert hdr.mean() > 0.3  # the test is about radiance beyond the display's range
    want = display_of(f.linear, curve, ev)
    diff = np.abs(f.color[..., :3].astype(int) - want.astype(int))
    assert diff.max() <= 1, (curve, ev, diff.max())
    if curve != "clamp":  # and the curve shows: far from what clamping would give
        assert np.abs(want.astype(int) - display_of(f.linear, "clamp", ev).astype(int)).max() > 10


def test_float_output_holds_the_tone_mapped_value() -> None:
    scene, camera = hdr_scene()
    with Renderer(64, 48, output_format="rgba32f", tonemap="aces", exposure=0.5) as r:
        f = r.render(scene, camera)
    want = tone_aces(np.maximum(f.linear[..., :3], 0.0) * 2.0**0.5)
    np.testing.assert_allclose(f.color[..., :3], want, rtol=1e-5, atol=2e-6)


def test_sky_background_is_tone_mapped_too() -> None:
    scene, camera = default_scene()
    with Renderer(96, 54, tonemap="reinhard", exposure=2.0) as r:
        f = r.render(scene, camera)
    sky = f.depth >= 1.0
    assert sky.mean() > 0.2
    diff = np.abs(f.color[..., :3].astype(int) - display_of(f.linear, "reinhard", 2.0))
    assert diff[sky].max() <= 1 and diff.max() <= 1


def test_numpy_twin_matches_the_reference_curves() -> None:
    x = np.linspace(0.0, 20.0, 1001)
    for curve, ref in CURVES.items():
        np.testing.assert_allclose(tonemap.apply(x, curve, 1.0), ref(2.0 * x), rtol=1e-12)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"tonemap": "filmic"}, "tonemap must be one of clamp, reinhard, aces, got 'filmic'"),
        ({"exposure": float("nan")}, "exposure must be a finite EV"),
        ({"exposure": 100.0}, "exposure must be a finite EV in ±32"),
    ],
)
def test_bad_tone_settings_are_refused(kwargs, message) -> None:
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace("±", "±")):
        Renderer(8, 8, **kwargs)
