"""Ambient-occlusion maps (``Material.occlusion_texture``, glTF's occlusionTexture): the
indirect light, ambient term and environment, scaled by 1 + s (R − 1) and the direct light
untouched, in forward and both deferred lighting passes (through the G-buffer's R8 target),
against numpy's factor at each pixel's projected u; and the glTF and scene-file paths."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reference import raycast
from vkrender import Camera, Material, PointLight, Scene, plane
from vkrender.errors import SceneFileError
from vkrender.io import gltf_assets as assets
from vkrender.io import scene_file
from vkrender.io.gltf import load
from vkrender.scene.environment import Environment
from vkrender.scene.texture import Sampler, Texture

W, H = 96, 80
NEAREST = Sampler(mag="nearest", min="nearest", mipmap="none")
TOP = Camera(eye=(0.0, 4.0, 0.0), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), fov_y_deg=40.0)
AO_LEFT, AO_RIGHT = 1.0, 0.25  # the map's R where u < ½ and where u >= ½
# (technique, culling): forward, the deferred compute pass (ranged lights), its fragment pass.
PATHS = [("forward", "tiled"), ("deferred", "tiled"), ("deferred", "none")]
BASE = replace(
    Material.metallic_roughness((0.8, 0.6, 0.4), metallic=0.3, roughness=0.5), sampler=NEAREST
)


def occlusion_map() -> Texture:
    """(4, 8, 4) float32: R = AO_LEFT for u < ½, AO_RIGHT for u >= ½; G, B = 0.5 (unread)."""
    px = np.full((4, 8, 4), 0.5, np.float32)
    px[:, :4, 0], px[:, 4:, 0], px[..., 3] = AO_LEFT, AO_RIGHT, 1.0
    return Texture.from_array(px, mipmaps=False, name="ao")


def top_u() -> tuple[np.ndarray, np.ndarray]:
    """Ray-cast ``plane(2.0)`` at y = 0 from TOP: each pixel centre's u, and the pixels whose
    8 neighbours hit the plane too and whose centre is not within a quarter pixel of u = ½
    (none is: the boundary is a pixel edge)."""
    o, d = raycast.camera_rays(TOP.eye, TOP.target, TOP.up, TOP.fov_y_deg, W, H)
    p = o + raycast.ray_plane(o, d, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))[..., None] * d
    hit = (np.abs(p[..., 0]) < 1.0) & (np.abs(p[..., 2]) < 1.0)
    u = (p[..., 0] + 1.0) / 2.0
    step = float(np.abs(np.diff(u, axis=1)).max())
    return u, raycast.interior(hit) & (np.abs(u - 0.5) >= 0.25 * step)


def factor(strength: float) -> np.ndarray:
    """numpy's occlusion factor 1 + s (R − 1) at each pixel."""
    u, _ = top_u()
    ao = np.where(u < 0.5, AO_LEFT, AO_RIGHT)
    return 1.0 + strength * (ao - 1.0)


def scene_of(material: Material, indirect: bool, direct: bool) -> Scene:
    """The plane under the indirect light (ambient 0.2, a constant environment of 0.5) and /
    or the direct light (a point light above it, with a range: the deferred compute pass)."""
    scene = Scene(
        ambient=(0.2, 0.2, 0.2) if indirect else (0.0, 0.0, 0.0),
        environment=Environment.constant(0.5) if indirect else None,
    )
    scene.add(plane(2.0), material)
    if direct:
        scene.lights.append(PointLight((0.3, 2.0, -0.2), intensity=3.0, range=20.0))
    return scene


def linear(renderer, scene: Scene, technique: str, culling: str) -> np.ndarray:
    frame = renderer(W, H).render(scene, TOP, technique=technique, culling=culling)
    return frame.linear[..., :3].astype(np.float64)


