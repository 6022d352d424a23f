"""Alpha test (``Material.alpha_cutoff``, glTF's alphaMode MASK): cut-out texels show what is
behind them, in forward and deferred shading and in the shadow cubes, against numpy ray casts
of the planes; glTF's MASK reaches the renderer; nothing else changes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from reference import raycast
from vkrender import Camera, Material, PointLight, Scene, plane
from vkrender.io import gltf_assets as assets
from vkrender.io.gltf import load
from vkrender.scene.texture import Sampler, Texture
from vkrender.scene.transforms import translate

W, H = 96, 80
NEAREST = Sampler(mag="nearest", min="nearest", mipmap="none")
TOP = Camera(eye=(0.0, 4.0, 0.0), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), fov_y_deg=40.0)
BACKGROUND = (0.1, 0.2, 0.3)
COLOUR = (0.9, 0.6, 0.3)
COLUMNS = 16
TECHNIQUES = ["forward", "deferred"]


def ramp() -> np.ndarray:
    """(4, COLUMNS, 4) float32: COLOUR, alpha (i + ½) / COLUMNS in column i (u grows along i)."""
    px = np.empty((4, COLUMNS, 4), np.float32)
    px[..., :3] = COLOUR
    px[..., 3] = (np.arange(COLUMNS) + 0.5) / COLUMNS
    return px


def halves(left: float, right: float) -> np.ndarray:
    """(4, 8, 4) float32 white: alpha ``left`` where u < ½, ``right`` where u >= ½."""
    px = np.ones((4, 8, 4), np.float32)
    px[:, :4, 3], px[:, 4:, 3] = left, right
    return px


def top_u() -> tuple[np.ndarray, np.ndarray, float]:
    """Ray-cast ``plane(2.0)`` at y = 0 from TOP: each pixel centre's u (= (x + 1) / 2), the
    pixels whose 8 neighbours hit it too, and the u step between neighbouring pixels."""
    o, d = raycast.camera_rays(TOP.eye, TOP.target, TOP.up, TOP.fov_y_deg, W, H)
    p = o + raycast.ray_plane(o, d, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))[..., None] * d
    hit = (np.abs(p[..., 0]) < 1.0) & (np.abs(p[..., 2]) < 1.0)
    u = (p[..., 0] + 1.0) / 2.0
    return u, raycast.interior(hit), float(np.abs(np.diff(u, axis=1)).max())


@pytest.mark.parametrize("technique", TECHNIQUES)
@pytest.mark.parametrize("cutoff", [0.5, 0.3])
def test_cut_out_texels_show_the_background(renderer, technique: str, cutoff: float) -> None:
    """A plane whose map's alpha ramps (i + ½)/16 over its 16 columns (nearest sampling),
    lit by ambient 1 alone: where numpy's projected u falls in a column of alpha < cutoff
    the pixel is the background exactly (linear radiance and depth 1), elsewhere it is the
    texel's colour (forward within 1e-6; deferred: the RGBA8 G-buffer's ±0.5/255). Excluded:
    the plane's edge pixels, and pixels whose centre lies within a quarter pixel of the cut
    column boundary (none of the 2704 interior pixels at cutoff 0.5, where the boundary is a
    pixel edge; 52 at 0.3, centres 0.2 px from it); 1352 / 1352 and 780 / 1872 pixels are
    tested cut / kept. Without the cutoff every cut one shows the surface."""
    tex = Texture.from_array(ramp(), mipmaps=False)
    mat = Material(
        albedo=(1.0, 1.0, 1.0),
        model="lambert",
        albedo_texture=tex,
        sampler=NEAREST,
        alpha_cutoff=cutoff,
    )
    scene = Scene(ambient=(1.0, 1.0, 1.0), background=BACKGROUND)
    scene.add(plane(2.0), mat)
    frame = renderer(W, H).render(scene, TOP, technique=technique)
    u, inside, step = top_u()
    alpha = (np.clip(np.floor(u * COLUMNS), 0, COLUMNS - 1) + 0.5) / COLUMNS
    boundary = np.ceil(cutoff * COLUMNS - 0.5) / COLUMNS  # the first kept column's left edge
    band = np.abs(u - boundary) < 0.25 * step
    cut = inside & ~band & (alpha < cutoff)
    kept = inside & ~band & (alpha >= cutoff)
    assert cut.sum() >= 780 and kept.sum() >= 1352, (cut.sum(), kept.sum())
    assert (inside & band).sum() <= 52, (inside & band).sum()
    lin = frame.linear[..., :3]
    assert np.all(lin[cut] == np.float32(BACKGROUND)) and np.all(frame.depth[cut] == 1.0)
    tol = 0.5 / 255 + 1e-6 if technique == "deferred" else 1e-6
    assert np.abs(lin[kept] - np.float32(COLOUR)).max() <= tol
    assert np.all(frame.depth[kept] < 1.0)
    # The test can fail: without the cutoff the cut texels are drawn.
    inst = scene.instances[0]
    scene.instances[0] = replace(inst, material=replace(inst.material, alpha_cutoff=None))
    whole = renderer(W, H).render(scene, TOP, technique=technique)
    assert np.abs(whole.linear[..., :3][cut] - np.float32(COLOUR)).max() <= tol


LIGHT = np.array([0.0, 4.0, 0.0])
CUTTER_Y = 1.0
SHADOW_CAMERA = Camera(eye=(2.5, 5.0, 3.5), target=(0.0, 0.0, 0.0), fov_y_deg=50.0)


def cutter_scene(cutoff: float | None) -> Scene:
    """A 2 × 2 plane at y = 1 whose map's alpha is 0.2 where x < 0 (u < ½) and 0.9 where
    x > 0, over an 8 × 8 floor at y = 0, under a shadow-casting point light at LIGHT."""
    scene = Scene(ambient=(0.0, 0.0, 0.0), background=BACKGROUND)
    floor = Material(albedo=(0.5, 0.5, 0.5), model="lambert")
    cutter = Material(
        albedo=(0.3, 0.3, 0.3),
        model="lambert",
        albedo_texture=Texture.from_array(halves(0.2, 0.9), mipmaps=False),
        sampler=NEAREST,
        alpha_cutoff=cutoff,
    )
    scene.add(plane(8.0), floor)
    scene.add(plane(2.0), cutter, translate((0.0, CUTTER_Y, 0.0)))
    scene.lights.append(PointLight(tuple(LIGHT), intensity=4.0, shadows=True))
    return scene


def shadow_reference(offsets: tuple[float, float]) -> tuple[np.ndarray, ...]:
    """Per pixel (at ``offsets`` inside it), with the cutter cut out where x < 0: the class
    (0 cutter, 1 floor lit past the cutter, 2 floor in its shadow, 3 sky, 4 floor lit
    through the hole), the floor point, the distance of the light's ray from the cutter's
    cut boundary and edges (in the cutter's plane), and whether the view ray passes the hole."""
    o, d = raycast.camera_rays(
        SHADOW_CAMERA.eye, SHADOW_CAMERA.target, SHADOW_CAMERA.up, SHADOW_CAMERA.fov_y_deg,
        W, H, offsets,
    )  # fmt: skip
    c = o + raycast.ray_plane(o, d, (0.0, CUTTER_Y, 0.0), (0.0, 1.0, 0.0))[..., None] * d
    on_cutter = (np.abs(c[..., 0]) < 1.0) & (np.abs(c[..., 2]) < 1.0) & (c[..., 0] > 0.0)
    p = o + raycast.ray_plane(o, d, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))[..., None] * d
    on_floor = (np.abs(p[..., 0]) < 4.0) & (np.abs(p[..., 2]) < 4.0)
    q = p + (LIGHT - p) * (CUTTER_Y / LIGHT[1])  # where the floor point's light ray crosses
    over = (np.abs(q[..., 0]) < 1.0) & (np.abs(q[..., 2]) < 1.0)
    margin = np.minimum.reduce(
        [np.abs(q[..., 0]), np.abs(np.abs(q[..., 0]) - 1.0), np.abs(np.abs(q[..., 2]) - 1.0)]
    )
    floor = np.where(over, np.where(q[..., 0] > 0.0, 2, 4), 1)
    kind = np.where(on_cutter, 0, np.where(on_floor, floor, 3))
    through = (np.abs(c[..., 0]) < 1.0) & (np.abs(c[..., 2]) < 1.0) & (c[..., 0] < 0.0)
    return kind, p, margin, through


