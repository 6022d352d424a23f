"""Texture maps in the renderer (SPEC §5): the UV convention, albedo / normal / emissive maps
against ray-cast references sampled with tests/reference/sampler.py, forward vs deferred, and
untextured scenes left as they were."""

from __future__ import annotations

import dataclasses
from dataclasses import replace

import numpy as np
import pytest
from PIL import Image as PILImage

from reference import brdf as ref_brdf
from reference import color as ref_color
from reference import raycast
from reference import sampler as ref
from vkrender import (
    Camera,
    DirectionalLight,
    Material,
    PointLight,
    Scene,
    cube,
    default_scene,
    plane,
)
from vkrender.color import encode_srgb8
from vkrender.scene.texture import Sampler, Texture
from vkrender.scene.transforms import translate
from vkrender.textures import Atlas

W, H = 96, 80
NEAREST = Sampler(mag="nearest", min="nearest", mipmap="none")
BILINEAR = Sampler(mag="linear", min="linear", mipmap="none", wrap_u="repeat")
TOP = Camera(eye=(0.0, 4.0, 0.0), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), fov_y_deg=40.0)


def marked(size: int = 8) -> np.ndarray:
    """Grey, with the top-left texel of the image (row 0, column 0) red."""
    pixels = np.full((size, size, 3), 0.2, np.float32)
    pixels[0, 0] = (1.0, 0.0, 0.0)
    return pixels


def flat_scene(mesh, material: Material, ambient: float = 1.0) -> Scene:
    scene = Scene(ambient=(ambient,) * 3, background=(0.0, 0.0, 0.0))
    scene.add(mesh, material)
    return scene


def red_centroid(frame) -> tuple[float, float]:
    lin = frame.linear[..., :3]
    red = (lin[..., 0] > 0.5) & (lin[..., 1] < 0.1)
    assert red.sum() > 4
    ys, xs = np.nonzero(red)
    return float(xs.mean()), float(ys.mean())


def footprint(frame) -> tuple[float, float, float, float]:
    ys, xs = np.nonzero(frame.depth < 1.0)
    return xs.min(), xs.max(), ys.min(), ys.max()


@pytest.mark.parametrize("technique", ["forward", "deferred"])
@pytest.mark.parametrize("source", ["array", "png"])
def test_a_marked_corner_shows_where_the_image_has_it(renderer, tmp_path, technique, source):
    """The image's top-left texel (as an array's row 0 or a PNG file's first row) shows at
    the top-left of a plane seen from above with -Z up the screen (the plane's documented
    UV layout: u along +X, v along -Z) and of the cube's +Z face seen from the front."""
    pixels = marked()
    if source == "png":
        path = tmp_path / "marked.png"
        PILImage.fromarray(np.round(pixels * 255).astype(np.uint8)).save(path)
        tex = Texture.from_file(path, srgb=False, mipmaps=False)
    else:
        tex = Texture.from_array(pixels, mipmaps=False)
    mat = Material(albedo=(1.0, 1.0, 1.0), model="lambert", albedo_texture=tex, sampler=NEAREST)
    r = renderer(W, H)
    front = Camera(eye=(0.0, 0.0, 4.0), target=(0.0, 0.0, 0.0), fov_y_deg=40.0)
    for mesh, camera in ((plane(2.0), TOP), (cube(1.5), front)):
        frame = r.render(flat_scene(mesh, mat), camera, technique=technique)
        x, y = red_centroid(frame)
        x0, x1, y0, y1 = footprint(frame)
        assert x < x0 + 0.25 * (x1 - x0) and y < y0 + 0.25 * (y1 - y0), (mesh.name, x, y)