@pytest.mark.parametrize("strength", [1.0, 0.5])
@pytest.mark.parametrize("technique, culling", PATHS)
def test_occlusion_scales_the_indirect_light(renderer, technique, culling, strength) -> None:
    """Ambient term plus environment (diffuse and specular), no lights: the radiance with
    the map over the radiance without it is numpy's 1 + s (R − 1) at every interior pixel
    (0.25 and 0.625 under the map's R = 0.25 half, 1 under the other): forward within 1e-5
    (measured 1.2e-7), deferred within the R8 target's 0.5/255 (+ 1e-5; measured 9.8e-4 at
    0.25, stored as 64/255, and 1.5e-3 at 0.625, stored as 159/255)."""
    u, inside = top_u()
    mat = replace(BASE, occlusion_texture=occlusion_map(), occlusion_strength=strength)
    plain = linear(renderer, scene_of(BASE, True, False), technique, culling)
    occluded = linear(renderer, scene_of(mat, True, False), technique, culling)
    assert plain[inside].min() > 0.05
    ratio = occluded[inside] / plain[inside]
    want = factor(strength)[inside][:, None]
    tol = 0.5 / 255 + 1e-5 if technique == "deferred" else 1e-5
    assert np.abs(ratio - want).max() <= tol, np.abs(ratio - want).max()
    assert (inside & (u >= 0.5)).sum() > 1300 and (inside & (u < 0.5)).sum() > 1300


@pytest.mark.parametrize("technique, culling", PATHS)
def test_direct_light_is_not_occluded(renderer, technique, culling) -> None:
    """A point light alone (no ambient, no environment): the image with the occlusion map
    (strength 1, R = 0.25 on half the plane) is the image without it, within 1 LSB of the
    8-bit colour and 1e-5 (relative to the peak) in linear radiance (measured: identical)."""
    mat = replace(BASE, occlusion_texture=occlusion_map())
    r = renderer(W, H)
    with_map = r.render(scene_of(mat, False, True), TOP, technique=technique, culling=culling)
    without = r.render(scene_of(BASE, False, True), TOP, technique=technique, culling=culling)
    _, inside = top_u()
    assert without.linear[inside].min() > 0.05
    diff = np.abs(with_map.color.astype(np.int16) - without.color)
    assert diff.max() <= 1, diff.max()
    assert np.abs(with_map.linear - without.linear).max() <= 1e-5 * without.linear.max()


@pytest.mark.parametrize("technique, culling", PATHS)
def test_mixed_light_is_direct_plus_occluded_indirect(renderer, technique, culling) -> None:
    """Both lights: L = L_direct + (1 + s (R − 1)) L_indirect (s = 0.5), L_direct and
    L_indirect rendered apart without the map: within 1e-5 of the peak (forward; measured
    8.6e-8), the R8 factor's 0.5/255 of L_indirect more (deferred; measured 1.5e-3 of it)."""
    _, inside = top_u()
    mat = replace(BASE, occlusion_texture=occlusion_map(), occlusion_strength=0.5)
    got = linear(renderer, scene_of(mat, True, True), technique, culling)
    direct = linear(renderer, scene_of(BASE, False, True), technique, culling)
    indirect = linear(renderer, scene_of(BASE, True, False), technique, culling)
    want = direct + factor(0.5)[..., None] * indirect
    tol = 1e-5 * want[inside].max() + (0.5 / 255 * indirect if technique == "deferred" else 0.0)
    err = np.abs(got - want) - tol
    assert err[inside].max() <= 0.0, err[inside].max()
    # The test can fail: occluding the direct light too gives another image.
    assert np.abs(factor(0.5)[..., None] * (direct + indirect) - got)[inside].max() > 0.01


