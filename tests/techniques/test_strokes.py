"""Points and lines (vkrender.scene.strokes) land on the pixels a numpy projection of their
vertices through the camera predicts, in forward and deferred shading, depth-tested against
the surfaces, shown by colour alone.

The projection is written here: a look-at view and a vertical field of view, pixel
coordinates x right and y down (pixel (i, j) covers [i, i + 1] × [j, j + 1]). Vulkan
rasterises a point of size s as the square of side s centred on its projection, lighting
the pixels whose centres it contains; for odd s that is the s × s block around
floor(x), floor(y), exact away from pixel edges (points within 0.05 px of one are left
out). A one-pixel line lights pixels whose centres lie within half a pixel of the
projected segment along its minor axis (Bresenham-like or strict, as the device
chooses): each lit pixel's centre within 0.75 px of the segment (half a pixel across it,
half the diagonal beyond an end), and between one pixel per step along the major axis and
the segment's length in pixels (a strict line's area), ±2 for the ends.
"""

from __future__ import annotations

import numpy as np
import pytest

from vkrender import Camera, Material, Scene
from vkrender.errors import OptionError
from vkrender.io import gltf_assets as assets
from vkrender.io.gltf import load
from vkrender.scene.geometry import plane
from vkrender.scene.strokes import LineSet, PointSet
from vkrender.scene.transforms import translate

W, H = 96, 72
CAMERA = Camera(eye=(0.4, 5.0, 5.5), target=(0.0, 0.3, 0.0), fov_y_deg=45.0)


def project(camera: Camera, points: np.ndarray, w: int = W, h: int = H) -> np.ndarray:
    """(N, 2) pixel coordinates of world ``points`` (x right, y down)."""
    eye, target = np.asarray(camera.eye, float), np.asarray(camera.target, float)
    up = np.asarray(camera.up, float)
    f = (target - eye) / np.linalg.norm(target - eye)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = np.asarray(points, float) - eye
    x, y, z = d @ r, d @ u, d @ f
    t = np.tan(np.radians(camera.fov_y_deg) / 2)
    ndc_x, ndc_y = x / (z * t * w / h), -y / (z * t)
    return np.stack([(ndc_x + 1) / 2 * w, (ndc_y + 1) / 2 * h], axis=1)


def floor_scene() -> Scene:
    """A black floor at y = 0 (no lights, no ambient) under a black background."""
    scene = Scene(ambient=(0.0, 0.0, 0.0))
    scene.add(plane(12.0), Material(albedo=(0.0, 0.0, 0.0), model="lambert"))
    return scene