def plane_reference(
    tex_levels: list[np.ndarray], sampler: ref.SamplerState, size: float = 2.0
) -> tuple[np.ndarray, np.ndarray]:
    """Ray-cast the plane from TOP: the Vulkan texture coordinate of each pixel centre
    (u along +X from the -X edge, v = 1 - v_mesh with v_mesh along -Z) and the bilinear
    sample there; NaN where the plane is missed."""
    o, d = raycast.camera_rays(TOP.eye, TOP.target, TOP.up, TOP.fov_y_deg, W, H)
    t = raycast.ray_plane(o, d, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    p = o + t[..., None] * d
    h = size / 2
    inside = (np.abs(p[..., 0]) < h) & (np.abs(p[..., 2]) < h)
    u = (p[..., 0] + h) / size
    v_mesh = (h - p[..., 2]) / size
    st = np.stack([u, 1.0 - v_mesh], -1).reshape(-1, 2)
    st = np.nan_to_num(st)
    got = ref.sample(tex_levels, st, np.zeros(len(st)), sampler).reshape(H, W, 4)
    return np.where(inside[..., None], got, np.nan), inside


def interior(inside: np.ndarray) -> np.ndarray:
    """Pixels whose 8 neighbours are inside too (the plane's edge pixels are partial)."""
    m = inside.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            m &= np.roll(np.roll(inside, dy, 0), dx, 1)
    return m


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_albedo_map_matches_a_ray_cast_reference(renderer, technique) -> None:
    """L = k_d × texture × ambient, bilinear at level 0 (mipmap none) of an RGBA32F map;
    deferred stores k_d in its RGBA8 G-buffer (±0.5/255)."""
    rng = np.random.default_rng(3)
    pixels = rng.random((16, 16, 4)).astype(np.float32)
    pixels[..., 3] = 1.0
    tex = Texture.from_array(pixels, mipmaps=False)
    mat = Material(albedo=(1.0, 1.0, 1.0), model="lambert", albedo_texture=tex, sampler=BILINEAR)
    frame = renderer(W, H).render(flat_scene(plane(2.0), mat, 0.5), TOP, technique=technique)
    want, inside = plane_reference([pixels.astype(np.float64)], ref.SamplerState(mipmap="none"))
    m = interior(inside)
    err = np.abs(frame.linear[..., :3] - 0.5 * want[..., :3])[m]
    tol = 0.5 * (0.5 / 255 + 1e-3) if technique == "deferred" else 0.5 * 1e-3
    # (deferred: the RGBA8 rounding is uniform, its mean half its bound)
    assert err.max() < tol and err.mean() < tol / 2, (err.max(), err.mean())
    # The test can fail: without the v flip the image shows upside down.
    flipped = want[::-1]
    assert np.nanmax(np.abs(frame.linear[..., :3] - 0.5 * flipped[..., :3])[m]) > 0.05


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_emissive_and_roughness_metallic_maps_alone(renderer, technique) -> None:
    """Each map alone (in deferred: a G-buffer with that material target only). An emissive
    map adds its colour (black albedo, no lights: L = emission; deferred stores it in
    half floats, 2^-11 relative); a roughness-metallic map scales metallic by its B channel
    (metallic 1 with B = 0: k_d is the base colour again)."""
    rng = np.random.default_rng(4)
    pixels = rng.random((8, 8, 4)).astype(np.float32)
    pixels[..., 3] = 1.0
    tex = Texture.from_array(pixels, mipmaps=False)
    mat = Material(albedo=(0.0, 0.0, 0.0), emissive_texture=tex, sampler=BILINEAR)
    r = renderer(W, H)
    frame = r.render(flat_scene(plane(2.0), mat, 0.0), TOP, technique=technique)
    want, inside = plane_reference([pixels.astype(np.float64)], ref.SamplerState(mipmap="none"))
    m = interior(inside)
    assert np.abs(frame.linear[..., :3] - want[..., :3])[m].max() < 1e-3
    rm = np.zeros((4, 4, 4), np.float32)
    rm[..., 1] = 1.0  # roughness × 1, metallic × 0
    base = Material.metallic_roughness((0.6, 0.3, 0.1), metallic=1.0, roughness=0.5)
    textured = Material(**{**base.__dict__, "roughness_metallic_texture": Texture(rm)})
    dielectric = Material.metallic_roughness((0.6, 0.3, 0.1), metallic=0.0, roughness=0.5)
    a = r.render(flat_scene(plane(2.0), textured, 1.0), TOP, technique=technique).linear
    b = r.render(flat_scene(plane(2.0), dielectric, 1.0), TOP, technique=technique).linear
    np.testing.assert_allclose(a[m], b[m], atol=1e-5)
    metal = r.render(flat_scene(plane(2.0), base, 1.0), TOP, technique=technique).linear
    assert np.abs(metal[m] - b[m]).max() > 0.1


def test_srgb_albedo_map_is_decoded_exactly(renderer) -> None:
    """An 8-bit sRGB albedo map (which the renderer keeps as 16-bit linear texels): nearest
    sampling gives the IEC 61966-2-1 decode of each byte, within 16-bit precision."""
    rng = np.random.default_rng(5)
    pixels = rng.integers(0, 256, (8, 8, 4), dtype=np.uint8)
    pixels[..., 3] = 255
    tex = Texture.from_array(pixels, srgb=True, mipmaps=False)
    assert tex.format == "rgba8_srgb"
    mat = Material(albedo=(1.0, 1.0, 1.0), model="lambert", albedo_texture=tex, sampler=NEAREST)
    frame = renderer(W, H).render(flat_scene(plane(2.0), mat, 1.0), TOP)
    decoded = ref_color.srgb_to_linear(pixels[..., :3] / 255.0)
    want, inside = plane_reference(
        [np.dstack([decoded, np.ones((8, 8))])],
        ref.SamplerState(mag="nearest", min="nearest", mipmap="none"),
    )
    m = interior(inside)
    for axis in (0, 1):  # away from texel edges, where nearest may pick either texel
        for step in (-1, 1):
            m &= np.all(np.roll(want, step, axis) == want, axis=-1)
    assert m.sum() > 500
    err = np.abs(frame.linear[..., :3] - want[..., :3])[m]
    assert err.max() < 2e-5, err.max()


def smooth_map(rng: np.random.Generator, lo: float, hi: float) -> np.ndarray:
    """A 4×4 RGBA32F map of values in [lo, hi] (alpha 1): few texels, so that bilinear
    filtering changes the value slowly across the plane."""
    pixels = (lo + (hi - lo) * rng.random((4, 4, 4))).astype(np.float32)
    pixels[..., 3] = 1.0
    return pixels


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_roughness_metallic_and_emissive_maps_match_a_ray_cast_reference(
    renderer, technique
) -> None:
    """A metallic-roughness plane (glTF: roughness × G, metallic × B of its map) with an
    emissive map, under a directional light, against a ray-cast reference:
    L = k_d ambient + f_r(l, v) (n·l) π L_i + emission, with k_d = base (1 - metallic) and
    f_r reference.brdf.metallic_roughness at the bilinearly sampled roughness and metallic
    of each pixel. The same plane shaded with the unmapped factors is far off (the maps
    reached the shading)."""
    rng = np.random.default_rng(7)
    rm_pixels, emissive_pixels = smooth_map(rng, 0.25, 1.0), smooth_map(rng, 0.0, 0.3)
    base_color = np.array([0.8, 0.6, 0.4])  # exact in the RGBA8 G-buffer
    mat = replace(
        Material.metallic_roughness(tuple(base_color), metallic=1.0, roughness=1.0),
        roughness_metallic_texture=Texture.from_array(rm_pixels, mipmaps=False),
        emissive_texture=Texture.from_array(emissive_pixels, mipmaps=False),
        sampler=BILINEAR,
    )
    scene = flat_scene(plane(2.0), mat, 0.2)
    l_dir = np.array([0.3, 0.8, 0.4])
    l_dir /= np.linalg.norm(l_dir)
    scene.add_light(DirectionalLight(tuple(-l_dir), color=(1.0, 0.9, 0.8), intensity=2.0))
    frame = renderer(W, H).render(scene, TOP, technique=technique)

    state = ref.SamplerState(mipmap="none")
    rm, inside = plane_reference([rm_pixels.astype(np.float64)], state)
    emission, _ = plane_reference([emissive_pixels.astype(np.float64)], state)
    m = interior(inside)
    o, d = raycast.camera_rays(TOP.eye, TOP.target, TOP.up, TOP.fov_y_deg, W, H)
    x = (o + raycast.ray_plane(o, d, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))[..., None] * d)[m]
    n = np.broadcast_to([0.0, 1.0, 0.0], x.shape)
    v = (np.asarray(TOP.eye) - x) / np.linalg.norm(np.asarray(TOP.eye) - x, axis=1)[:, None]
    l = np.broadcast_to(l_dir, x.shape)
    radiance = np.array([1.0, 0.9, 0.8]) * 2.0

    def reference(roughness: np.ndarray, metallic: np.ndarray, e: np.ndarray) -> np.ndarray:
        f_r = ref_brdf.metallic_roughness(n, l, v, base_color, metallic, roughness)
        k_d = base_color * (1.0 - metallic)[:, None]
        return k_d * 0.2 + f_r * (float(l_dir[1]) * np.pi) * radiance + e

    want = reference(rm[..., 1][m], rm[..., 2][m], emission[..., :3][m])
    err = np.abs(frame.linear[..., :3][m] - want)
    # Deferred (measured max 2.5e-4): the emission in half floats (2^-12 relative), roughness
    # and metallic in RG16 (1/131070), the normal octahedral in RG16 (~3e-5); its RGBA8
    # albedo is exact for this base colour. Forward measured 1.6e-6.
    tol = 1e-3 if technique == "deferred" else 2e-5
    assert err.max() < tol and err.mean() < tol / 5, (err.max(), err.mean())
    unmapped = reference(np.ones(len(x)), np.ones(len(x)), np.zeros((len(x), 3)))
    assert np.abs(frame.linear[..., :3][m] - unmapped).mean() > 0.05


