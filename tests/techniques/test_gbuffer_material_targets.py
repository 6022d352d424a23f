"""The G-buffer's material targets (roughness-metallic, emissive, occlusion) reach the
frame: a deferred frame with a full readback decodes them into ``frame.gbuffer``, and the
debug views draw them. The reference is the material's factors × its 1×1 maps' texels,
written from the glTF-style definitions in `vkrender.Material`'s docstring."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from PIL import Image

from vkrender import Camera, Material, Scene, Texture, plane
from vkrender.gbuffer_views import write_debug_views
from vkrender.scene.transforms import translate

W, H = 48, 32
TOP = Camera(eye=(0.0, 3.5, 0.0), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), fov_y_deg=50.0)
RM_TEXEL = (0, 153, 64, 255)  # G: roughness factor, B: metallic factor
EMISSION = (0.25, 0.5, 2.0)
AO_TEXEL, STRENGTH = 128, 0.5


def scene() -> tuple[Scene, Material, Material]:
    """Two squares seen from above: the left with all three maps, the right plain."""
    mapped = replace(
        Material.metallic_roughness((0.6, 0.5, 0.4), metallic=0.8, roughness=0.5, name="mapped"),
        roughness_metallic_texture=Texture.from_array(np.array([[RM_TEXEL]], np.uint8)),
        emissive_texture=Texture.from_array(np.array([[[*EMISSION, 1.0]]], np.float32)),
        occlusion_texture=Texture.from_array(np.array([[[AO_TEXEL, 0, 0, 255]]], np.uint8)),
        occlusion_strength=STRENGTH,
    )
    plain = Material.metallic_roughness((0.3, 0.3, 0.3), metallic=0.2, roughness=0.7, name="plain")
    s = Scene(ambient=(0.1, 0.1, 0.1))
    s.add(plane(1.5), mapped, translate((-1.0, 0.0, 0.0)))
    s.add(plane(1.5), plain, translate((1.0, 0.0, 0.0)))
    return s, mapped, plain


def test_material_targets_are_read_back_and_drawn(renderer, tmp_path) -> None:
    s, mapped, plain = scene()
    frame = renderer(W, H).render(s, TOP, technique="deferred")
    g = frame.gbuffer
    ids = g["instance"]
    covered = frame.depth < 1.0
    left, right = covered & (ids == 0), covered & (ids == 1)
    assert left.sum() > 100 and right.sum() > 100
    # roughness × G, metallic × B, stored in 16 bits: within half a step (and float error)
    tol = 0.5 / 65535 + 1e-6
    np.testing.assert_allclose(g["roughness"][left], 0.5 * 153 / 255, atol=tol)
    np.testing.assert_allclose(g["metallic"][left], 0.8 * 64 / 255, atol=tol)
    np.testing.assert_allclose(g["roughness"][right], 0.7, atol=tol)
    np.testing.assert_allclose(g["metallic"][right], 0.2, atol=tol)
    # the emissive map's radiance (half float), none for the plain material
    np.testing.assert_allclose(g["emissive"][left], np.tile(EMISSION, (left.sum(), 1)), rtol=1e-3)
    np.testing.assert_array_equal(g["emissive"][right], 0.0)
    # the indirect light's factor 1 + s (ao - 1), in 8 bits; 1 where there is no map
    factor = 1.0 + STRENGTH * (AO_TEXEL / 255 - 1.0)
    np.testing.assert_allclose(g["occlusion"][left], factor, atol=0.5 / 255 + 1e-6)
    np.testing.assert_allclose(g["occlusion"][right], 1.0, atol=0.5 / 255 + 1e-6)

    linear_depth = TOP.linearize_depth(np.where(covered, frame.depth, np.nan))
    paths = write_debug_views(g, linear_depth, tmp_path, "frame")
    names = {p.name for p in paths}
    for name in ("roughness", "metallic", "occlusion", "emissive"):
        assert f"frame.{name}.png" in names
    grey = np.asarray(Image.open(tmp_path / "frame.roughness.png"))[..., 0]
    np.testing.assert_allclose(grey[left], 255 * 0.5 * 153 / 255, atol=1.0)


def test_scenes_without_material_maps_have_no_material_targets(renderer) -> None:
    """An untextured scene's G-buffer has the three targets of every scene only."""
    s = Scene()
    s.add(plane(2.0), Material())
    frame = renderer(W, H).render(s, TOP, technique="deferred")
    assert set(frame.gbuffer) == {"albedo", "normal", "instance", "light_count", "depth"}