@pytest.mark.parametrize("technique", TECHNIQUES)
def test_cut_out_texels_cast_no_shadow(renderer, technique: str) -> None:
    """The shadow cubes apply the alpha test: where the light's ray crosses the cut half
    of a plane (alpha 0.2, cutoff 0.5) the floor is lit, at numpy's point-light radiance
    k_d L_i cos θ / d² (within 1 %, as the floor beyond the plane), both where the view
    ray reaches it through the hole and beside the plane; where it crosses the kept half
    (alpha 0.9) the floor is in shadow (0: no ambient). Excluded: pixels whose four corners
    numpy classes differently (edges in the view) and floor points whose light ray crosses
    the plane within 0.1 of its cut boundary or its edges (the PCF's soft band). Without the
    cutoff the floor under the hole is in shadow."""
    frame = renderer(W, H).render(cutter_scene(0.5), SHADOW_CAMERA, technique=technique)
    kind, p, margin, through = shadow_reference((0.5, 0.5))
    for corner in raycast.PIXEL_CORNERS:
        other, _, corner_margin, _ = shadow_reference(corner)
        kind = np.where(other == kind, kind, -1)
        margin = np.minimum(margin, corner_margin)
    lit = np.isin(kind, (1, 4)) & (margin > 0.1)
    shadowed = (kind == 2) & (margin > 0.1)
    hole = (kind == 4) & (margin > 0.1)  # lit through the hole's shadow gap
    seen_through, seen_beside = hole & through, hole & ~through
    counts = [int(m.sum()) for m in (seen_through, seen_beside, shadowed)]
    assert min(counts) > 40, counts
    to_light = LIGHT - p
    dist2 = np.sum(to_light**2, axis=-1)
    want = 0.5 * 4.0 * (to_light[..., 1] / np.sqrt(dist2)) / dist2
    lin = frame.linear[..., 0]
    assert np.abs(lin[lit] / want[lit] - 1.0).max() < 0.01
    assert np.abs(lin[shadowed]).max() < 1e-6
    # The test can fail: without the cutoff the whole plane casts its shadow.
    solid = renderer(W, H).render(cutter_scene(None), SHADOW_CAMERA, technique=technique)
    assert np.abs(solid.linear[..., 0][seen_beside]).max() < 1e-6


