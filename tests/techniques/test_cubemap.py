"""Layered rendering: a cube map's six faces in one pass, three ways, and in six passes.

The face convention is checked three ways: in numpy (face selection ∘ face directions, the
face cameras' projection), against a numpy ray cast of every face pixel through the
Vulkan specification's face-selection table, and by asking the GPU's own cube sampler
which object a direction sees.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tests.reference.color import linear_to_srgb
from vkrender import Material, PointLight, Scene, default_scene, uv_sphere
from vkrender.errors import FormatError, LimitError
from vkrender.gpu._vk import vk
from vkrender.gpu.graph import Use, layout_of, run_once
from vkrender.gpu.memory import Buffer
from vkrender.gpu.passes import ComputePass, LeavePass
from vkrender.gpu.pipelines import ComputePipeline, DescriptorSet
from vkrender.gpu.samplers import Sampler
from vkrender.io.images import CROSS_CELLS, cube_cross
from vkrender.scene import cubemap
from vkrender.scene.transforms import translate
from vkrender.techniques.cubemap import METHODS, CubemapPass, _render_probe, probe_method

KERNELS = Path(__file__).resolve().parents[1] / "glsl"
SIZE = 64
DISTANCE, RADIUS, SEGMENTS, STACKS = 3.0, 0.6, 48, 24
# The tessellated sphere is inscribed in the true one: its silhouette lies inside by up to
# the sagitta of a stack, R (1 - cos(π / STACKS)); rays that close to a true silhouette may
# see either side.
SILHOUETTE = 2.0 * RADIUS * (1.0 - np.cos(np.pi / STACKS))
AXES = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
CORNERS = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
# 14 distinct albedos: an object on each axis and toward each corner of the cube.
PALETTE = [
    (1.0, 0.0, 0.0), (0.0, 1.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 1.0), (0.0, 0.0, 1.0),
    (1.0, 1.0, 0.0), (0.5, 0.0, 0.0), (0.0, 0.5, 0.0), (0.0, 0.0, 0.5), (0.5, 0.5, 0.0),
    (0.5, 0.0, 0.5), (0.0, 0.5, 0.5), (1.0, 0.5, 0.0), (0.25, 0.25, 0.25),
]  # fmt: skip


def _marker_scene() -> tuple[Scene, np.ndarray]:
    """Unlit spheres (ambient 1, no light energy) on ±X, ±Y, ±Z and toward the 8 corners,
    each in its own colour, so a pixel's colour says which object it sees; the centres."""
    scene = Scene(ambient=(1.0, 1.0, 1.0), background=(0.0, 0.0, 0.0))
    centres = []
    for direction, albedo in zip(AXES + CORNERS, PALETTE, strict=True):
        d = np.array(direction, float)
        c = DISTANCE * d / np.linalg.norm(d)
        centres.append(c)
        scene.add(uv_sphere(RADIUS, SEGMENTS, STACKS), Material(albedo=albedo), translate(tuple(c)))
    scene.add_light(PointLight((0.0, 0.0, 0.0), intensity=0.0))
    return scene, np.array(centres)


def _expected_bytes() -> np.ndarray:
    """(15, 3) sRGB bytes of each object's albedo (ambient 1), then of the background."""
    linear = np.array([*PALETTE, (0.0, 0.0, 0.0)])
    return np.round(linear_to_srgb(linear) * 255.0).astype(int)


