"""Screen-space ambient occlusion (GTAO, SSAO) against ray-cast AO on the host.

The reference (tests/reference/ambient_occlusion.py) casts cosine-distributed rays from
each pixel's surface point, found by its own primary ray cast, against the scenes'
primitives (analytic spheres, the planes' triangles); the GPU's ``frame.ao`` is compared
with it on the pixels both see the same surface at (edges excluded).
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from reference import ambient_occlusion as ref_ao
from vkrender import AO, Camera, Environment, Material, PointLight, Renderer, Scene, uv_sphere
from vkrender.errors import InputTypeError, OptionError
from vkrender.scene import plane
from vkrender.scene.transforms import rotate_x, rotate_z, translate
from vkrender.scene.workloads import spheres_1080p

W, H = 160, 90
RADIUS = 0.5
RAYS = 128  # a pixel: the estimate's standard error is at most 0.5/√128 ≈ 0.044
# Acceptance (issue 29): GTAO within these of the reference on every test scene.
MAX_MAE, MIN_CORRELATION = 0.05, 0.9


def sphere_on_plane() -> tuple[Scene, Camera, list, np.ndarray]:
    """A unit-diameter sphere resting on a plane: the scene, camera, its spheres and
    triangles for the reference."""
    scene = Scene(ambient=(0.4, 0.4, 0.4))
    scene.add(plane(8.0), Material(albedo=(0.5, 0.5, 0.5)))
    scene.add(uv_sphere(0.5, 64, 32), Material(albedo=(0.7, 0.7, 0.7)), translate((0, 0.5, 0)))
    scene.add_light(PointLight((2.0, 4.0, 3.0), intensity=6.0))
    camera = Camera(eye=(0.0, 1.6, 2.8), target=(0.0, 0.35, 0.0), fov_y_deg=45.0)
    return scene, camera, [((0.0, 0.5, 0.0), 0.5)], ref_ao.scene_triangles(scene, skip=[1])


def box_room() -> tuple[Scene, Camera, list, np.ndarray]:
    """The inside of a 4 m cube (floor, ceiling, four walls facing in), seen toward one of
    its lower corners, with a cube on the floor near it."""
    scene = Scene(ambient=(0.4, 0.4, 0.4))
    grey = Material(albedo=(0.6, 0.6, 0.6))
    h = math.pi / 2
    for transform in (
        np.eye(4),  # floor, facing +y
        translate((0, 4, 0)) @ rotate_x(math.pi),  # ceiling
        translate((0, 2, -2)) @ rotate_x(h),  # back wall, facing +z
        translate((0, 2, 2)) @ rotate_x(-h),  # front wall
        translate((-2, 2, 0)) @ rotate_z(-h),  # left wall, facing +x
        translate((2, 2, 0)) @ rotate_z(h),  # right wall
    ):
        scene.add(plane(4.0), grey, transform)
    scene.add_light(PointLight((0.5, 3.0, 0.5), intensity=4.0))
    camera = Camera(eye=(1.0, 2.4, 1.2), target=(-2.0, 0.8, -2.0), fov_y_deg=60.0)
    return scene, camera, [], ref_ao.scene_triangles(scene)


def spheres_scene() -> tuple[Scene, Camera, list, np.ndarray]:
    """spheres-1080p (SPEC §9): its 64 spheres analytic for the reference."""
    scene, camera = spheres_1080p()
    spheres = [(tuple(inst.transform[:3, 3]), 0.5) for inst in scene.instances[:64]]
    return scene, camera, spheres, ref_ao.scene_triangles(scene, skip=range(64))


_RENDERERS: dict[tuple, Renderer] = {}


@pytest.fixture(scope="module", autouse=True)
def _close_renderers() -> Iterator[None]:
    yield
    for r in _RENDERERS.values():
        r.close()
    _RENDERERS.clear()


def renderer(options: AO | None, size: tuple[int, int] = (W, H)) -> Renderer:
    """One Renderer per AO option and size for the module (pipelines compiled once)."""
    key = (options, size)
    if key not in _RENDERERS:
        _RENDERERS[key] = Renderer(*size, ambient_occlusion=options)
    return _RENDERERS[key]


def render_ao(scene: Scene, camera: Camera, options: AO, size: tuple[int, int]) -> np.ndarray:
    frame = renderer(options, size).render(scene, camera, technique="deferred")
    assert frame.ao is not None and frame.ao.dtype == np.float32
    assert frame.ao.shape == (size[1], size[0])
    return frame.ao


def compared_pixels(surface: ref_ao.Surface) -> np.ndarray:
    """Pixels whose 3×3 neighbourhood shows one primitive (no silhouette or crease edge,
    where the rasterised and the ray-cast surface may differ)."""
    prim = np.pad(surface.primitive, 1, mode="edge")
    h, w = surface.primitive.shape
    same = surface.primitive >= 0
    for dy in range(3):
        for dx in range(3):
            same &= prim[dy : dy + h, dx : dx + w] == surface.primitive
    return same


def reference_ao(
    scene_fn: Callable[[], tuple[Scene, Camera, list, np.ndarray]],
    size: tuple[int, int],
    stride: int = 2,
) -> tuple[np.ndarray, np.ndarray]:
    """The reference AO on every ``stride``-th pixel of each axis that `compared_pixels`
    keeps (NaN elsewhere), and that mask."""
    _, camera, spheres, tris = scene_fn()
    surface = ref_ao.primary_surface(camera, *size, spheres, tris)
    mask = compared_pixels(surface)
    keep = np.zeros_like(mask)
    keep[::stride, ::stride] = True
    mask &= keep
    ao = np.full(mask.shape, np.nan)
    ao[mask] = ref_ao.ambient_occlusion(
        surface.position[mask], surface.normal[mask], spheres, tris, RADIUS, RAYS
    )
    return ao, mask


def metrics(gpu: np.ndarray, ref: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
    a, b = gpu[mask].astype(np.float64), ref[mask]
    return float(np.mean(np.abs(a - b))), float(np.corrcoef(a, b)[0, 1])


SCENES = {
    "sphere_on_plane": (sphere_on_plane, (W, H)),
    "box_room": (box_room, (W, H)),
    "spheres_1080p": (spheres_scene, (320, 180)),
}


@pytest.mark.parametrize("name", SCENES)
def test_gtao_and_ssao_match_ray_cast_reference(name: str) -> None:
    """Acceptance, at AO()'s defaults but the radius (here full resolution): GTAO within MAE
    0.05 and correlation 0.9 of the ray-cast AO; SSAO, the cruder estimate, within MAE 0.05
    and correlation 0.85 (measured 0.88-0.91)."""
    scene_fn, size = SCENES[name]
    ref, mask = reference_ao(scene_fn, size)
    scene, camera, _, _ = scene_fn()
    assert mask.sum() > 1000
    assert np.nanstd(ref) > 0.05  # the scene has occlusion to find
    for method, min_corr in (("gtao", MIN_CORRELATION), ("ssao", 0.85)):
        ao = render_ao(scene, camera, AO(method, radius=RADIUS), size)
        mae, corr = metrics(ao, ref, mask)
        print(f"{name} {method}: MAE {mae:.4f}, correlation {corr:.4f}")
        assert mae <= MAX_MAE, (method, mae)
        assert corr >= min_corr, (method, corr)


def test_downsampled_ao_matches_ray_cast_reference() -> None:
    """At 1/4 of the frame's width and height (what AO() picks at 1080p, here at 720p: an AO
    image of 320×180, coarser than 1080p's 480×270) and upsampled depth-aware, GTAO still
    meets the acceptance bounds on spheres-1080p (measured MAE 0.019, correlation 0.930);
    SSAO MAE 0.05 and correlation 0.85 (measured 0.030, 0.903)."""
    size = (1280, 720)
    ref, mask = reference_ao(spheres_scene, size, stride=8)
    scene, camera, _, _ = spheres_scene()
    assert mask.sum() > 1000
    for method, min_corr in (("gtao", MIN_CORRELATION), ("ssao", 0.85)):
        options = AO(method, radius=RADIUS, downsample=4)
        ao = render_ao(scene, camera, options, size)
        mae, corr = metrics(ao, ref, mask)
        print(
            f"spheres_1080p at 1280x720, 1/4 resolution, {method}: MAE {mae:.4f}, corr {corr:.4f}"
        )
        assert mae <= MAX_MAE, (method, mae)
        assert corr >= min_corr, (method, corr)


def test_default_resolution_divisor() -> None:
    """AO() runs at full resolution up to 539 rows (every accuracy test above at its
    default), at half up to 1079, at a quarter from 1080p; an explicit one is kept."""
    assert [AO().divisor(h) for h in (90, 180, 539, 540, 720, 1079, 1080, 2160)] == [
        1,
        1,
        1,
        2,
        2,
        2,
        4,
        4,
    ]
    assert AO(downsample=2).divisor(90) == 2


@pytest.mark.parametrize("method", ["gtao", "ssao"])
def test_open_plane_under_empty_sky_is_unoccluded(method: str) -> None:
    """No false self-occlusion: a plane alone, seen at grazing and steep angles, has AO 1
    within 0.02 everywhere; the sky's pixels hold exactly 1."""
    scene = Scene(ambient=(0.3, 0.3, 0.3))
    scene.add(plane(60.0), Material(albedo=(0.5, 0.5, 0.5)))
    camera = Camera(eye=(0.0, 1.2, 3.0), target=(0.0, 0.4, 0.0), fov_y_deg=50.0)
    frame = renderer(AO(method, radius=1.0, samples=32)).render(scene, camera, technique="deferred")
    assert frame.ao is not None and frame.depth is not None
    surface = frame.depth < 1.0
    assert 0.3 < surface.mean() < 0.9  # both plane and sky in view
    assert np.max(np.abs(frame.ao[surface] - 1.0)) <= 0.02
    assert np.all(frame.ao[~surface] == 1.0)


