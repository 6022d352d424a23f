"""Multisample anti-aliasing of the forward technique (`vkrender.techniques.msaa`).

The reference for coverage is analytic: a triangle's vertices projected in numpy, the
Vulkan specification's standard sample locations tested against its edges, and the
resolve's mean taken in linear space: a pixel with k of N samples on a black surface over
a white background holds 1 - k/N, and shows encode_sRGB(1 - k/N).
"""

from __future__ import annotations

import numpy as np
import pytest

from reference.color import encode_srgb8
from vkrender import Camera, Material, Mesh, Scene, default_scene, plane
from vkrender.errors import FormatError
from vkrender.renderer import Renderer
from vkrender.scene.transforms import translate
from vkrender.techniques.msaa import SAMPLE_COUNTS, device_sample_counts

W, H = 96, 72

# The standard sample locations of the Vulkan specification ("Multisampling", table
# "Standard sample locations"), in pixel coordinates from the top-left corner.
STANDARD_LOCATIONS = {
    2: [(0.75, 0.75), (0.25, 0.25)],
    4: [(0.375, 0.125), (0.875, 0.375), (0.125, 0.625), (0.625, 0.875)],
    8: [
        (0.5625, 0.3125),
        (0.4375, 0.6875),
        (0.8125, 0.5625),
        (0.3125, 0.1875),
        (0.1875, 0.8125),
        (0.0625, 0.4375),
        (0.6875, 0.9375),
        (0.9375, 0.0625),
    ],
}
# Samples closer than this to an edge (pixels) are not judged: the rasteriser snaps
# vertices to its sub-pixel grid (1/256 px on llvmpipe) and breaks ties by its own rule.
EDGE_BAND = 0.01

TRIANGLE = np.array([(-1.2, -0.9, -3.0), (1.3, -0.4, -3.0), (-0.2, 1.1, -3.0)])
CAMERA = Camera(eye=(0.0, 0.0, 0.0), target=(0.0, 0.0, -1.0), fov_y_deg=60.0)


def offered_counts(renderer) -> list[int]:
    counts = [n for n in device_sample_counts(renderer(W, H).device) if n > 1]
    assert counts, "the device offers no multisample count (lavapipe offers 4)"
    return counts


@pytest.fixture(scope="module")
def msaa_renderers():
    """Renderer(W, H, msaa=n) per count the device offers, closed at the end."""
    made: dict[int, Renderer] = {}

    def get(n: int) -> Renderer:
        if n not in made:
            made[n] = Renderer(W, H, validation=True, msaa=n)
        return made[n]

    yield get
    for r in made.values():
        r.close()


def black_triangle_on_white() -> Scene:
    """One black, non-reflecting triangle facing the camera, no lights or ambient, over a
    white background: its radiance is 0, the background's 1."""
    mesh = Mesh(
        positions=TRIANGLE.astype(np.float32),
        normals=np.tile(np.float32([0.0, 0.0, 1.0]), (3, 1)),
        uvs=np.zeros((3, 2), np.float32),
        indices=np.array([[0, 1, 2]], np.uint32),
        name="triangle",
    )
    scene = Scene(ambient=(0.0, 0.0, 0.0), background=(1.0, 1.0, 1.0))
    scene.add(mesh, Material(albedo=(0.0, 0.0, 0.0), f0=0.0, model="lambert"))
    return scene


def projected_triangle() -> tuple[np.ndarray, float]:
    """The triangle's vertices in framebuffer pixels (Vulkan's viewport transform of the
    camera's clip coordinates), and its depth (z_ndc, the same at every vertex)."""
    clip = np.c_[TRIANGLE, np.ones(3)] @ CAMERA.view_projection(W / H).T
    ndc = clip[:, :3] / clip[:, 3:]
    xy = np.c_[(ndc[:, 0] + 1) / 2 * W, (ndc[:, 1] + 1) / 2 * H]
    assert np.ptp(ndc[:, 2]) < 1e-12
    return xy, float(ndc[0, 2])