def _ray_cast(face: int, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each pixel of face ``face`` (SIZE × SIZE), the ray from the origin through the
    pixel centre in the spec's face table's direction: the index of the nearest sphere it
    hits (len(centres) for none), and whether it passes within SILHOUETTE of a sphere's
    outline."""
    d = cubemap.face_directions(face, SIZE)  # unit rays
    b = np.einsum("hwk,nk->hwn", d, centres)  # distance along the ray to each centre's foot
    miss2 = np.sum(centres * centres, axis=1) - b * b  # squared ray-to-centre distance
    disc = RADIUS * RADIUS - miss2
    t = np.where((disc >= 0) & (b > 0), b - np.sqrt(np.maximum(disc, 0.0)), np.inf)
    ids = np.where(np.isfinite(t.min(axis=-1)), np.argmin(t, axis=-1), len(centres))
    edge = ((np.abs(np.sqrt(np.maximum(miss2, 0.0)) - RADIUS) < SILHOUETTE) & (b > 0)).any(-1)
    return ids, edge


def test_face_selection_inverts_the_face_directions_and_cameras() -> None:
    """Numpy only: select_face(face_directions(f)) gives back f and the pixel centres'
    (s, t); each face camera projects those directions to the same (s, t); the face views
    are reflections (the winding flips)."""
    c = (np.arange(8) + 0.5) / 8
    s, t = np.meshgrid(c, c)
    for f in range(6):
        d = cubemap.face_directions(f, 8).reshape(-1, 3)
        face, st = cubemap.select_face(d)
        assert (face == f).all()
        np.testing.assert_allclose(st, np.stack([s.ravel(), t.ravel()], 1), atol=1e-12)
        eye = np.array([1.0, -2.0, 0.5])
        clip = np.c_[d + eye, np.ones(len(d))] @ cubemap.face_view_projections(eye, 0.1, 50)[f].T
        np.testing.assert_allclose((clip[:, :2] / clip[:, 3:] + 1) / 2, st, atol=1e-12)
        assert np.linalg.det(cubemap.face_view(eye, f)[:3, :3]) == pytest.approx(-1.0)
    with pytest.raises(ValueError, match="cube face index must be 0..5"):
        cubemap.face_view((0, 0, 0), 6)


@pytest.mark.parametrize("method", list(METHODS))
def test_every_face_matches_a_ray_cast_through_the_face_table(renderer, method) -> None:
    """Each face of the GPU's cube map shows, pixel for pixel, the object a numpy ray cast
    through the specification's face-selection table finds: ≥ 99.5 % of all pixels, and
    every other one on a silhouette (the tessellated spheres are inscribed in the true
    ones)."""
    scene, centres = _marker_scene()
    r = renderer(32, 32)
    if probe_method(r.device, r.output, method) is not None:
        with pytest.raises(FormatError, match=f"'{method}' renders wrong faces"):
            r.render_cubemap(scene, (0.0, 0.0, 0.0), SIZE, method=method)
        return  # refused here: test_a_method_the_driver_gets_wrong_is_refused measures it
    faces = r.render_cubemap(scene, (0.0, 0.0, 0.0), SIZE, method=method)
    assert faces.shape == (6, SIZE, SIZE, 4)
    colours = _expected_bytes()
    agree = np.zeros((6, SIZE, SIZE), bool)
    for f in range(6):
        ids, edge = _ray_cast(f, centres)
        agree[f] = np.all(np.abs(faces[f, :, :, :3].astype(int) - colours[ids]) <= 1, axis=-1)
        assert edge[~agree[f]].all(), (cubemap.FACES[f], np.argwhere(~agree[f] & ~edge))
        assert (ids < len(centres)).mean() > 0.05  # the face sees objects
    assert agree.mean() >= 0.995, agree.mean()


def test_the_gpu_cube_sampler_sees_the_expected_object(renderer) -> None:
    """texture(samplerCube, r) on the rendered cube map, at the six axis directions and
    the eight corner directions, returns the colour of the object placed there."""
    r = renderer(32, 32)
    scene, centres = _marker_scene()
    device = r.device
    with r.prepare_cubemap(scene, (0.0, 0.0, 0.0), SIZE, method="geometry") as prepared:
        prepared.run()
        cube = prepared.pass_.outputs()[0]
        cube.layout = prepared.graph.final_layouts[id(cube)]
        directions = np.zeros((len(centres), 4), np.float32)
        directions[:, :3] = centres / DISTANCE
        usage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        dirs = Buffer.from_array(device, directions, usage, name="directions")
        samples = Buffer(device, directions.nbytes, usage, name="samples")
        kernel = ComputePipeline(device, KERNELS / "cube_sample.comp")
        sampler = Sampler(device, "nearest")
        ds = DescriptorSet(kernel.layout)
        ds.write_image("cube_map", cube.view, layout_of("sampled", cube), sampler.handle)
        ds.write_buffer("directions", dirs)
        ds.write_buffer("samples", samples)
        sample = ComputePass(
            "sample",
            kernel,
            ds,
            [Use(cube, "sampled"), Use(dirs, "storage_read"), Use(samples, "storage_write")],
        )
        run_once(
            device,
            [sample, LeavePass("to_host", [Use(samples, "host_read")])],
            inputs=[cube, dirs],
        )
        got = np.round(samples.view(np.float32, (len(centres), 4))[:, :3] * 255).astype(int)
        np.testing.assert_array_equal(got, _expected_bytes()[: len(centres)])
        for obj in (ds, sampler, kernel, samples, dirs):
            obj.close()


def _faces(r, method: str, probe: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Colour and linear faces of the default scene, lit, seen from among its spheres;
    ``probe=False`` renders with a refused method anyway (to measure it)."""
    scene, _ = default_scene(textures=False)
    if probe:
        with r.prepare_cubemap(scene, (0.0, 1.0, 3.0), 48, method=method) as prepared:
            prepared.run()
            return prepared.faces(), prepared.linear()
    p = CubemapPass(r.device, 48, r.output, method, probe=False)
    try:
        return _render_probe(p, scene), np.zeros(0)
    finally:
        p.close()


def test_the_methods_the_driver_renders_right_give_identical_faces(renderer) -> None:
    """Every one-pass method the probe accepts gives the six-pass baseline's faces byte for
    byte (the display colour), and the linear radiance within 2e-4 relative (the geometry
    stage's path through llvmpipe rounds the interpolated varyings differently, by up to
    1.3e-4 measured; the display bytes never change); at least two one-pass methods are
    accepted here."""
    r = renderer(32, 32)
    base = _faces(r, "six_passes")
    assert base[0][..., :3].std() > 10  # the faces show a lit scene, not one colour
    accepted = [
        m for m in METHODS if m != "six_passes" and probe_method(r.device, r.output, m) is None
    ]
    assert len(accepted) >= 2, accepted
    for method in accepted:
        color, linear = _faces(r, method)
        assert np.array_equal(color, base[0]), method
        np.testing.assert_allclose(linear, base[1], rtol=2e-4, atol=1e-7, err_msg=method)


def test_a_method_the_driver_gets_wrong_is_refused_with_its_mismatch(renderer, capsys) -> None:
    """A one-pass method whose probe differs from six passes raises FormatError naming
    the device and the measured mismatch; rendered anyway, its faces do differ from the
    baseline's (measured here on a larger view and printed with -s)."""
    r = renderer(32, 32)
    scene, _ = default_scene(textures=False)
    base = _faces(r, "six_passes", probe=False)[0]
    for method in ("geometry", "vertex", "multiview"):
        mismatch = probe_method(r.device, r.output, method)
        if mismatch is None:
            continue  # accepted: the identical-faces test holds it to byte equality
        with pytest.raises(FormatError, match=rf"'{method}' renders wrong faces on .*: \d+ of"):
            r.render_cubemap(scene, (0.0, 1.0, 3.0), 16, method=method)
        wrong = np.any(_faces(r, method, probe=False)[0] != base, axis=-1)
        assert wrong.any(), method
        with capsys.disabled():
            print(
                f"\n{method}: refused on {r.device.info.name}: {mismatch}; "
                f"at 48² {int(wrong.sum())} of {wrong.size} pixels differ"
            )


def test_bad_cube_map_requests_are_refused(renderer) -> None:
    r = renderer(32, 32)
    scene, _ = default_scene(textures=False)
    with pytest.raises(ValueError, match="unknown cube map method 'layers'"):
        r.render_cubemap(scene, (0.0, 1.0, 3.0), 16, method="layers")
    with pytest.raises(ValueError, match="cube map face size must be an integer in 1..8192"):
        r.render_cubemap(scene, (0.0, 1.0, 3.0), 0)
    with pytest.raises(ValueError, match="cube map position must be 3 finite numbers"):
        r.render_cubemap(scene, (0.0, np.nan, 3.0), 16)
    # Six 8192² faces of colour, linear and depth (~9 GiB) exceed lavapipe's 2 GiB heap:
    # refused with the numbers before anything is allocated, like a render size.
    with pytest.raises(LimitError, match=r"cube map of 6 faces of 8192x8192 .* heap holds"):
        r.render_cubemap(scene, (0.0, 1.0, 3.0), 8192)


def test_the_cross_layout_joins_the_edges_that_meet_on_the_cube() -> None:
    """cube_cross puts face i at CROSS_CELLS[i], and across every seam of the cross the
    pixel directions on either side (the spec's face table) are neighbours on the sphere:
    the unfolded cross is continuous."""
    size = 16
    faces = np.random.default_rng(1).integers(0, 256, (6, size, size, 4), dtype=np.uint8)
    sheet = cube_cross(faces, labels=False)
    assert sheet.shape == (3 * size, 4 * size, 4)
    for f, (row, col) in enumerate(CROSS_CELLS):
        cell = sheet[row * size : (row + 1) * size, col * size : (col + 1) * size]
        assert np.array_equal(cell, faces[f])
    where = {cell: f for f, cell in enumerate(CROSS_CELLS)}
    step = 2.5 * np.pi / 2 / size  # a little over the angle between neighbouring pixels
    seams = 0
    for (row, col), f in where.items():
        for (_dr, dc), g in (
            ((0, 1), where.get((row, col + 1))),
            ((1, 0), where.get((row + 1, col))),
        ):
            if g is None:
                continue
            a, b = cubemap.face_directions(f, size), cubemap.face_directions(g, size)
            edge_a, edge_b = (a[:, -1], b[:, 0]) if dc else (a[-1, :], b[0, :])
            angle = np.arccos(np.clip(np.sum(edge_a * edge_b, axis=-1), -1, 1))
            assert angle.max() < step, (cubemap.FACES[f], cubemap.FACES[g], angle.max())
            seams += 1
    assert seams == 5  # −X|+Z|+X|−Z across, +Y over +Z, +Z over −Y
    labelled = cube_cross(faces)
    assert not np.array_equal(labelled, sheet)  # the names are drawn on


def test_the_cli_writes_a_cube_map_cross(tmp_path) -> None:
    out = tmp_path / "cube.png"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "vkrender",
            "render",
            "--cubemap",
            "--cube-size",
            "32",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=Path(__file__).resolve().parents[2],
    )
    assert proc.returncode == 0, proc.stderr
    assert Image.open(out).size == (4 * 32, 3 * 32)