def lit_room() -> Scene:
    """The sphere on its plane under a ranged point light (the tiled compute lighting) and
    a light without range (the full-screen pass with culling='none')."""
    scene, _, _, _ = sphere_on_plane()
    scene.add_light(PointLight((-1.5, 2.0, 1.0), intensity=3.0, range=6.0))
    return scene


@pytest.mark.parametrize("culling", ["tiled", "none"])
def test_ao_never_touches_direct_light(culling: str) -> None:
    """With ambient 0 (and no environment) only direct light reaches the image: frames
    with and without AO are identical, bit for bit, in both lighting passes."""
    scene = dataclasses.replace(lit_room(), ambient=(0.0, 0.0, 0.0))
    _, camera, _, _ = sphere_on_plane()
    frames = []
    for options in (None, AO("gtao", radius=RADIUS, samples=16)):
        frames.append(
            renderer(options).render(scene, camera, technique="deferred", culling=culling)
        )
    assert frames[1].ao is not None and frames[1].ao.min() < 0.7  # AO was there
    np.testing.assert_array_equal(frames[0].linear, frames[1].linear)
    np.testing.assert_array_equal(frames[0].color, frames[1].color)


@pytest.mark.parametrize(("multi_bounce", "downsample"), [(False, None), (True, None), (True, 4)])
def test_ambient_term_scaled_by_ao(multi_bounce: bool, downsample: int | None) -> None:
    """Without lights the radiance is the ambient term k_d L_a, scaled by frame.ao, or by
    GTAO's multi-bounce fit of it with the albedo (Jimenez et al. 2016, eq. 10); at a
    lower AO resolution too, where the lighting upsamples the AO as frame.ao's pass does."""
    scene, camera, _, _ = sphere_on_plane()
    scene = dataclasses.replace(scene, lights=[])
    plain = renderer(None).render(scene, camera, technique="deferred")
    options = AO("gtao", radius=RADIUS, multi_bounce=multi_bounce, downsample=downsample)
    occluded = renderer(options).render(scene, camera, technique="deferred")
    assert occluded.ao is not None and plain.linear is not None
    assert occluded.linear is not None and occluded.depth is not None
    surface = occluded.depth < 1.0
    ao = occluded.ao[surface].astype(np.float64)[:, None]
    albedo = occluded.gbuffer["albedo"][surface][:, :3].astype(np.float64)
    if multi_bounce:
        a, b, c = 2.0404 * albedo - 0.3324, -4.7951 * albedo + 0.6417, 2.7552 * albedo + 0.6903
        factor = np.maximum(ao, ((a * ao + b) * ao + c) * ao)
    else:
        factor = np.repeat(ao, 3, axis=1)
    expected = plain.linear[surface][:, :3] * factor
    np.testing.assert_allclose(occluded.linear[surface][:, :3], expected, rtol=1e-5, atol=1e-6)
    assert np.mean(factor < 0.9) > 0.02  # some of it occluded