def point_colors(n: int) -> np.ndarray:
    """n distinct RGB colours in [0, 1], none black."""
    k = np.arange(n)
    return np.stack([0.25 + 0.25 * (k % 4), 0.25 + 0.25 * (k // 4 % 4), 0.1 + 0.05 * k], 1)


def lit(frame, color) -> np.ndarray:
    """Where the frame's linear radiance is ``color`` (to float32 rounding)."""
    return np.all(np.abs(frame.linear[..., :3] - np.asarray(color)) < 1e-5, axis=-1)


def scattered_points(rng, n: int, spacing: float) -> np.ndarray:
    """n points above the floor whose projections lie ``spacing`` pixels apart, inside
    the image, and 0.05 px or more from a pixel edge."""
    chosen: list[np.ndarray] = []
    while len(chosen) < n:
        p = rng.uniform((-2.5, 0.2, -2.0), (2.5, 1.5, 2.0))
        xy = project(CAMERA, p[None])[0]
        frac = xy - np.floor(xy)
        if not (4 <= xy[0] < W - 4 and 4 <= xy[1] < H - 4) or np.min([frac, 1 - frac]) < 0.05:
            continue
        if all(np.max(np.abs(project(CAMERA, q[None])[0] - xy)) >= spacing for q in chosen):
            chosen.append(p)
    return np.array(chosen)


@pytest.mark.parametrize("technique", ["forward", "deferred"])
@pytest.mark.parametrize("size", [1, 3])
def test_points_light_the_pixels_the_projection_predicts(renderer, technique, size):
    rng = np.random.default_rng(size)
    points = scattered_points(rng, 16, spacing=size + 2)
    colors = point_colors(len(points))
    scene = floor_scene()
    # Each point's colour is color × its vertex colour; the set sits under a translation.
    offset = np.array([0.1, 0.0, -0.2])
    scene.points.append(
        PointSet(points - offset, colors, (1.0, 1.0, 1.0), size, translate(offset), "dots")
    )
    # A point under the floor: hidden by the depth test.
    scene.points.append(PointSet([[0.3, -0.4, 0.2]], color=(0.9, 0.1, 0.9), point_size=size))
    frame = renderer(W, H).render(scene, CAMERA, technique=technique)
    half = size // 2
    for p, c in zip(points, colors, strict=True):
        i, j = np.floor(project(CAMERA, p[None])[0]).astype(int)
        want = np.zeros((H, W), bool)
        want[j - half : j + half + 1, i - half : i + half + 1] = True
        got = lit(frame, c)
        assert np.array_equal(got, want), (p, np.argwhere(got), (j, i))
    assert not lit(frame, (0.9, 0.1, 0.9)).any()
    # The display colour is the encode of the radiance: sRGB of (1, 1, 1) × colour.
    i, j = np.floor(project(CAMERA, points[:1])[0]).astype(int)
    srgb = np.where(
        colors[0] <= 0.0031308, 12.92 * colors[0], 1.055 * colors[0] ** (1 / 2.4) - 0.055
    )
    np.testing.assert_allclose(frame.color[j, i, :3], np.round(255 * srgb), atol=1)


def segment_distance(centres: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(((centres - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(centres - (a + t[:, None] * ab), axis=1)


SEGMENTS = np.array(  # world endpoints, one segment per band of depth, none crossing
    [
        [[-2.0, 0.3, 1.6], [2.1, 0.5, 1.2]],  # x-major
        [[-1.8, 0.2, 0.4], [-0.9, 1.4, -1.8]],  # y-major
        [[0.2, 0.6, 0.5], [2.0, 0.2, -1.5]],  # diagonal-ish
        [[-0.6, 0.1, -0.8], [0.1, 0.9, -2.4]],
    ]
)


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_lines_lie_along_the_projected_segments(renderer, technique):
    scene = floor_scene()
    colors = point_colors(len(SEGMENTS) + 2)
    for k, seg in enumerate(SEGMENTS):
        scene.lines.append(LineSet(seg, color=tuple(colors[k]), name=f"segment {k}"))
    # A strip and a loop expanded on the host, under the floor: hidden.
    below = [[-1.0, -0.3, 0.0], [0.0, -0.3, 0.5], [1.0, -0.3, 0.0]]
    scene.lines.append(LineSet.strip(below, color=tuple(colors[-2])))
    scene.lines.append(LineSet.strip(below, color=tuple(colors[-1]), closed=True))
    frame = renderer(W, H).render(scene, CAMERA, technique=technique)
    for k, seg in enumerate(SEGMENTS):
        a, b = project(CAMERA, seg)
        rows, cols = np.nonzero(lit(frame, colors[k]))
        centres = np.stack([cols + 0.5, rows + 0.5], axis=1)
        assert len(centres) > 0, k
        assert segment_distance(centres, a, b).max() <= 0.75, k
        # Bresenham-like: one pixel per major-axis step; strict (a parallelogram one pixel
        # wide): its area, the segment's length.
        steps, length = np.max(np.abs(b - a)), np.linalg.norm(b - a)
        assert steps - 2 <= len(centres) <= length + 2, (k, len(centres), steps, length)
    assert not lit(frame, colors[-2]).any() and not lit(frame, colors[-1]).any()


def test_gltf_points_and_lines_asset_where_numpy_puts_it(tmp_path, renderer):
    """The asset's points (translated by their node) land on the pixels the projection
    through the file's camera predicts, each in base colour × COLOR_0; its lines, strip
    and loop (expanded by the loader) lie along their projected segments."""
    loaded = load(assets.points_and_lines(tmp_path / "strokes.glb"))
    camera = loaded.camera()
    frame = renderer(W, H).render(loaded.scene, camera)
    offset = np.asarray(assets.STROKES_TRANSLATION)
    xy = project(camera, assets.STROKE_POINTS + offset)
    for (x, y), c in zip(xy, assets.STROKE_POINT_COLORS, strict=True):
        frac = np.array([x, y]) % 1.0
        if np.min([frac, 1 - frac]) < 0.05:
            continue
        got = np.argwhere(lit(frame, c.astype(np.float64)))
        assert got.tolist() == [[int(y), int(x)]], (x, y, got)
    for lines in loaded.scene.lines:
        rows, cols = np.nonzero(lit(frame, lines.color))
        centres = np.stack([cols + 0.5, rows + 0.5], axis=1)
        ends = project(camera, lines.world_positions()).reshape(-1, 2, 2)
        near = np.min([segment_distance(centres, a, b) for a, b in ends], axis=0)
        assert len(centres) >= sum(np.max(np.abs(b - a)) - 2 for a, b in ends)
        assert near.max() <= 0.75, lines.name


def test_point_size_outside_the_device_range_is_refused(renderer):
    scene = floor_scene()
    scene.points.append(PointSet([[0.0, 0.5, 0.0]], point_size=4000.0, name="huge"))
    with pytest.raises(OptionError, match=r"'huge'.*point_size 4000 .*pointSizeRange"):
        renderer(W, H).render(scene, CAMERA)


def test_multisampled_points_keep_their_radiance():
    """With MSAA 4 a one-pixel point covers exactly four sample positions (a unit square
    holds one of each of the pattern's four, wherever it lies), so the resolved radiance
    around it sums to its colour, whatever pixels it straddles."""
    from vkrender.renderer import Renderer

    points = scattered_points(np.random.default_rng(7), 8, spacing=4)
    colors = point_colors(len(points))
    scene = floor_scene()
    scene.points.append(PointSet(points, colors))
    with Renderer(W, H, msaa=4, validation=True) as r:
        frame = r.render(scene, CAMERA)
    for p, c in zip(points, colors, strict=True):
        i, j = np.floor(project(CAMERA, p[None])[0]).astype(int)
        around = frame.linear[j - 1 : j + 2, i - 1 : i + 2, :3].reshape(-1, 3)
        np.testing.assert_allclose(around.sum(axis=0), c, atol=1e-5)


@pytest.mark.parametrize("technique", ["forward", "deferred"])
def test_points_over_a_frame_with_transparency(renderer, technique):
    """A transparent surface elsewhere in the frame sends it through the display encode of
    the blended radiance (forward after the strokes, deferred before them): the points
    still show, in the display colour too."""
    points = scattered_points(np.random.default_rng(11), 6, spacing=3)
    colors = point_colors(len(points))
    scene = floor_scene()
    glass = Material(albedo=(0.5, 0.5, 0.5), opacity=0.5, model="lambert")
    scene.add(plane(0.5), glass, translate((0.0, 0.05, 3.5)))
    scene.points.append(PointSet(points, colors))
    frame = renderer(W, H).render(scene, CAMERA, technique=technique)
    for p, c in zip(points, colors, strict=True):
        i, j = np.floor(project(CAMERA, p[None])[0]).astype(int)
        assert np.argwhere(lit(frame, c)).tolist() == [[j, i]]
        srgb = np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)
        np.testing.assert_allclose(frame.color[j, i, :3], np.round(255 * srgb), atol=1)