@pytest.mark.parametrize("lighting", ["fullscreen", "tiled"])
def test_all_four_maps_forward_and_deferred_agree(renderer, lighting) -> None:
    """The textured default scene with roughness-metallic and emissive maps added to its
    back row (metallic-roughness and GGX models, so that the maps matter) and to the floor:
    forward and deferred within 0.5 LSB mean, through either lighting pass (a light with a
    range takes the tiled compute one)."""
    rng = np.random.default_rng(9)
    rm = Texture.from_array(smooth_map(rng, 0.2, 1.0), name="roughness metallic")
    glow = Texture.from_array(smooth_map(rng, 0.0, 0.4), srgb=True, name="glow")
    scene, camera = default_scene()
    if lighting == "tiled":
        scene.add_light(
            PointLight((0.0, 2.5, -1.5), color=(1.0, 0.6, 0.3), intensity=5.0, range=5.0)
        )
    for i, inst in enumerate(scene.instances):
        mat = inst.material
        if mat.textured:
            model = "ggx" if mat.name == "bricks" else "metallic_roughness"
            mapped = replace(
                mat,
                model=model,
                roughness=0.8,
                metallic=0.9,
                roughness_metallic_texture=rm,
                emissive_texture=glow,
            )
            scene.instances[i] = replace(inst, material=mapped)
    r = renderer(320, 180)
    fwd = r.render(scene, camera)
    dfr = r.render(scene, camera, technique="deferred")
    assert ("tiles" in dfr.gpu_ms) == (lighting == "tiled")
    diff = np.abs(fwd.color.astype(np.int16) - dfr.color)[..., :3]
    assert diff.mean() < 0.5, diff.mean()
    # the maps changed the picture (in both)
    plain, _ = default_scene()
    plain.lights = scene.lights
    before = r.render(plain, camera, technique="deferred")
    assert np.abs(before.color.astype(np.int16) - dfr.color)[..., :3].mean() > 1.0


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_normal_map_tilts_the_normal_in_the_tangent_frame(renderer, technique) -> None:
    """A constant tangent-space normal n_t on the plane (tangent +X along u, bitangent -Z
    along v, normal +Y) lit by a directional light with a Lambert BRDF: L = k_d L_i
    max(n·l, 0) with n = n_t.x X + n_t.y (-Z) + n_t.z Y. Its mirror image (n_t.y negated,
    the other handedness) is far off."""
    n_t = np.array([0.3, 0.45, 0.84])
    n_t /= np.linalg.norm(n_t)
    pixels = np.broadcast_to(np.r_[n_t * 0.5 + 0.5, 1.0], (4, 4, 4)).astype(np.float32)
    mat = Material(
        albedo=(0.8, 0.8, 0.8), model="lambert", normal_texture=Texture(pixels), sampler=NEAREST
    )
    scene = flat_scene(plane(2.0), mat, 0.0)
    l_dir = np.array([0.2, 0.6, 0.5])
    l_dir /= np.linalg.norm(l_dir)
    scene.add_light(DirectionalLight(tuple(-l_dir), color=(1.0, 1.0, 1.0), intensity=1.0))
    frame = renderer(W, H).render(scene, TOP, technique=technique)
    tangent, bitangent, normal = np.eye(3)[0], -np.eye(3)[2], np.eye(3)[1]
    n = n_t[0] * tangent + n_t[1] * bitangent + n_t[2] * normal
    want = 0.8 * max(float(n @ l_dir), 0.0)
    _, inside = plane_reference([pixels.astype(np.float64)], ref.SamplerState())
    got = frame.linear[..., 0][interior(inside)]
    np.testing.assert_allclose(got, want, atol=2e-3)
    mirrored = n_t[0] * tangent - n_t[1] * bitangent + n_t[2] * normal
    assert abs(0.8 * float(mirrored @ l_dir) - want) > 0.05