def test_ao_scales_the_environments_diffuse_light_only() -> None:
    """Under a constant environment L_env (no lights, ambient 0) a surface reflects
    k_d L_env diffusely (E/π = L_env) plus a specular part; AO removes (1 − ao) of the
    diffuse part alone: L_ao = L − k_d L_env (1 − ao)."""
    env = 0.2
    scene, camera, _, _ = sphere_on_plane()
    scene = dataclasses.replace(
        scene, lights=[], ambient=(0.0, 0.0, 0.0), environment=Environment.constant(env)
    )
    plain = renderer(None).render(scene, camera, technique="deferred")
    options = AO("gtao", radius=RADIUS, samples=16, multi_bounce=False)
    occluded = renderer(options).render(scene, camera, technique="deferred")
    assert occluded.ao is not None and occluded.depth is not None
    assert plain.linear is not None and occluded.linear is not None
    surface = occluded.depth < 1.0
    ao = occluded.ao[surface].astype(np.float64)[:, None]
    kd = occluded.gbuffer["albedo"][surface][:, :3].astype(np.float64)
    expected = plain.linear[surface][:, :3] - kd * env * (1.0 - ao)
    np.testing.assert_allclose(occluded.linear[surface][:, :3], expected, atol=2e-3)
    specular = plain.linear[surface][:, :3] - kd * env
    assert specular.max() > 0.005  # the glossy part that AO leaves
    assert np.mean(ao < 0.8) > 0.02


