"""What the passes compile into their pipelines (specialisation constants), decided on the
host: baked lights and a shared material. The rendered results of both paths are checked
against the references in test_lights, test_deferred and test_render_forward."""

from __future__ import annotations

import numpy as np
import pytest

from vkrender import Material, PointLight, SpotLight
from vkrender.gpu_scene.scene_buffers import (
    baked_light_constants,
    max_baked_lights,
    pack_lights,
    shared_material_constants,
)


def test_baked_lights_are_the_light_records_floats() -> None:
    lights = [
        PointLight((1.0, 2.0, 3.0), color=(1.0, 0.5, 0.25), intensity=2.0, range=4.0),
        SpotLight((0.0, 5.0, 0.0), direction=(0.0, -1.0, 0.0), inner_deg=10.0, outer_deg=20.0),
    ]
    packed = pack_lights(lights)[:2]
    c = baked_light_constants(packed)
    assert c["BAKED_LIGHTS"] == 2 and len(c) == 1 + 2 * 16
    floats = packed.view(np.float32).reshape(2, 16)
    got = np.array([[c[f"baked_{k}_{f}"] for f in range(16)] for k in range(2)], np.float32)
    assert np.array_equal(got, floats)
    assert got[0, 3] == 0 and got[1, 3] == 1  # LIGHT_POINT, LIGHT_SPOT
    assert got[0, 7] == 4.0  # range


def test_more_lights_than_a_pipeline_bakes_are_refused() -> None:
    n = max_baked_lights() + 1
    with pytest.raises(ValueError, match=f"{n} lights"):
        baked_light_constants(pack_lights([PointLight((0.0, 1.0, 0.0))] * n)[:n])


def test_materials_that_differ_in_albedo_only_are_shared() -> None:
    a = Material(albedo=(0.9, 0.1, 0.1), f0=0.04, shininess=64)
    b = Material(albedo=(0.1, 0.9, 0.1), f0=0.04, shininess=64)
    c = shared_material_constants([a, b, a])
    assert c["SHARED_MATERIAL"] == 1
    assert c["shared_shininess"] == 64.0 and c["shared_model"] == 0.0
    assert [c[f"shared_f0_{ch}"] for ch in "rgb"] == pytest.approx([0.04] * 3)


@pytest.mark.parametrize(
    "other",
    [
        Material(albedo=(0.5, 0.5, 0.5), f0=0.04, shininess=32),
        Material(albedo=(0.5, 0.5, 0.5), f0=0.5, shininess=64),
        Material(albedo=(0.5, 0.5, 0.5), f0=0.04, roughness=0.3, model="ggx"),
    ],
)
def test_materials_that_differ_in_more_are_not_shared(other: Material) -> None:
    a = Material(albedo=(0.9, 0.1, 0.1), f0=0.04, shininess=64)
    assert shared_material_constants([a, other]) == {}


def test_light_ids_come_from_the_glsl() -> None:
    """The host packs light kinds and the range feature bit as lib/lights.glsl defines them,
    an unsigned literal (8u) included."""
    from vkrender.glsl_constants import glsl_ids
    from vkrender.gpu_scene import scene_buffers

    assert glsl_ids("lib/lights.glsl", "LIGHT_") == {
        "point": 0,
        "spot": 1,
        "directional": 2,
        "feature_range": 8,
    }
    assert (
        scene_buffers.LIGHT_POINT,
        scene_buffers.LIGHT_SPOT,
        scene_buffers.LIGHT_DIRECTIONAL,
        scene_buffers.LIGHT_FEATURE_RANGE,
    ) == (0, 1, 2, 8)