def test_textured_default_scene_forward_and_deferred_agree(renderer) -> None:
    """The default scene (checker floor, albedo-mapped, normal-mapped and both spheres,
    the sky): forward and deferred within 0.5 LSB mean; and, with its lights' shadows and
    its sky off, its
    untextured spheres are byte-identical to the untextured scene's (the maps do not change
    untextured shading)."""
    r = renderer(320, 180)
    scene, camera = default_scene()
    fwd = r.render(scene, camera)
    dfr = r.render(scene, camera, technique="deferred")
    diff = np.abs(fwd.color.astype(np.int16) - dfr.color)[..., :3]
    assert diff.mean() < 0.5, diff.mean()
    # Without shadows (the back row would shade the front spheres) and without the sky (the
    # untextured scene has none; it would light the spheres): maps alone change nothing.
    unshadowed = [dataclasses.replace(light, shadows=False) for light in scene.lights]
    scene.lights = unshadowed
    plain, _ = default_scene(textures=False)
    scene.environment, scene.ambient = None, plain.ambient
    fwd = r.render(scene, camera)
    plain.lights = unshadowed
    old = r.render(plain, camera, technique="deferred")
    old_fwd = r.render(plain, camera)
    spheres = np.isin(old.gbuffer["instance"], np.arange(1, 6)) & (old.depth == fwd.depth)
    assert spheres.sum() > 1000
    np.testing.assert_array_equal(fwd.color[spheres], old_fwd.color[spheres])
    # the floor did change
    floor = old.gbuffer["instance"] == 0
    assert np.abs(fwd.color[floor].astype(int) - old_fwd.color[floor]).mean() > 5


