"""AOVs (z_depth, normals, instance_ids, alpha), point clouds and intrinsics cameras against
analytic references written here: ray-cast planes and spheres, pinhole projection."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from vkrender import Camera, Material, PointLight, Scene
from vkrender.renderer import Renderer
from vkrender.scene import plane, uv_sphere
from vkrender.scene.transforms import rotate_x, scale, translate

W, H = 64, 48
ALL = ("z_depth", "normals", "instance_ids", "alpha")
SPHERES = (((-0.8, 0.6, 0.0), 0.6), ((0.9, 0.5, -0.6), 0.5))  # centre, radius


@pytest.fixture(scope="module")
def renderers() -> Iterator[dict[int, Renderer]]:
    """Validated renderers with a transparent background, by sample count (1 and 4)."""
    made = {n: Renderer(W, H, validation=True, background="transparent", msaa=n) for n in (1, 4)}
    yield made
    for r in made.values():
        r.close()


LIGHT = PointLight((2.0, 4.0, 3.0), intensity=12.0)  # every scene's: one set of pipelines


def spheres_scene() -> Scene:
    """A floor (instance 0) and two spheres (1, 2) under one light; names for masks."""
    scene = Scene()
    scene.add(plane(6.0), Material(albedo=(0.5, 0.5, 0.5)), name="floor")
    for k, (centre, radius) in enumerate(SPHERES):
        scene.add(
            uv_sphere(radius, 192, 96),
            Material(albedo=(0.8, 0.2 * k, 0.1)),
            translate(centre),
            name=f"ball{k}",
        )
    scene.add_light(LIGHT)
    return scene


CAMERA = Camera(eye=(0.0, 2.2, 4.5), target=(0.0, 0.4, 0.0), fov_y_deg=50.0)


def pixel_rays(camera: Camera, k: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(H, W, 3) unit world ray directions through pixel centres, from the pinhole model:
    OpenCV camera axes, pixel (x, y) at (u, v) = (x, y) through K (default: the camera's
    vertical field of view, centred), then the camera's basis; and its eye."""
    f = camera.target - camera.eye
    f = f / np.linalg.norm(f)
    right = np.cross(f, camera.up)
    right /= np.linalg.norm(right)
    down = -np.cross(right, f)
    if k is None:
        fy = 0.5 * H / np.tan(np.radians(camera.fov_y_deg) / 2.0)
        k = np.array([[fy, 0.0, (W - 1) / 2.0], [0.0, fy, (H - 1) / 2.0], [0.0, 0.0, 1.0]])
    u, v = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    x, y = (u - k[0, 2]) / k[0, 0], (v - k[1, 2]) / k[1, 1]
    d = x[..., None] * right + y[..., None] * down + f
    return d / np.linalg.norm(d, axis=-1, keepdims=True), np.asarray(camera.eye)