def sample_coverage(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(covered samples per pixel, pixels with a sample within EDGE_BAND of an edge)."""
    xy, _ = projected_triangle()
    ys, xs = np.mgrid[0:H, 0:W].astype(np.float64)
    covered = np.zeros((H, W), np.int64)
    unsure = np.zeros((H, W), bool)
    e1, e2 = xy[1] - xy[0], xy[2] - xy[0]
    area = e1[0] * e2[1] - e1[1] * e2[0]
    for sx, sy in STANDARD_LOCATIONS[n]:
        px, py = xs + sx, ys + sy
        inside = np.ones((H, W), bool)
        for i in range(3):
            a, b = xy[i], xy[(i + 1) % 3]
            edge = (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])
            inside &= np.sign(edge) == np.sign(area)
            unsure |= np.abs(edge) / np.linalg.norm(b - a) < EDGE_BAND
        covered += inside
    return covered, unsure


def test_edge_pixels_resolve_to_their_sample_coverage_in_linear_space(
    renderer, msaa_renderers
) -> None:
    """Each pixel's radiance is the mean of its samples, 1 - k/N for k samples on the
    triangle, exactly; its display colour encodes that mean (k = N/2 shows sRGB(0.5) =
    188, not the mean of the bytes, 128); its depth is the nearest sample's."""
    assert bool(renderer(W, H).device.limits.standardSampleLocations)
    _, plane_depth = projected_triangle()
    for n in offered_counts(renderer):
        frame = msaa_renderers(n).render(black_triangle_on_white(), CAMERA)
        covered, unsure = sample_coverage(n)
        judged = ~unsure
        expected = 1.0 - covered / n
        partial = judged & (covered > 0) & (covered < n)
        assert partial.sum() >= 60, f"{n} samples: only {partial.sum()} partly covered pixels"
        assert (judged & (covered == n)).sum() > 500
        for c in range(3):
            np.testing.assert_allclose(frame.linear[..., c][judged], expected[judged], atol=1e-6)
        shown = encode_srgb8(expected)
        diff = np.abs(frame.color[..., 0].astype(int) - shown.astype(int))
        assert diff[judged].max() <= 1
        half = judged & (covered * 2 == n)
        assert half.any() and np.all(np.abs(frame.color[..., 0][half].astype(int) - 188) <= 1)
        depth = np.where(covered > 0, plane_depth, 1.0)
        np.testing.assert_allclose(frame.depth[judged], depth[judged], atol=1e-6)


def silhouette(depth: np.ndarray) -> np.ndarray:
    """Pixels whose 3×3 neighbourhood spans a depth step (a silhouette or the sky's edge)."""
    pad = np.pad(depth, 1, mode="edge")
    stack = np.stack([pad[dy : dy + H, dx : dx + W] for dy in range(3) for dx in range(3)])
    return (stack.max(0) - stack.min(0)) > 2e-3


def neighbourhood_range(color: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per pixel and channel, the least and greatest value of its 3×3 neighbourhood."""
    pad = np.pad(color, ((1, 1), (1, 1), (0, 0)), mode="edge")
    stack = np.stack([pad[dy : dy + H, dx : dx + W] for dy in range(3) for dx in range(3)])
    return stack.min(0), stack.max(0)


def test_away_from_silhouettes_msaa_matches_one_sample(renderer, msaa_renderers) -> None:
    """The default scene (texture maps, shadows, the sky behind). The fragment shader runs
    once per pixel at its centre, so a pixel inside one triangle equals the one-sample
    frame, and one across two triangles of a mesh mixes both triangles' values at the
    centre (a few LSB apart in a sharp highlight). Off silhouettes: >= 97 % of pixels
    within 1 LSB (measured 98.8 %, mean 0.19 LSB on lavapipe), none outside its 3×3
    neighbourhood's range in the one-sample frame by more than 3 LSB (measured 2), the sky
    exactly equal. At silhouettes the frames differ, by design."""
    scene, camera = default_scene()
    one = renderer(W, H).render(scene, camera)
    edges = silhouette(one.depth)
    assert 0.02 < edges.mean() < 0.5
    ref = one.color[..., :3].astype(int)
    lo, hi = neighbourhood_range(ref)
    sky = (one.depth == 1.0) & ~edges
    assert sky.sum() > 100
    for n in offered_counts(renderer):
        many = msaa_renderers(n).render(scene, camera)
        got = many.color[..., :3].astype(int)
        diff = np.abs(got - ref).max(-1)
        assert (diff[~edges] <= 1).mean() >= 0.97
        assert diff[~edges].mean() < 0.3
        outside = np.maximum(lo - got, got - hi).max(-1)
        assert outside[~edges].max() <= 3, f"{n} samples: {outside[~edges].max()} LSB"
        np.testing.assert_array_equal(got[sky], ref[sky])
        np.testing.assert_array_equal(many.depth[sky], 1.0)
        assert (diff[edges] >= 8).sum() >= 20  # the anti-aliasing happened


def test_transparency_blends_per_sample_and_resolves_once(renderer, msaa_renderers) -> None:
    """50 % red over an opaque green floor, seen from above: the blend happens in each
    sample and the resolve encodes once, so the centre is the linear mix (0.5, 0.5, 0),
    shown as 188, with no separate encode pass."""
    top = Camera(eye=(0.0, 4.0, 0.0), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), fov_y_deg=40.0)
    scene = Scene(ambient=(1.0, 1.0, 1.0), background=(0.0, 0.0, 0.0))
    scene.add(plane(2.0), Material(albedo=(0.0, 1.0, 0.0), model="lambert"))
    scene.add(
        plane(1.0),
        Material(albedo=(1.0, 0.0, 0.0), model="lambert", opacity=0.5),
        translate((0.0, 0.5, 0.0)),
    )
    for n in offered_counts(renderer):
        prepared = msaa_renderers(n).prepare(scene, top)
        try:
            prepared.run()
            frame = prepared.frame()
            names = [p.name for p in prepared.graph.passes]
        finally:
            prepared.close()
        assert "msaa_resolve" in names and "display_encode" not in names
        centre = frame.linear[H // 2, W // 2][:3]
        np.testing.assert_allclose(centre, (0.5, 0.5, 0.0), atol=1e-6)
        np.testing.assert_array_equal(frame.color[H // 2, W // 2][:3], (188, 188, 0))


def test_bad_sample_counts_and_techniques_are_refused(renderer, msaa_renderers) -> None:
    with pytest.raises(ValueError, match=r"msaa must be one of 1, 2, 4, 8, 16.*got 3"):
        Renderer(8, 8, msaa=3)
    with pytest.raises(ValueError, match="got True"):
        Renderer(8, 8, msaa=True)
    offered = device_sample_counts(renderer(W, H).device)
    missing = [n for n in SAMPLE_COUNTS if n not in offered]
    if missing:
        with pytest.raises(FormatError, match=rf"msaa={missing[0]}: .* offers {offered[0]}"):
            Renderer(8, 8, msaa=missing[0])
    n = offered_counts(renderer)[0]
    scene, camera = default_scene(textures=False)
    with pytest.raises(ValueError, match=rf"msaa={n} anti-aliases the forward technique only"):
        msaa_renderers(n).prepare(scene, camera, technique="deferred")
    with pytest.raises(ValueError, match="occlusion_culling draws a single-sample forward"):
        msaa_renderers(n).prepare(scene, camera, occlusion_culling=True)


def test_memory_estimate_counts_the_multisampled_images() -> None:
    """N samples add N × (16 + 4) bytes a pixel (RGBA32F radiance, D32F depth) to forward,
    and nothing to deferred, which is not multisampled."""
    from vkrender import limits
    from vkrender.gpu.formats import format_info

    out = format_info("rgba8")
    one = limits.attachment_bytes(640, 480, out, "forward")
    assert limits.attachment_bytes(640, 480, out, "forward", 4) - one == 640 * 480 * 4 * 20
    deferred = limits.attachment_bytes(640, 480, out, "deferred")
    assert limits.attachment_bytes(640, 480, out, "deferred", 4) == deferred