def test_texture_paths_reject_what_they_cannot_do(renderer) -> None:
    tex = Texture(np.ones((2, 2, 4), np.float32))
    r = renderer(W, H)
    with pytest.raises(ValueError, match="shading='flat'"):
        r.render(flat_scene(plane(2.0), Material(albedo_texture=tex)), TOP, shading="flat")
    with pytest.raises(TypeError, match="albedo_texture must be a vkrender.Texture"):
        Material(albedo_texture="brick.png")  # type: ignore[arg-type]


def test_atlas_sub_image_renders_as_its_own_texture(renderer) -> None:
    """A plane mapped to one image of a three-image atlas (gutters of 8 texels, so 4 mip
    levels; slots aligned to 8) and the same plane with that image as its own texture
    (clamp_to_edge, trilinear, mipmapped), seen obliquely (magnified in front, minified
    over several levels towards the back):
    the same pixels within 1 LSB away from the image's edges; and one binding for both
    atlas materials (one group of maps)."""
    rng = np.random.default_rng(8)
    images = [encode_srgb8(rng.random((h, w, 3)) ** 2) for h, w in ((32, 48), (64, 64), (16, 40))]
    atlas = Atlas.pack(images, padding=8)
    assert atlas.texture.levels == 4
    for x, y, _, _ in atlas.texel_rects:
        assert x % 8 == 0 and y % 8 == 0
    np.testing.assert_array_equal(
        atlas.texture.pixels[
            atlas.texel_rects[1][1] : atlas.texel_rects[1][1] + 64,
            atlas.texel_rects[1][0] : atlas.texel_rects[1][0] + 64,
            :3,
        ],
        images[1],
    )
    trilinear = Sampler(wrap_u="clamp_to_edge")
    own = Material(
        albedo=(1.0, 1.0, 1.0),
        model="lambert",
        albedo_texture=Texture.from_array(images[1], srgb=True),
        sampler=trilinear,
    )
    shared = Material(
        albedo=(1.0, 1.0, 1.0), model="lambert", albedo_texture=atlas.texture, sampler=trilinear
    )
    camera = Camera(eye=(0.0, 0.9, 2.2), target=(0.0, 0.0, -0.4), fov_y_deg=50.0)
    r = renderer(160, 120)
    base = plane(2.0)
    a = r.render(flat_scene(base, own), camera)
    scene = flat_scene(atlas.remap(base, 1), shared)
    scene.add(
        atlas.remap(cube(0.3), 0), replace(shared, albedo=(0.5, 0.5, 0.5)), translate((5, 0, 0))
    )
    b = r.render(scene, camera)
    inside = a.depth < 1.0
    # away from the image's edges: pixels more than one texel of level 3 (8 of level 0,
    # 0.25 on the plane) inside: nearer, bilinear filtering of level 3 reads the gutter
    o, d = raycast.camera_rays(camera.eye, camera.target, camera.up, camera.fov_y_deg, 160, 120)
    t = raycast.ray_plane(o, d, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    p = o + t[..., None] * d
    margin = 1.0 - 0.3
    away = inside & (np.abs(p[..., 0]) < margin) & (np.abs(p[..., 2]) < margin)
    assert away.sum() > 1500
    diff = np.abs(a.color.astype(int) - b.color)[away][:, :3]
    assert diff.max() <= 1, diff.max()
    from vkrender.gpu_scene.material_maps import MaterialMaps

    maps = MaterialMaps(r.device, [shared, replace(shared, albedo=(0.5, 0.5, 0.5))])
    try:
        assert len(maps.groups) == 1 and len(maps.textures) == 1
    finally:
        maps.close()


def test_sphere_tangents_follow_u_and_the_bitangent_v() -> None:
    """vertex_tangents on a UV sphere against the analytic frame: T ∥ ∂P/∂u =
    (-sin φ, 0, -cos φ) and B = w N × T ∥ ∂P/∂v (towards the north pole), away from the
    poles (where u is degenerate) and the seam (whose duplicated vertices see triangles on
    one side only, as in any per-vertex method: tilted by half a segment)."""
    from vkrender.scene.geometry import uv_sphere, vertex_tangents

    segments, rings = 32, 16
    mesh = uv_sphere(1.0, segments, rings)
    t = vertex_tangents(mesh.positions, mesh.normals, mesh.uvs, mesh.indices).astype(np.float64)
    i, j = np.divmod(np.arange(mesh.vertex_count), segments + 1)
    theta, phi = np.pi * i / rings, 2 * np.pi * j / segments
    keep = (i > 0) & (i < rings) & (j > 0) & (j < segments)
    want_t = np.stack([-np.sin(phi), np.zeros_like(phi), -np.cos(phi)], -1)
    want_b = -np.stack(
        [np.cos(theta) * np.cos(phi), -np.sin(theta), -np.cos(theta) * np.sin(phi)], -1
    )
    # within 0.6° (measured 0.3°: the corner angles of a sphere's triangles are not quite
    # symmetric about a vertex; unweighted sums were off by 2°)
    np.testing.assert_allclose(t[keep, :3], want_t[keep], atol=1e-2)
    b = t[:, 3:4] * np.cross(mesh.normals, t[:, :3])
    np.testing.assert_allclose(b[keep], want_b[keep], atol=1e-2)
    assert np.all(t[:, 3] == 1.0)  # the sphere's texture is not mirrored