def raycast(camera: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest hit of the floor (|x|, |z| ≤ 3 at y = 0) and the analytic spheres: instance
    id (−1 none), distance t along the ray, unit normal."""
    d, eye = pixel_rays(camera)
    ids = np.full((H, W), -1)
    t_best = np.full((H, W), np.inf)
    normals = np.zeros((H, W, 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -eye[1] / d[..., 1]
    p = eye + t[..., None] * d
    hit = (t > 0) & (np.abs(p[..., 0]) <= 3) & (np.abs(p[..., 2]) <= 3)
    ids[hit], t_best[hit], normals[hit] = 0, t[hit], (0.0, 1.0, 0.0)
    for k, (centre, radius) in enumerate(SPHERES, start=1):
        oc = eye - np.asarray(centre)
        b = np.sum(d * oc, axis=-1)
        disc = b * b - (oc @ oc - radius * radius)
        t = -b - np.sqrt(np.maximum(disc, 0.0))
        near = (disc > 0) & (t > 0) & (t < t_best)
        ids[near], t_best[near] = k, t[near]
        normals[near] = (eye + t[near, None] * d[near] - centre) / radius
    return ids, t_best, normals


def interior(ids: np.ndarray) -> np.ndarray:
    """Pixels whose 3×3 neighbourhood shows one instance (or none): off silhouettes."""
    p = np.pad(ids, 1, mode="edge")
    same = np.ones(ids.shape, dtype=bool)
    for dy in range(3):
        for dx in range(3):
            same &= p[dy : dy + H, dx : dx + W] == ids
    return same


@pytest.mark.parametrize(
    ("technique", "samples"), [("forward", 1), ("forward", 4), ("deferred", 1)]
)
def test_ids_normals_alpha_and_depth_match_raycast(renderers, technique, samples) -> None:
    """Instance ids equal the ray-cast's off silhouettes; normals within 1e-3 of the
    analytic sphere's and floor's; z_depth within 1e-4 relative; alpha exactly 0 on
    background, 1 inside, and fractional on multisampled edges.

    Measured (64×48): ids equal everywhere off silhouettes; normals max 2.7e-4 (forward,
    one sample); z_depth max 3e-6 relative."""
    frame = renderers[samples].render(spheres_scene(), CAMERA, technique=technique, aovs=ALL)
    ids, t, normals = raycast(CAMERA)
    inside = interior(ids)
    np.testing.assert_array_equal(frame.instance_ids[inside], ids[inside])
    assert frame.instance_ids.dtype == np.int32 and frame.normals.dtype == np.float32
    surface = inside & (ids >= 0)
    err = np.linalg.norm(frame.normals[surface] - normals[surface], axis=-1)
    assert err.max() < 1e-3, err.max()
    assert not frame.normals[inside & (ids < 0)].any()
    d, _ = pixel_rays(CAMERA)
    forward = (CAMERA.target - CAMERA.eye) / np.linalg.norm(CAMERA.target - CAMERA.eye)
    z_ref = t * (d @ forward)
    rel = np.abs(frame.z_depth[surface] - z_ref[surface]) / z_ref[surface]
    assert rel.max() < 1e-4, rel.max()
    assert not frame.z_depth[inside & (ids < 0)].any()
    assert np.all(frame.alpha[inside & (ids < 0)] == 0.0)
    assert np.all(frame.color[inside & (ids < 0), 3] == 0)
    assert np.all(frame.color[surface, 3] == 255)
    edges = (frame.alpha > 0) & (frame.alpha < 1)
    assert edges.any() == (samples > 1)
    assert frame.mask("ball1").sum() == np.count_nonzero(frame.instance_ids == 2)


@pytest.mark.parametrize(
    ("technique", "samples"), [("forward", 1), ("forward", 4), ("deferred", 1)]
)
def test_colour_is_bit_identical_with_and_without_aovs(renderers, technique, samples) -> None:
    r = renderers[samples]
    plain = r.render(spheres_scene(), CAMERA, technique=technique)
    with_aovs = r.render(spheres_scene(), CAMERA, technique=technique, aovs=ALL)
    np.testing.assert_array_equal(plain.color, with_aovs.color)
    np.testing.assert_array_equal(plain.linear, with_aovs.linear)
    assert plain.z_depth is None and plain.instance_ids is None


@pytest.mark.parametrize(
    ("samples", "options", "gbuffer"),
    [(1, {}, False), (4, {}, True), (1, {"occlusion_culling": True}, True)],
    ids=["own-pass", "msaa", "culled"],
)
def test_forward_draws_surface_aovs_in_its_own_pass_where_it_can(
    renderers, samples, options, gbuffer
) -> None:
    """A one-sample forward frame writes normals and ids from its own pass (no G-buffer
    pass); with MSAA or occlusion culling it draws the G-buffer pass after its own. Either
    way the ids equal the ray-cast's off silhouettes and the normals are within 1e-3."""
    r = renderers[samples]
    with r.prepare(
        spheres_scene(), CAMERA, aovs=("normals", "instance_ids"), **options
    ) as prepared:
        prepared.run()
        frame = prepared.frame()
        passes = prepared.gpu_ms()
        arrays = (frame.normals, frame.instance_ids)
        prepared.run()
        prepared.frame(into=frame)  # the AOVs' arrays written over, not new ones
    assert frame.normals is arrays[0] and frame.instance_ids is arrays[1]
    assert ("aov_gbuffer" in passes) == gbuffer and "aov_surfaces" in passes
    ids, _, normals = raycast(CAMERA)
    inside = interior(ids)
    np.testing.assert_array_equal(frame.instance_ids[inside], ids[inside])
    surface = inside & (ids >= 0)
    err = np.linalg.norm(frame.normals[surface] - normals[surface], axis=-1)
    assert err.max() < 1e-3, err.max()


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_normals_are_the_mapped_ones(renderers, technique) -> None:
    """A floor with a constant tangent-space normal map n_t (the plane's tangent +X,
    bitangent −Z, normal +Y): the normals AOV is n_t.x X + n_t.y (−Z) + n_t.z Y on every
    covered pixel within 1e-3, from the forward pass's own targets and from the G-buffer."""
    from vkrender.scene.texture import Texture

    n_t = np.array([0.3, 0.45, 0.84])
    n_t /= np.linalg.norm(n_t)
    pixels = np.broadcast_to(np.r_[n_t * 0.5 + 0.5, 1.0], (4, 4, 4)).astype(np.float32)
    scene = Scene()
    scene.add(plane(6.0), Material(normal_texture=Texture(pixels)), name="floor")
    scene.add_light(LIGHT)
    frame = renderers[1].render(scene, CAMERA, technique=technique, aovs=("normals",))
    covered = np.linalg.norm(frame.normals, axis=-1) > 0
    assert covered.sum() > W * H // 4
    expected = np.array([n_t[0], n_t[2], -n_t[1]])
    err = np.linalg.norm(frame.normals[covered] - expected, axis=-1)
    assert err.max() < 1e-3, err.max()


def test_ids_of_instances_drawn_out_of_the_scenes_order(renderers) -> None:
    """Two instances of one sphere mesh around the floor (ball0, floor, ball1): the G-buffer
    groups the sphere's instances, so its records are not in the scene's order, and the
    ids are still places in ``scene.instances`` (equal to the ray-cast's off silhouettes)."""
    sphere = uv_sphere(1.0, 192, 96)
    scene = Scene()
    (c0, r0), (c1, r1) = SPHERES
    scene.add(sphere, Material(albedo=(0.8, 0.0, 0.1)), translate(c0) @ scale(r0), name="ball0")
    scene.add(plane(6.0), Material(albedo=(0.5, 0.5, 0.5)), name="floor")
    scene.add(sphere, Material(albedo=(0.8, 0.2, 0.1)), translate(c1) @ scale(r1), name="ball1")
    scene.add_light(LIGHT)
    ids, _, _ = raycast(CAMERA)
    expected = np.array([1, 0, 2])[ids] * (ids >= 0) - (ids < 0)  # the ray-cast's order
    inside = interior(ids)
    for technique in ("forward", "deferred"):
        frame = renderers[1].render(scene, CAMERA, technique=technique, aovs=("instance_ids",))
        np.testing.assert_array_equal(frame.instance_ids[inside], expected[inside])


def test_surface_aovs_of_an_odd_sized_frame(renderer) -> None:
    """61×37 pixels (not a multiple of the four pixels an invocation of the AOVs' compute
    pass makes): z_depth is the float64 linearisation of the frame's depth within 1e-5
    relative, and the ids and unit normals cover exactly the pixels with a surface."""
    r = renderer(61, 37)
    frame = r.render(
        spheres_scene(),
        CAMERA,
        technique="deferred",
        readback=True,
        aovs=("z_depth", "normals", "instance_ids"),
    )
    covered = frame.depth < 1.0
    assert 0 < covered.sum() < covered.size
    z_ref = CAMERA.linearize_depth(frame.depth)
    np.testing.assert_allclose(frame.z_depth[covered], z_ref[covered], rtol=1e-5)
    assert not frame.z_depth[~covered].any()
    np.testing.assert_array_equal(frame.instance_ids >= 0, covered)
    assert set(np.unique(frame.instance_ids).tolist()) == {-1, 0, 1, 2}
    lengths = np.linalg.norm(frame.normals[covered], axis=-1)
    np.testing.assert_allclose(lengths, 1.0, atol=1e-5)
    assert not frame.normals[~covered].any()


def facing_plane(distance: float) -> Scene:
    """A 40×40 quad facing +Z at z = −distance (the camera at the origin looks down −Z)."""
    scene = Scene()
    scene.add(plane(40.0), Material(), translate((0, 0, -distance)) @ rotate_x(np.pi / 2))
    scene.add_light(LIGHT)
    return scene


@pytest.mark.parametrize("ortho", [None, 3.0], ids=["perspective", "orthographic"])
@pytest.mark.parametrize(
    "aovs", [("z_depth",), ("z_depth", "instance_ids")], ids=["host", "device"]
)
def test_plane_depth_and_point_cloud(renderers, ortho, aovs) -> None:
    """A plane 7.25 units away: z_depth is 7.25 within 1e-4 relative on every pixel, and
    its point cloud lies in the plane z = −7.25 within 1e-4. z_depth alone is linearised
    on the host, beside the ids by the AOVs' compute pass."""
    camera = Camera(eye=(0, 0, 0), target=(0, 0, -1), ortho_height=ortho, near=0.5, far=50.0)
    frame = renderers[1].render(facing_plane(7.25), camera, aovs=aovs)
    assert np.all(frame.z_depth > 0)
    np.testing.assert_allclose(frame.z_depth, 7.25, rtol=1e-4)
    points, colours = frame.point_cloud(camera)
    assert points.shape == (W * H, 3) and colours.shape == (W * H, 4)
    np.testing.assert_allclose(points[:, 2], -7.25, atol=1e-4 * 7.25)
    assert np.ptp(points[:, 0]) > 1.0  # spread over the image, not one point


def test_sphere_point_cloud_lies_on_it(renderers, tmp_path) -> None:
    """Every back-projected pixel of a sphere lies on it within 1e-3 (the tessellation's
    sagitta at 192×96 segments is 1.3e-4 of the radius)."""
    scene = Scene()
    centre, radius = np.array([0.2, -0.1, -4.0]), 1.0
    scene.add(uv_sphere(radius, 192, 96), Material(), translate(centre))
    scene.add_light(LIGHT)
    camera = Camera(eye=(0, 0, 0), target=(0, 0, -1), fov_y_deg=50.0)
    frame = renderers[4].render(scene, camera, aovs=("z_depth",))
    points, colours = frame.point_cloud(camera)
    assert len(points) > 300
    dist = np.abs(np.linalg.norm(points - centre, axis=1) - radius)
    assert dist.max() < 1e-3, dist.max()
    import trimesh

    from vkrender.io.point_clouds import save_ply

    path = save_ply(points, colours, tmp_path / "sphere.ply")
    cloud = trimesh.load(path)
    np.testing.assert_allclose(cloud.vertices, points, atol=1e-12)
    np.testing.assert_array_equal(cloud.colors, colours)


K = np.array([[60.0, 0.0, 36.5], [0.0, 52.0, 19.0], [0.0, 0.0, 1.0]])  # fx ≠ fy, off centre


def test_projection_with_intrinsics_lands_where_it_renders(renderers) -> None:
    """A small square parallel to the image plane (its image is a parallelogram whose
    centroid is its centre's image) at a world point P: K [R|t] P in pixels lands within
    0.5 px of the centroid of its rendered mask, for an off-centre, non-square K."""
    pose = translate((0.4, 1.0, 3.0)) @ rotate_x(-0.15) @ np.diag([1.0, -1.0, -1.0, 1.0])
    camera = Camera.from_intrinsics(K, W, H, pose, convention="opencv")
    p_world = np.array([-0.3, 0.9, -0.5])
    r_gl = camera.pose("opengl")
    scene = Scene()
    orient = np.eye(4)
    orient[:3, :3] = r_gl[:3, :3]  # the quad faces the camera (its +Y along the view's +Z)
    scene.add(plane(0.6), Material(), translate(p_world) @ orient @ rotate_x(np.pi / 2), name="sq")
    scene.add_light(LIGHT)
    frame = renderers[1].render(scene, camera, aovs=("instance_ids",))
    ys, xs = np.nonzero(frame.mask("sq"))
    assert len(xs) > 20
    cam = np.linalg.inv(camera.pose("opencv")) @ np.append(p_world, 1.0)
    u, v = K[0, 0] * cam[0] / cam[2] + K[0, 2], K[1, 1] * cam[1] / cam[2] + K[1, 2]
    assert abs(xs.mean() - u) < 0.5 and abs(ys.mean() - v) < 0.5, (xs.mean(), u, ys.mean(), v)
    assert abs(u - (W - 1) / 2) > 3 or abs(v - (H - 1) / 2) > 3  # off the image centre


def test_from_intrinsics_renders_the_same_image(renderers) -> None:
    """A Camera, its K and pose, and the Camera made back from them: the same image."""
    r = renderers[1]
    again = Camera.from_intrinsics(CAMERA.intrinsics(W, H), W, H, CAMERA.pose("opencv"))
    a = r.render(spheres_scene(), CAMERA).color.astype(int)
    b = r.render(spheres_scene(), again).color.astype(int)
    assert np.abs(a - b).max() <= 1 and np.mean(a != b) < 0.01


def test_bad_aovs_are_refused_before_gpu_work(renderer) -> None:
    r = renderer(W, H)
    with pytest.raises(ValueError, match="unknown AOV 'depth'"):
        r.render(spheres_scene(), CAMERA, aovs=("depth",))
    with pytest.raises(ValueError, match="transparent"):
        r.render(spheres_scene(), CAMERA, aovs=("alpha",))
    with pytest.raises(ValueError, match="readback=False"):
        r.prepare(spheres_scene(), CAMERA, aovs=("z_depth",), readback=False)
    with pytest.raises(ValueError, match="alpha channel"):
        Renderer(W, H, output_format="rgb565", background="transparent")
    with pytest.raises(ValueError, match="background"):
        Renderer(W, H, background="black")


def test_repr_png_and_mask_errors(renderers) -> None:
    import io

    from PIL import Image as PILImage

    frame = renderers[1].render(spheres_scene(), CAMERA, aovs=("instance_ids",))
    png = PILImage.open(io.BytesIO(frame._repr_png_()))
    np.testing.assert_array_equal(np.asarray(png), frame.color)
    with pytest.raises(KeyError, match="ball0"):
        frame.mask("helmet")