def test_a_cutoff_that_cuts_nothing_changes_nothing(renderer) -> None:
    """A cutoff below every texel's alpha: the scene compiles the alpha test in (and the
    cut-out shadow pipeline) yet renders byte-identical colour and linear radiance to the
    same scene without a cutoff, forward and deferred."""
    scene, cut = cutter_scene(None), cutter_scene(0.5)
    opaque = Texture.from_array(halves(0.6, 0.9), mipmaps=False)
    for s in (scene, cut):
        inst = s.instances[1]
        s.instances[1] = replace(inst, material=replace(inst.material, albedo_texture=opaque))
    r = renderer(W, H)
    for technique in TECHNIQUES:
        a = r.render(scene, SHADOW_CAMERA, technique=technique)
        b = r.render(cut, SHADOW_CAMERA, technique=technique)
        assert np.array_equal(a.color, b.color) and np.array_equal(a.linear, b.linear)


def test_gltf_mask_reaches_the_renderer_and_cuts_a_hole(tmp_path, renderer) -> None:
    """alphaMode MASK: ``alpha_cutoff`` = alphaCutoff (0.5 when absent); the base colour
    factor's alpha is multiplied into the map's (glTF's alpha = factor × map, here 0.6 ×
    {0.2, 0.9} → {0.12, 0.54}, rounded to 8 bits; 0.4 × both is below 0.5: all cut);
    rendered from above, the cut part shows the background exactly, the other the surface
    (numpy's projected u; pixels within a quarter pixel of u = ½ excluded: none)."""
    rgba = np.zeros((4, 8, 4), np.uint8)
    rgba[..., :3] = 255
    rgba[:, :4, 3], rgba[:, 4:, 3] = 51, 230  # 0.2, 0.9
    w = assets.GltfWriter()
    tex = w.texture(w.image_png(rgba), {"magFilter": 9728, "minFilter": 9728})

    def material(name: str, alpha: float, **extra) -> int:
        pbr = w.lib.PbrMetallicRoughness(
            baseColorFactor=[0.8, 0.8, 0.8, alpha],
            baseColorTexture=w.lib.TextureInfo(index=tex),
            metallicFactor=0.0,
        )
        return w.material(name=name, alphaMode="MASK", pbrMetallicRoughness=pbr, **extra)

    leaf = material("leaf", 1.0)
    faded = material("faded", 0.6, alphaCutoff=0.5)
    gone = material("gone", 0.4, alphaCutoff=0.5)
    w.node(mesh=w.mesh(plane(2.0), leaf))
    w.node(mesh=w.mesh(plane(2.0), faded), translation=[3.0, 0.0, 0.0])
    w.node(mesh=w.mesh(plane(2.0), gone), translation=[6.0, 0.0, 0.0])
    loaded = load(w.save(tmp_path / "mask.glb"))
    assert not any("MASK" in n for n in loaded.notes)
    mats = [i.material for i in loaded.scene.instances]
    assert [m.alpha_cutoff for m in mats] == [0.5, 0.5, 0.5]
    assert all(m.opacity == 1.0 for m in mats)
    assert np.array_equal(mats[0].albedo_texture.pixels[..., 3], rgba[..., 3])
    assert np.array_equal(
        mats[1].albedo_texture.pixels[..., 3], np.round(rgba[..., 3] * 0.6).astype(np.uint8)
    )
    u, inside, step = top_u()
    band = np.abs(u - 0.5) < 0.25 * step
    for mat, cut_half in ((mats[0], u < 0.5), (mats[1], u < 0.5), (mats[2], u >= 0.0)):
        scene = Scene(ambient=(1.0, 1.0, 1.0), background=BACKGROUND)
        scene.add(plane(2.0), mat)
        for technique in TECHNIQUES:
            frame = renderer(W, H).render(scene, TOP, technique=technique)
            cut = inside & ~band & cut_half
            kept = inside & ~band & ~cut_half
            assert cut.sum() > 800
            assert np.all(frame.linear[..., :3][cut] == np.float32(BACKGROUND))
            assert np.all(frame.depth[kept] < 1.0)


def test_bad_alpha_cutoffs_are_refused() -> None:
    tex = Texture.from_array(halves(0.2, 0.9))
    for bad in (-0.1, 1.5, float("nan"), "0.5"):
        with pytest.raises(ValueError, match="alpha_cutoff must be a number in"):
            Material(albedo_texture=tex, alpha_cutoff=bad)
    with pytest.raises(ValueError, match="either cut out .* or transparent"):
        Material(albedo_texture=tex, alpha_cutoff=0.5, opacity=0.5)