def test_gltf_occlusion_texture_reaches_the_renderer(tmp_path, renderer) -> None:
    """occlusionTexture → ``occlusion_texture`` (R, linear) with its ``strength``; packed
    in the metallicRoughness image, as glTF often is, the two slots share one Texture; the
    loaded plane renders under indirect light at numpy's factor 1 + 0.5 (R − 1) of the
    map-less render (R = 64/255 on half the plane; forward, within 1e-5)."""
    orm = np.full((4, 8, 3), 255, np.uint8)
    orm[:, 4:, 0] = 64  # R: occlusion; G roughness 1, B metallic 1 (× the factors)
    separate = np.full((2, 2, 3), 128, np.uint8)
    w = assets.GltfWriter()
    shared = w.texture(w.image_png(orm), {"magFilter": 9728, "minFilter": 9728})
    other = w.texture(w.image_png(separate))

    def material(name: str, ao: int, **info) -> int:
        pbr = w.lib.PbrMetallicRoughness(
            baseColorFactor=[0.8, 0.6, 0.4, 1.0],
            metallicFactor=0.3,
            roughnessFactor=0.5,
            metallicRoughnessTexture=w.lib.TextureInfo(index=shared),
        )
        occlusion = w.lib.OcclusionTextureInfo(index=ao, **info)
        return w.material(name=name, pbrMetallicRoughness=pbr, occlusionTexture=occlusion)

    w.node(mesh=w.mesh(plane(2.0), material("packed", shared, strength=0.5)))
    w.node(mesh=w.mesh(plane(2.0), material("apart", other)), translation=[3.0, 0.0, 0.0])
    loaded = load(w.save(tmp_path / "ao.gltf"))
    assert not any("occlusion" in n for n in loaded.notes)
    packed, apart = (i.material for i in loaded.scene.instances)
    assert packed.occlusion_texture is packed.roughness_metallic_texture
    assert not packed.occlusion_texture.srgb
    assert np.array_equal(packed.occlusion_texture.pixels, orm)
    assert (packed.occlusion_strength, apart.occlusion_strength) == (0.5, 1.0)
    assert np.array_equal(apart.occlusion_texture.pixels, separate)
    u, inside = top_u()
    with_map = linear(renderer, scene_of(packed, True, False), "forward", "tiled")
    without = linear(renderer, scene_of(replace(packed, occlusion_texture=None), True, False),
                     "forward", "tiled")  # fmt: skip
    want = 1.0 + 0.5 * (np.where(u < 0.5, 1.0, 64 / 255) - 1.0)
    assert np.abs(with_map[inside] / without[inside] - want[inside][:, None]).max() <= 1e-5


def test_scene_file_materials_take_occlusion_and_alpha_cutoff(tmp_path) -> None:
    """The TOML keys occlusion_texture, occlusion_strength and alpha_cutoff reach Material;
    out-of-range values name the key."""
    text = """
[textures.ao]
checker = { size = 8, cells = 2, a = [1.0, 1.0, 1.0], b = [0.25, 0.25, 0.25] }
srgb = false

[materials.leaf]
albedo_texture = "ao"
occlusion_texture = "ao"
occlusion_strength = 0.5
alpha_cutoff = 0.4

[[objects]]
shape = "plane"
material = "leaf"
"""
    file = tmp_path / "s.toml"
    file.write_text(text)
    (inst,) = scene_file.load(file).scene.instances
    m = inst.material
    assert m.occlusion_texture is m.albedo_texture is not None
    assert (m.occlusion_strength, m.alpha_cutoff) == (0.5, 0.4)
    file.write_text(text.replace("occlusion_strength = 0.5", "occlusion_strength = 1.5"))
    with pytest.raises(SceneFileError, match=r"materials\.leaf.*occlusion_strength"):
        scene_file.load(file)
    file.write_text(text.replace("alpha_cutoff = 0.4", 'alpha_cutoff = "high"'))
    with pytest.raises(SceneFileError, match=r"materials\.leaf\.alpha_cutoff"):
        scene_file.load(file)


def test_bad_occlusion_inputs_are_refused(tmp_path) -> None:
    for bad in (-0.5, 1.5, float("inf")):
        with pytest.raises(ValueError, match="occlusion_strength must be a number in"):
            Material(occlusion_texture=occlusion_map(), occlusion_strength=bad)
    with pytest.raises(TypeError, match="occlusion_texture must be a vkrender.Texture"):
        Material(occlusion_texture=np.ones((2, 2, 4), np.float32))
    w = assets.GltfWriter()
    tex = w.texture(w.image_png(np.full((2, 2, 3), 200, np.uint8)))
    mat = w.material(occlusionTexture=w.lib.OcclusionTextureInfo(index=tex, strength=2.0))
    w.node(mesh=w.mesh(plane(2.0), mat))
    with pytest.raises(SceneFileError, match="occlusionTexture strength must be in"):
        load(w.save(tmp_path / "bad.glb"))
