"""Every input the API accepts renders the same image through every shading path.

Hypothesis draws lights (point, spot, directional; with and without a range; intensities up
to MAX_RADIANCE, positions up to MAX_COORDINATE), materials (every BRDF model, shininess up
to MAX_SHININESS) and cameras, and compares the display colour of
- forward with the lights baked into the pipelines vs read from the light buffer, and
- deferred with tiled light culling vs brute force,
within 1 LSB per channel, and that the linear radiance is finite everywhere (float32 did not
overflow into inf or NaN). 32×24 images on one cached renderer keep an example ~20-60 ms;
the baked comparison compiles pipelines per light set (~0.2 s), so it draws fewer examples
(192 + 16 in the normal suite, ~40 s on a 2-core machine); ``-m slow`` runs 5× as many of
each, with fresh random draws (the normal suite's are derandomised, so CI is repeatable).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vkrender import Camera, Material, Scene
from vkrender.scene import cube, plane, uv_sphere
from vkrender.scene.lights import (
    MAX_COORDINATE,
    MAX_RADIANCE,
    MAX_RANGE,
    MIN_CONE_GAP_DEG,
    MIN_RANGE,
    DirectionalLight,
    PointLight,
    SpotLight,
)
from vkrender.scene.materials import BRDF_MODELS, DEFAULT_MODEL, MAX_SHININESS
from vkrender.scene.transforms import translate

W, H = 32, 24
UNBAKED_EXAMPLES = 192
BAKED_EXAMPLES = 16
SLOW_FACTOR = 5

# Meshes built once: the examples vary lights, materials and cameras, not geometry.
GROUND = plane(8.0)
SPHERE = uv_sphere(1.0, 16, 8)
BOX = cube(1.0)

unit = st.floats(0.0, 1.0)
rgb = st.tuples(unit, unit, unit)
near_coordinate = st.floats(-6.0, 6.0)
any_coordinate = st.floats(-MAX_COORDINATE, MAX_COORDINATE)
coordinate = st.one_of(near_coordinate, near_coordinate, any_coordinate)
position = st.tuples(coordinate, coordinate, coordinate)
direction = st.tuples(near_coordinate, near_coordinate, near_coordinate).filter(
    lambda d: float(np.linalg.norm(d)) > 1e-3
)
intensity = st.one_of(st.floats(0.0, 40.0), st.floats(0.0, 40.0), st.floats(0.0, 1.0))
light_range = st.one_of(
    st.none(), st.floats(MIN_RANGE, 12.0), st.floats(MIN_RANGE, MAX_RANGE), st.just(MIN_RANGE)
)


@st.composite
def radiance(draw: st.DrawFn) -> tuple[tuple[float, float, float], float]:
    """A colour and an intensity whose product stays within MAX_RADIANCE."""
    color = draw(rgb)
    peak = max(color)
    bound = MAX_RADIANCE / peak if peak > 0 else MAX_RADIANCE
    strength = draw(st.one_of(intensity, st.floats(0.0, bound)))
    return color, min(strength, bound)


@st.composite
def light(draw: st.DrawFn) -> PointLight | SpotLight | DirectionalLight:
    color, strength = draw(radiance())
    kind = draw(st.sampled_from(("point", "spot", "directional")))
    if kind == "directional":
        return DirectionalLight(draw(direction), color=color, intensity=strength)
    pos, rng = draw(position), draw(light_range)
    if kind == "point":
        return PointLight(pos, color=color, intensity=strength, range=rng)
    gap = MIN_CONE_GAP_DEG * (1 + 1e-6)  # inner + gap - inner may round below the gap
    inner = draw(st.floats(0.0, 90.0 - gap))
    outer = draw(st.floats(inner + gap, 90.0))
    return SpotLight(
        pos, draw(direction), color, strength, inner_deg=inner, outer_deg=outer, range=rng
    )


shininess = st.one_of(st.floats(0.0, 300.0), st.floats(0.0, MAX_SHININESS), st.just(MAX_SHININESS))


@st.composite
def material(draw: st.DrawFn, models: st.SearchStrategy[str]) -> Material:
    return Material(
        albedo=draw(rgb),
        f0=draw(st.one_of(unit, rgb)),
        shininess=draw(shininess),
        model=draw(models),
        roughness=draw(unit),
        metallic=draw(unit),
        anisotropy=draw(st.floats(-1.0, 1.0)),
    )


@st.composite
def camera(draw: st.DrawFn) -> Camera:
    """A camera 3-14 units from the origin, above the ground, looking near the origin."""
    azimuth = draw(st.floats(0.0, 2 * np.pi))
    elevation = draw(st.floats(0.1, 1.4))
    distance = draw(st.floats(3.0, 14.0))
    eye = distance * np.array(
        [
            np.cos(elevation) * np.cos(azimuth),
            np.sin(elevation),
            np.cos(elevation) * np.sin(azimuth),
        ]
    )
    target = draw(st.tuples(*[st.floats(-1.0, 1.0)] * 3))
    near = draw(st.floats(0.01, 1.0))
    return Camera(
        eye=eye,
        target=target,
        fov_y_deg=draw(st.floats(20.0, 90.0)),
        near=near,
        far=draw(st.floats(near * 40.0, near * 1e4)),
    )


def build(materials: list[Material], lights: list, ambient: float) -> Scene:
    scene = Scene(ambient=(ambient, ambient, ambient))
    scene.add(GROUND, materials[0])
    scene.add(SPHERE, materials[1 % len(materials)], translate((0.0, 1.0, 0.0)))
    scene.add(BOX, materials[-1], translate((1.8, 0.5, 0.6)))
    for lt in lights:
        scene.add_light(lt)
    return scene


def assert_agree(a, b, what: str) -> None:
    for frame in (a, b):
        assert np.isfinite(frame.linear).all(), f"{what}: non-finite linear radiance"
    diff = np.abs(a.color.astype(np.int16) - b.color.astype(np.int16))
    assert diff.max() <= 1, (
        f"{what}: {int((diff > 1).any(axis=2).sum())} pixels differ by more than 1 LSB "
        f"(max {int(diff.max())})"
    )


# Every light kind and a range, dark: all paths then compile the same light features, so
# the many unbaked examples share a few cached pipelines instead of compiling per example.
DARK = [
    PointLight((0.0, 3.0, 0.0), intensity=0.0, range=5.0),
    SpotLight((0.0, 3.0, 0.0), (0.0, -1.0, 0.0), intensity=0.0),
    DirectionalLight((0.0, -1.0, 0.0), intensity=0.0),
]


def _unbaked(renderer, lights, materials, cam, ambient):
    r = renderer(W, H)
    scene = build(materials, [*lights, *DARK], ambient)
    tiled = r.render(scene, cam, technique="deferred", culling="tiled", bake_lights=False)
    brute = r.render(scene, cam, technique="deferred", culling="none", bake_lights=False)
    assert_agree(tiled, brute, "deferred tiled vs brute force")


def _baked(renderer, lights, mat, cam, ambient):
    r = renderer(W, H)
    scene = build([mat], lights, ambient)
    baked = r.render(scene, cam, bake_lights=True)
    unbaked = r.render(scene, cam, bake_lights=False)
    assert_agree(baked, unbaked, "forward baked vs unbaked")
    tiled = r.render(scene, cam, technique="deferred", culling="tiled", bake_lights=False)
    brute = r.render(scene, cam, technique="deferred", culling="none", bake_lights=True)
    assert_agree(tiled, brute, "deferred tiled (light buffer) vs brute force (baked)")


unbaked_args = (
    st.lists(light(), min_size=1, max_size=4),
    st.lists(material(st.sampled_from(list(BRDF_MODELS))), min_size=2, max_size=3),
    camera(),
    st.floats(0.0, 0.2),
)
baked_args = (
    st.lists(light(), min_size=1, max_size=4),
    material(st.just(DEFAULT_MODEL)),
    camera(),
    st.floats(0.0, 0.2),
)
_common = dict(
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


@settings(max_examples=UNBAKED_EXAMPLES, derandomize=True, **_common)
@given(*unbaked_args)
def test_tiled_and_brute_force_deferred_agree(renderer, lights, materials, cam, ambient):
    _unbaked(renderer, lights, materials, cam, ambient)


@settings(max_examples=BAKED_EXAMPLES, derandomize=True, **_common)
@given(*baked_args)
def test_baked_and_unbaked_lights_agree(renderer, lights, mat, cam, ambient):
    _baked(renderer, lights, mat, cam, ambient)


@pytest.mark.slow
@settings(max_examples=UNBAKED_EXAMPLES * SLOW_FACTOR, **_common)
@given(*unbaked_args)
def test_tiled_and_brute_force_deferred_agree_slow(renderer, lights, materials, cam, ambient):
    _unbaked(renderer, lights, materials, cam, ambient)


@pytest.mark.slow
@settings(max_examples=BAKED_EXAMPLES * SLOW_FACTOR, **_common)
@given(*baked_args)
def test_baked_and_unbaked_lights_agree_slow(renderer, lights, mat, cam, ambient):
    _baked(renderer, lights, mat, cam, ambient)