def test_frame_ao_readback() -> None:
    """frame.ao: float32 H×W in [0, 1] with a full readback, absent with readback='color'
    and without AO."""
    scene, camera, _, _ = sphere_on_plane()
    r = renderer(AO("ssao", radius=RADIUS, samples=16))
    full = r.render(scene, camera, technique="deferred")
    with r.prepare(scene, camera, technique="deferred", readback="color") as p:
        p.run()
        assert p.frame().ao is None
    assert full.ao is not None and full.ao.dtype == np.float32 and full.ao.shape == (H, W)
    assert 0.0 <= full.ao.min() < 0.8 and full.ao.max() == 1.0
    assert "ao" in full.gpu_ms
    assert renderer(None).render(scene, camera, technique="deferred").ao is None


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"radius": 0.0}, OptionError, "radius must be a finite number > 0"),
        ({"radius": -1.0}, OptionError, "radius"),
        ({"radius": float("nan")}, OptionError, "radius"),
        ({"intensity": 0.0}, OptionError, "intensity"),
        ({"samples": 2}, OptionError, "outside the range the shaders support (4..64)"),
        ({"samples": 65}, OptionError, "(4..64)"),
        ({"samples": 19}, OptionError, "GTAO takes a multiple of 2"),
        ({"samples": 16.0}, InputTypeError, "samples must be an integer"),
        ({"method": "hbao"}, OptionError, "method 'hbao' is unknown"),
        ({"radius": "big"}, InputTypeError, "radius must be a number"),
        ({"downsample": 3}, OptionError, "downsample=3 is not one the passes support"),
        ({"downsample": True}, OptionError, "choose one of 1, 2, 4"),
    ],
)
def test_bad_options_fail_when_made(kwargs: dict, error: type, message: str) -> None:
    with pytest.raises(error, match=re.escape(message)):
        AO(**kwargs)


def test_ao_without_normals_fails_before_gpu_work() -> None:
    """Forward writes no normal target: prepare refuses AO before uploading anything; a
    Renderer refuses an AO option of the wrong type before making its device."""
    with pytest.raises(InputTypeError, match="ambient_occlusion must be a vkrender.AO"):
        Renderer(W, H, ambient_occlusion="gtao")  # type: ignore[arg-type]
    scene, camera, _, _ = sphere_on_plane()
    r = renderer(AO("gtao", radius=RADIUS, samples=16))
    before = dict(r._prepared)  # what an earlier render() kept
    with pytest.raises(OptionError, match=re.escape("AO needs normals: use technique='deferred'")):
        r.prepare(scene, camera, technique="forward")
    assert r._prepared == before  # nothing was made
    assert r.render(scene, camera, technique="deferred").ao is not None


def test_cli_render_with_ao(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`vkrender render --ao gtao --technique deferred` darkens only what the ambient and
    sky light reach (never brightens a pixel); --ao with forward is one clear error."""
    from vkrender.app.cli import main

    scene = tmp_path / "ball.toml"
    scene.write_text(
        "ambient = [0.3, 0.3, 0.3]\n"
        "[camera]\neye = [0.0, 1.6, 2.8]\ntarget = [0.0, 0.35, 0.0]\n"
        "[materials.grey]\nalbedo = [0.6, 0.6, 0.6]\n"
        '[[objects]]\nshape = "plane"\nsize = 8.0\nmaterial = "grey"\n'
        '[[objects]]\nshape = "sphere"\nmaterial = "grey"\ntranslate = [0.0, 0.5, 0.0]\n'
        "scale = 0.5\n"
        '[[lights]]\ntype = "point"\nposition = [2.0, 4.0, 3.0]\nintensity = 6.0\n'
    )
    size = [str(scene), "--width", "160", "--height", "90", "--technique", "deferred"]
    plain, occluded = tmp_path / "plain.png", tmp_path / "ao.png"
    assert main(["render", "--out", str(plain), *size]) == 0
    assert main(["render", "--out", str(occluded), *size, "--ao", "gtao"]) == 0
    a = np.asarray(Image.open(plain), dtype=np.int16)[..., :3]
    b = np.asarray(Image.open(occluded), dtype=np.int16)[..., :3]
    assert np.all(b <= a + 1)  # ±1 LSB of the sRGB encode
    assert np.mean(b < a - 2) > 0.01
    capsys.readouterr()
    bad = ["render", str(scene), "--out", str(tmp_path / "x.png"), "--ao", "ssao"]
    assert main(bad) != 0
    assert "AO needs normals: use technique='deferred'" in capsys.readouterr().err
