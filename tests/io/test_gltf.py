"""glTF 2.0 loading (vkrender.io.gltf): what a file says reaches the renderer.

Every reference here is numpy written from the glTF 2.0 specification (node matrices,
quaternions, the camera's pinhole, KHR_lights_punctual's cone) and the asset's own
parameters (vkrender.io.gltf_assets constants), never from the loader's output.
"""

from __future__ import annotations

import base64
import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest

from vkrender import color
from vkrender.errors import SceneFileError
from vkrender.io import gltf_assets as assets
from vkrender.io.gltf import load
from vkrender.scene.lights import DirectionalLight, PointLight, SpotLight

W, H = 160, 160
AMBIENT = 0.03  # the loader's scene ambient (vkrender.io.gltf)


def quat(q):
    """Rotation matrix of glTF quaternion (x, y, z, w), via Rodrigues from axis and angle."""
    x, y, z, w = q
    angle = 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), w)
    axis = np.array([x, y, z]) / max(math.sqrt(x * x + y * y + z * z), 1e-300)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    r = np.eye(4)
    r[:3, :3] = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)
    return r


def trs(t=(0, 0, 0), r=(0, 0, 0, 1), s=(1, 1, 1)):
    m = np.eye(4)
    m[:3, 3] = t
    return m @ quat(r) @ np.diag([*s, 1.0])


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("gltf")
    return {
        "spot": assets.textured_spot(d / "spot.gltf", external_image=True),
        "spot_glb": assets.textured_spot(d / "spot.glb"),
        "spot_embedded": assets.textured_spot(d / "spot_embedded.gltf", embed=True),
        "nested": assets.nested_hierarchy(d / "nested.glb"),
    }


def floor_points(camera_node, yfov, w, h):
    """World points where each pixel centre's ray meets y = 0 (numpy pinhole)."""
    ys, xs = np.mgrid[0:h, 0:w]
    ndc_x = (xs + 0.5) / w * 2 - 1
    ndc_y = (ys + 0.5) / h * 2 - 1
    t = math.tan(yfov / 2)
    d_view = np.stack([ndc_x * t * w / h, -ndc_y * t, -np.ones_like(ndc_x)], axis=-1)
    d = d_view @ camera_node[:3, :3].T
    eye = camera_node[:3, 3]
    s = -eye[1] / d[..., 1]
    return eye + s[..., None] * d


@pytest.fixture(scope="module")
def spot_frame(files, renderer):
    loaded = load(files["spot"])
    return loaded, renderer(W, H).render(loaded.scene, loaded.camera())


def spot_geometry():
    cam = trs((0, assets.CAMERA_HEIGHT, 0), assets.DOWN)
    p = floor_points(cam, assets.CAMERA_YFOV, W, H)
    on_floor = (np.abs(p[..., 0]) < assets.FLOOR_HALF - 0.02) & (
        np.abs(p[..., 2]) < assets.FLOOR_HALF - 0.02
    )
    return p, on_floor


def test_same_scene_from_gltf_glb_and_embedded(files):
    a, b, c = (load(files[k]) for k in ("spot", "spot_glb", "spot_embedded"))
    for other in (b, c):
        ia, io = a.scene.instances[0], other.scene.instances[0]
        assert np.array_equal(ia.mesh.positions, io.mesh.positions)
        assert np.array_equal(ia.mesh.uvs, io.mesh.uvs)
        assert np.array_equal(ia.material.albedo_texture.pixels, io.material.albedo_texture.pixels)
        assert other.scene.lights == a.scene.lights
    assert a.notes == []


def test_camera_reached_the_renderer(spot_frame):
    """The floor covers exactly the pixels a numpy pinhole from the camera node puts it on."""
    _, frame = spot_frame
    cam = trs((0, assets.CAMERA_HEIGHT, 0), assets.DOWN)
    p = floor_points(cam, assets.CAMERA_YFOV, W, H)
    inside = (np.abs(p[..., 0]) < assets.FLOOR_HALF) & (np.abs(p[..., 2]) < assets.FLOOR_HALF)
    covered = frame.depth < 1.0
    # Pixels whose centre lies within 0.5 px of the floor's edge may go either way.
    px = 2 * assets.CAMERA_HEIGHT * math.tan(assets.CAMERA_YFOV / 2) / H
    edge = (np.abs(np.abs(p[..., 0]) - assets.FLOOR_HALF) < px) | (
        np.abs(np.abs(p[..., 2]) - assets.FLOOR_HALF) < px
    )
    assert inside.sum() > 0.3 * W * H
    assert np.array_equal(covered[~edge], inside[~edge])


def test_orthographic_camera_of_the_asset(files, renderer):
    """Camera 1 (orthographic, ymag = xmag = 1.25 × the floor's half size): the floor covers
    the middle 80% of rows and columns exactly, 16 .. 143 of 160."""
    loaded = load(files["spot_glb"])
    cam = loaded.camera(1)
    assert cam.ortho_height == 2 * assets.ORTHO_YMAG
    covered = renderer(W, H).render(loaded.scene, cam).depth < 1.0
    lo, hi = int(W * 0.1), int(W * 0.9)
    want = np.zeros((H, W), dtype=bool)
    want[lo:hi, lo:hi] = True
    assert np.array_equal(covered, want)


def test_spot_cone_edge_where_numpy_puts_it(spot_frame):
    """Red channel (the same texel value everywhere): the light's share, divided by the
    Lambert term cos/d² a spotless light gives, follows the glTF cone t² with t =
    clamp((cos θ − cos outer) / (cos inner − cos outer)); its half-value radius on the floor
    is where numpy puts it."""
    _, frame = spot_frame
    p, on_floor = spot_geometry()
    lin = frame.linear[..., 0].astype(np.float64)
    albedo_r = color.srgb_to_linear(assets.TEXEL_PLAIN[0] / 255.0) * assets.BASE_COLOR_FACTOR[0]
    light = np.array([0.0, assets.SPOT_HEIGHT, 0.0])
    to_light = light - p
    d2 = np.sum(to_light**2, axis=-1)
    cos_theta = to_light[..., 1] / np.sqrt(d2)  # the spot points straight down
    lambert = albedo_r * cos_theta / d2 * assets.SPOT_CANDELA / math.pi
    share = (lin - AMBIENT * albedo_r) / lambert
    ci, co = math.cos(assets.SPOT_INNER), math.cos(assets.SPOT_OUTER)
    expected = np.clip((cos_theta - co) / (ci - co), 0, 1) ** 2
    # Tolerance: the GGX specular lobe of roughness 1 and F0 0.04 adds ~1% to the diffuse
    # light here (measured 0.011 at most); the sRGB texel decodes exactly.
    err = np.abs(share - expected)[on_floor]
    assert err.max() < 0.025, err.max()
    r = np.hypot(p[..., 0], p[..., 2])
    outside = on_floor & (r > assets.SPOT_HEIGHT * math.tan(assets.SPOT_OUTER) + 0.05)
    assert np.abs(share[outside]).max() < 1e-4  # no light beyond the outer cone
    # Half-value radius, measured along image row through the centre vs numpy.
    t_half = math.sqrt(0.5)
    theta_half = math.acos(co + t_half * (ci - co))
    r_half = assets.SPOT_HEIGHT * math.tan(theta_half)
    ring = on_floor & (np.abs(r - r_half) < 0.15)
    inner_band = on_floor & (r < r_half - 0.15)
    outer_band = on_floor & (r > r_half + 0.15)
    assert share[inner_band].min() > 0.5 > share[outer_band].max()
    assert ring.sum() > 20
    # Along the image row through the centre, both sides: the radius where the share
    # crosses 1/2 (linear between pixel centres) is numpy's within a tenth of a pixel.
    pixel = 2 * assets.CAMERA_HEIGHT * math.tan(assets.CAMERA_YFOV / 2) / H
    row, x = share[H // 2], p[H // 2, :, 0]
    for side in (1, -1):
        k = np.nonzero((side * x > 0) & (row < 0.5))[0]
        k = k[0] if side > 0 else k[-1]
        j = k - side
        crossing = x[j] + (0.5 - row[j]) * (x[k] - x[j]) / (row[k] - row[j])
        assert abs(abs(crossing) - r_half) < 0.1 * pixel, (crossing, r_half)


def test_base_color_texture_and_factor(spot_frame):
    """Where only the (white) ambient lights the floor, G/R and B/R are the texel's linear
    ratios × baseColorFactor's, and the marked top-left image quadrant shows at the world
    quadrant its UVs put it (glTF UV (0, 0) = image top left at world (−2, 0, −2))."""
    _, frame = spot_frame
    p, on_floor = spot_geometry()
    r = np.hypot(p[..., 0], p[..., 2])
    dark = on_floor & (r > assets.SPOT_HEIGHT * math.tan(assets.SPOT_OUTER) + 0.05)
    lin = frame.linear[..., :3].astype(np.float64)
    u = (p[..., 0] + assets.FLOOR_HALF) / (2 * assets.FLOOR_HALF)
    v = (p[..., 2] + assets.FLOOR_HALF) / (2 * assets.FLOOR_HALF)
    marked = (u < 0.5) & (v < 0.5)
    away = (np.abs(u - 0.5) > 0.02) & (np.abs(v - 0.5) > 0.02)
    f = assets.BASE_COLOR_FACTOR
    for texel, where in ((assets.TEXEL_PLAIN, ~marked), (assets.TEXEL_MARKED, marked)):
        lin_texel = color.srgb_to_linear(np.array(texel) / 255.0) * f[:3]
        sel = dark & where & away
        assert sel.sum() > 100
        expected = AMBIENT * lin_texel
        assert np.abs(lin[sel] - expected).max() < 2e-4, (texel, lin[sel][0], expected)


def test_lights_units_and_placement(files):
    """KHR_lights_punctual candela → L_i = I / π, at the node's position, along its −Z."""
    loaded = load(files["spot"], light_scale=2.0)
    (spot,) = loaded.scene.lights
    assert isinstance(spot, SpotLight)
    assert spot.intensity == pytest.approx(2.0 * assets.SPOT_CANDELA / math.pi)
    assert np.allclose(spot.position, (0, assets.SPOT_HEIGHT, 0))
    assert np.allclose(spot.direction, (0, -1, 0), atol=1e-12)
    assert spot.inner_deg == pytest.approx(math.degrees(assets.SPOT_INNER))
    assert spot.outer_deg == pytest.approx(math.degrees(assets.SPOT_OUTER))


NESTED_NODES = {
    "arm": lambda: (
        trs(assets.ROOT_TRANSLATION, assets.ROOT_ROTATION)
        @ trs(assets.ARM_TRANSLATION, s=assets.ARM_SCALE)
    ),
    "hand": lambda: (
        NESTED_NODES["arm"]()
        @ np.array(assets.HAND_MATRIX, dtype=np.float64).reshape(4, 4, order="F")
    ),
    "side": lambda: (
        trs(assets.ROOT_TRANSLATION, assets.ROOT_ROTATION)
        @ trs(assets.SIDE_TRANSLATION, assets.SIDE_ROTATION)
    ),
}


def test_nested_world_matrices(files):
    loaded = load(files["nested"])
    got = [i.transform for i in loaded.scene.instances]
    want = [NESTED_NODES[k]() for k in ("arm", "hand", "side")]
    for g, w in zip(got, want, strict=True):
        assert np.allclose(g, w, atol=1e-12)
    assert loaded.scene.instances[1].mesh is loaded.scene.instances[2].mesh  # shared box
    (sun,) = loaded.scene.lights
    assert isinstance(sun, DirectionalLight) and sun.intensity == pytest.approx(1.0)


@pytest.fixture(scope="module")
def nested_frame(files, renderer):
    loaded = load(files["nested"])
    return loaded, renderer(W, H).render(loaded.scene, loaded.camera(), technique="deferred")


def project(points, w, h):
    cam = np.eye(4)
    cam[:3, 3] = assets.NESTED_CAMERA_TRANSLATION
    v = (np.c_[points, np.ones(len(points))] @ np.linalg.inv(cam).T)[:, :3]
    t = math.tan(assets.NESTED_CAMERA_YFOV / 2)
    x = v[:, 0] / (-v[:, 2] * t * w / h)
    y = -v[:, 1] / (-v[:, 2] * t)
    return (x + 1) / 2 * w, (y + 1) / 2 * h


def test_nested_meshes_drawn_where_numpy_composes_them(nested_frame):
    """Each instance's pixels (G-buffer instance ids) span the box of its vertices projected
    through the numpy world matrix and camera; convex meshes, so the silhouette's bounding
    box is that of the projected vertices (±1 px of rasterisation)."""
    loaded, frame = nested_frame
    ids = frame.gbuffer["instance"]
    covered = frame.depth < 1.0
    for k, name in enumerate(("arm", "hand", "side")):
        mesh = loaded.scene.instances[k].mesh
        world = mesh.positions.astype(np.float64) @ NESTED_NODES[name]()[:3, :3].T
        world += NESTED_NODES[name]()[:3, 3]
        x, y = project(world, W, H)
        mask = covered & (ids == k)
        rows, cols = np.nonzero(mask)
        assert mask.sum() > 50, name
        assert abs(cols.min() - x.min()) <= 1.0 and abs(cols.max() + 1 - x.max()) <= 1.0, name
        assert abs(rows.min() - y.min()) <= 1.0 and abs(rows.max() + 1 - y.max()) <= 1.0, name


def test_normals_under_nonuniform_scale(nested_frame):
    """On the ellipsoid (the sphere under scale (1.6, 0.5, 1)), the shaded normals are the
    analytic ones, normalize(M3^-T n_obj), not M3 n_obj: the lecture's normal matrix applied
    to the composed world matrix."""
    loaded, frame = nested_frame
    m = NESTED_NODES["arm"]()
    ids = frame.gbuffer["instance"]
    on = (ids == 0) & (frame.depth < 1.0)
    ys, xs = np.nonzero(on)
    inv_vp = np.linalg.inv(loaded.camera().view_projection(W / H))
    ndc = np.stack(
        [(xs + 0.5) / W * 2 - 1, (ys + 0.5) / H * 2 - 1, frame.depth[on], np.ones(xs.size)], 1
    )
    world = ndc @ inv_vp.T
    world = world[:, :3] / world[:, 3:]
    obj = (np.c_[world, np.ones(len(world))] @ np.linalg.inv(m).T)[:, :3]
    n_obj = obj / np.linalg.norm(obj, axis=1, keepdims=True)
    right = n_obj @ np.linalg.inv(m[:3, :3])
    right /= np.linalg.norm(right, axis=1, keepdims=True)
    wrong = n_obj @ m[:3, :3].T
    wrong /= np.linalg.norm(wrong, axis=1, keepdims=True)
    got = frame.gbuffer["normal"][on]

    def angle(a, b):
        return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=1), -1, 1)))

    # 48 × 24 facets: interpolated vertex normals stay within a degree of the surface's
    # (measured: 0.39° at the 95th percentile, 0.74° at most; the wrong matrix: 51°).
    assert np.percentile(angle(got, right), 95) < 1.0 and angle(got, right).max() < 2.0
    assert np.percentile(angle(got, wrong), 95) > 10.0


def minimal(tmp_path, extra=None, name="t.gltf", **parts):
    """A glTF of one triangle (positions float32, indices uint16) in an embedded buffer."""
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32).tobytes()
    idx = np.array([0, 1, 2, 0], dtype=np.uint16).tobytes()
    data = pos + idx
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 8},
        ],
        "buffers": [
            {
                "byteLength": len(data),
                "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode(),
            }
        ],
    }
    doc.update(parts)
    if extra:
        extra(doc)
    file = tmp_path / name
    file.write_text(json.dumps(doc))
    return file


def test_accessor_types_strides_and_sparse(tmp_path):
    """Interleaved (byteStride) positions, normalised uint8 UVs, no indices, and a sparse
    substitution of vertex 2's position: the values glTF §3.6 defines."""
    verts = np.zeros(3, dtype=[("p", "<f4", 3), ("uv", "u1", 2), ("pad", "u1", 2)])
    verts["p"] = [[0, 0, 0], [1, 0, 0], [9, 9, 9]]
    verts["uv"] = [[0, 0], [255, 0], [51, 255]]
    sparse_idx = np.array([2], dtype=np.uint8).tobytes() + b"\0\0\0"
    sparse_val = np.array([0, 1, 0], dtype=np.float32).tobytes()
    data = verts.tobytes() + sparse_idx + sparse_val
    n = len(verts.tobytes())

    def edit(doc):
        doc["meshes"][0]["primitives"][0] = {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}}
        doc["accessors"] = [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": 3,
                "type": "VEC3",
                "sparse": {
                    "count": 1,
                    "indices": {"bufferView": 1, "componentType": 5121},
                    "values": {"bufferView": 2},
                },
            },
            {
                "bufferView": 0,
                "byteOffset": 12,
                "componentType": 5121,
                "normalized": True,
                "count": 3,
                "type": "VEC2",
            },
        ]
        doc["bufferViews"] = [
            {"buffer": 0, "byteOffset": 0, "byteLength": n, "byteStride": 16},
            {"buffer": 0, "byteOffset": n, "byteLength": 1},
            {"buffer": 0, "byteOffset": n + 4, "byteLength": 12},
        ]
        doc["buffers"][0] = {
            "byteLength": len(data),
            "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode(),
        }

    mesh = load(minimal(tmp_path, edit)).scene.instances[0].mesh
    assert np.array_equal(mesh.positions, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    uv_gltf = np.array([[0, 0], [1, 0], [0.2, 1]])
    assert np.allclose(mesh.uvs, np.c_[uv_gltf[:, 0], 1 - uv_gltf[:, 1]], atol=1e-7)
    assert np.array_equal(mesh.indices, [[0, 1, 2]])
    assert np.allclose(mesh.normals, [[0, 0, 1]] * 3)  # computed: AB × AC


def test_default_rig_frames_the_bounds(tmp_path):
    """No camera, no light: the default camera sees every corner of the bounds inside the
    image, and two directional lights stand in."""
    loaded = load(minimal(tmp_path))
    cam = loaded.camera()
    assert loaded.default_lights and all(
        isinstance(light, DirectionalLight) for light in loaded.scene.lights
    )
    lo, hi = loaded.bounds
    corners = np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    clip = np.c_[corners, np.ones(8)] @ cam.view_projection(1.0).T
    ndc = clip[:, :3] / clip[:, 3:]
    assert np.all(np.abs(ndc[:, :2]) < 1.0) and np.all((ndc[:, 2] > 0) & (ndc[:, 2] < 1))


def test_orthographic_camera_and_camera_index(tmp_path, renderer):
    """Camera 1 is orthographic (ymag 1): the unit triangle seen face-on spans
    W·1/(2·ymag·aspect) pixels whatever its distance; camera 2 does not exist."""

    def edit(doc):
        doc["cameras"] = [
            {"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}},
            {
                "type": "orthographic",
                "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 50},
            },
        ]
        doc["nodes"] += [
            {"camera": 0, "translation": [0.3, 0.3, 3]},
            {"camera": 1, "translation": [0, 0, 20]},
        ]
        doc["scenes"][0]["nodes"] += [1, 2]
        doc["extensionsUsed"] = ["KHR_lights_punctual"]
        doc["extensions"] = {"KHR_lights_punctual": {"lights": [{"type": "point"}]}}
        doc["nodes"].append(
            {"extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [0, 0, 1]}
        )
        doc["scenes"][0]["nodes"].append(3)

    loaded = load(minimal(tmp_path, edit))
    assert loaded.camera().fov_y_deg == pytest.approx(math.degrees(0.8))
    ortho = loaded.camera(1)
    assert ortho.ortho_height == 2.0
    (point,) = loaded.scene.lights
    assert isinstance(point, PointLight) and point.intensity == pytest.approx(1 / math.pi)
    frame = renderer(W, H).render(loaded.scene, ortho)
    covered = frame.depth < 1.0
    # Orthographic, ymag 1, aspect 1: pixel centre (c, r) sees world x = (c + 0.5) / W * 2 − 1,
    # y = 1 − (r + 0.5) / H * 2, at any depth; the triangle is x, y >= 0, x + y <= 1.
    ys, xs = np.mgrid[0:H, 0:W]
    x = (xs + 0.5) / W * 2 - 1
    y = 1 - (ys + 0.5) / H * 2
    inside = (x > 0) & (y > 0) & (x + y < 1)
    edge = (np.abs(x) < 1 / W) | (np.abs(y) < 1 / H) | (np.abs(x + y - 1) < 2 / W)
    assert inside.sum() > 0.1 * W * H
    assert np.array_equal(covered[~edge], inside[~edge])
    with pytest.raises(SceneFileError, match="camera 2 asked for, the file has cameras 0..1"):
        loaded.camera(2)


def test_emissive_factor_reaches_the_frame(tmp_path, renderer):
    """A black base colour with emissiveFactor (0.2, 0.4, 0.6) under a zero-intensity light
    shows exactly its emission (ambient × k_d = 0; F0 0.04 reflects no light of 0)."""

    def edit(doc):
        doc["materials"] = [
            {
                "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1]},
                "emissiveFactor": [0.2, 0.4, 0.6],
            }
        ]
        doc["meshes"][0]["primitives"][0]["material"] = 0
        doc["extensions"] = {
            "KHR_lights_punctual": {"lights": [{"type": "directional", "intensity": 0}]}
        }
        doc["nodes"].append({"extensions": {"KHR_lights_punctual": {"light": 0}}})
        doc["scenes"][0]["nodes"].append(1)

    loaded = load(minimal(tmp_path, edit))
    frame = renderer(W, H).render(loaded.scene, loaded.camera())
    lit = frame.depth < 1.0
    assert lit.sum() > 100
    assert np.abs(frame.linear[lit][:, :3] - (0.2, 0.4, 0.6)).max() < 1e-5


# -- broken inputs: one SceneFileError naming the file and the problem -----------------------


def test_truncated_glb(files, tmp_path):
    data = Path(files["spot_glb"]).read_bytes()
    for cut, problem in ((10, "shorter than its header"), (len(data) - 7, "the header says")):
        bad = tmp_path / f"cut{cut}.glb"
        bad.write_bytes(data[:cut])
        with pytest.raises(SceneFileError, match=problem) as err:
            load(bad)
        assert str(err.value).startswith(str(bad))
    # A header that agrees with the cut length, but a chunk that does not fit in it.
    bad = tmp_path / "chunk.glb"
    cut = data[: len(data) - 7]
    bad.write_bytes(cut[:8] + struct.pack("<I", len(cut)) + cut[12:])
    with pytest.raises(SceneFileError, match="truncated .glb: chunk at byte"):
        load(bad)


def test_missing_buffer_and_texture_files(files, tmp_path):
    """Files the glTF names that are not there (the other files it names sit in a folder
    the load allows)."""
    spot = Path(files["spot"])
    doc = json.loads(spot.read_text())
    doc["buffers"][0]["uri"] = "gone.bin"
    doc["images"][0]["uri"] = str(spot.parent / "floor.png")
    (tmp_path / "nobuf.gltf").write_text(json.dumps(doc))
    with pytest.raises(SceneFileError, match=r"nobuf\.gltf: buffer 0: file 'gone\.bin' not found"):
        load(tmp_path / "nobuf.gltf", allowed=[spot.parent])
    doc = json.loads(spot.read_text())
    doc["images"][0]["uri"] = "gone.png"
    doc["buffers"][0]["uri"] = str(spot.with_suffix(".bin"))
    (tmp_path / "noimg.gltf").write_text(json.dumps(doc))
    with pytest.raises(SceneFileError, match=r"noimg\.gltf: image 0: file 'gone\.png' not found"):
        load(tmp_path / "noimg.gltf", allowed=[spot.parent])


@pytest.mark.parametrize(
    "edit, problem",
    [
        (
            lambda d: d["accessors"][0].update(count=30),
            r"accessor 0: needs 360 bytes of bufferView 0",
        ),
        (lambda d: d["meshes"][0]["primitives"][0].update(indices=7), r"accessor 7 does not exist"),
        (
            lambda d: d["accessors"][0].update(componentType=1),
            r"accessor 0: unknown componentType 1",
        ),
        (lambda d: d["accessors"][1].update(count=5), r"accessor 1: needs 10 bytes"),
        (lambda d: d["accessors"][1].update(count=4), r"4 indices, not a multiple of 3"),
        (lambda d: d["bufferViews"][0].update(byteLength=400), r"beyond its buffer's 44"),
        (lambda d: d.update(nodes=[{}]), r"no geometry"),
        (
            lambda d: d["meshes"][0]["primitives"][0].update(mode=1),
            r"primitive 0: 3 indices, not a multiple of 2 \(LINES\)",
        ),
        (
            lambda d: d.update(extensionsRequired=["KHR_draco_mesh_compression"]),
            r"requires extension",
        ),
        (lambda d: d["nodes"][0].update(children=[0]), r"node 0 is its own ancestor"),
        (lambda d: d["asset"].update(version="1.0"), r"only glTF 2.x"),
    ],
)
def test_broken_documents(tmp_path, edit, problem):
    file = minimal(tmp_path, edit)
    with pytest.raises(SceneFileError, match=problem) as err:
        load(file)
    assert str(err.value).startswith(f"{file}: ")


def test_not_a_file_or_not_json(tmp_path):
    with pytest.raises(SceneFileError, match="nope.gltf: file not found"):
        load(tmp_path / "nope.gltf")
    (tmp_path / "bad.gltf").write_text("{ not json")
    with pytest.raises(SceneFileError, match="bad.gltf: not valid JSON"):
        load(tmp_path / "bad.gltf")
    (tmp_path / "bad.glb").write_bytes(b"GLTF" + bytes(30))
    with pytest.raises(SceneFileError, match="not a binary glTF"):
        load(tmp_path / "bad.glb")


def test_material_maps_factors_sampler_and_texture_transform(tmp_path):
    """Each map lands in its slot with glTF's meaning: metallicRoughness as it is (G
    roughness, B metallic, the renderer's convention), the normal map with its scale baked
    in (normalize((2c − 1)(s, s, 1))), emission × emissiveFactor in linear light; the
    sampler's GL enums; KHR_texture_transform (offset, rotation, scale: glTF's T·R·S) on
    the UVs; BLEND's alpha as opacity."""
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (8, 8, 3), dtype=np.uint8)
    w = assets.GltfWriter()
    image = w.image_png(img)
    sampler = {"magFilter": 9728, "minFilter": 9986, "wrapS": 33648, "wrapT": 33071}
    tex = w.texture(image, sampler)
    xf = {"offset": [0.25, -0.5], "rotation": 0.3, "scale": [2.0, 0.5]}

    def info(cls=None, **extra):
        cls = cls or w.lib.TextureInfo
        return cls(index=tex, extensions={"KHR_texture_transform": xf}, **extra)

    mat = w.material(
        name="maps",
        pbrMetallicRoughness=w.lib.PbrMetallicRoughness(
            baseColorFactor=[0.5, 0.6, 0.7, 0.4],
            baseColorTexture=info(),
            metallicFactor=0.3,
            roughnessFactor=0.7,
            metallicRoughnessTexture=info(),
        ),
        normalTexture=info(w.lib.NormalMaterialTexture, scale=0.5),
        emissiveTexture=info(),
        emissiveFactor=[0.5, 1.0, 0.25],
        alphaMode="BLEND",
    )
    from vkrender.scene.geometry import plane

    quad = plane(2.0)
    w.node(mesh=w.mesh(quad, mat))
    loaded = load(w.save(tmp_path / "maps.glb"))
    m = loaded.scene.instances[0].material
    assert (m.albedo, m.metallic, m.roughness, m.opacity) == ((0.5, 0.6, 0.7), 0.3, 0.7, 0.4)
    assert m.model == "metallic_roughness"
    assert m.albedo_texture.srgb and np.array_equal(m.albedo_texture.pixels, img)
    assert not m.roughness_metallic_texture.srgb
    assert np.array_equal(m.roughness_metallic_texture.pixels, img)
    n = img / 255.0 * 2 - 1
    n[..., :2] *= 0.5
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    assert np.abs(m.normal_texture.pixels[..., :3] - (n * 0.5 + 0.5) * 255).max() <= 0.5
    emission = color.srgb_to_linear(img / 255.0) * (0.5, 1.0, 0.25)
    assert np.allclose(m.emissive_texture.pixels[..., :3], emission, atol=1e-6)
    s = m.sampler
    assert (s.mag, s.min, s.mipmap, s.wrap_u, s.wrap_v) == (
        "nearest", "nearest", "linear", "mirrored_repeat", "clamp_to_edge",
    )  # fmt: skip
    # UVs: glTF (u, 1 − v_gl) → T(offset) R(rotation) S(scale) → back to v up.
    c, s_ = math.cos(0.3), math.sin(0.3)
    t = np.array([[1, 0, 0.25], [0, 1, -0.5], [0, 0, 1]])
    r = np.array([[c, s_, 0], [-s_, c, 0], [0, 0, 1]])
    uv = (
        np.c_[quad.uvs[:, 0], 1 - quad.uvs[:, 1], np.ones(len(quad.uvs))]
        @ (t @ r @ np.diag([2, 0.5, 1])).T
    )
    got = loaded.scene.instances[0].mesh.uvs
    assert np.allclose(got, np.c_[uv[:, 0], 1 - uv[:, 1]], atol=1e-6)


def test_alpha_mask_occlusion_applied_and_blend_with_map_alpha(tmp_path):
    """BLEND with alpha in the map only: opacity 0.999 (the transparent path); MASK: the
    default cutoff 0.5, opaque; its occlusionTexture applied (strength 1): nothing noted
    (tests/techniques/test_alpha_mask.py and tests/techniques/test_occlusion_maps.py render
    them)."""
    w = assets.GltfWriter()
    rgba = np.zeros((4, 4, 4), dtype=np.uint8)
    rgba[..., 3] = 128
    tex = w.texture(w.image_png(rgba))
    blend = w.material(
        name="glass",
        alphaMode="BLEND",
        pbrMetallicRoughness=w.lib.PbrMetallicRoughness(
            baseColorTexture=w.lib.TextureInfo(index=tex)
        ),
    )
    mask = w.material(
        name="leaf", alphaMode="MASK", occlusionTexture=w.lib.OcclusionTextureInfo(index=tex)
    )
    from vkrender.scene.geometry import cube

    w.node(mesh=w.mesh(cube(), blend))
    w.node(mesh=w.mesh(cube(), mask), translation=[2, 0, 0])
    loaded = load(w.save(tmp_path / "alpha.gltf"))
    glass, leaf = (i.material for i in loaded.scene.instances)
    assert glass.opacity == pytest.approx(0.999) and glass.alpha_cutoff is None
    assert (leaf.opacity, leaf.alpha_cutoff) == (1.0, 0.5)
    assert leaf.occlusion_texture is not None and leaf.occlusion_strength == 1.0
    assert np.array_equal(leaf.occlusion_texture.pixels, rgba)
    assert not any("MASK" in n or "occlusion" in n for n in loaded.notes)


@pytest.mark.parametrize(
    "mode, flat, want",
    [
        (5, [0, 1, 2, 3, 4], [[0, 1, 2], [2, 1, 3], [2, 3, 4]]),  # strip: glTF §3.7.2.1
        (6, [0, 1, 2, 3], [[1, 2, 0], [2, 3, 0]]),  # fan
    ],
)
def test_strips_and_fans(tmp_path, mode, flat, want):
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 2, 0]], dtype=np.float32)
    idx = np.array(flat, dtype=np.uint16)
    data = pos.tobytes() + idx.tobytes() + b"\0" * (-idx.nbytes % 4)

    def edit(doc):
        doc["meshes"][0]["primitives"][0]["mode"] = mode
        doc["accessors"][0]["count"] = 5
        doc["accessors"][1]["count"] = len(flat)
        doc["bufferViews"] = [
            {"buffer": 0, "byteOffset": 0, "byteLength": 60},
            {"buffer": 0, "byteOffset": 60, "byteLength": idx.nbytes},
        ]
        doc["buffers"][0] = {
            "byteLength": len(data),
            "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode(),
        }

    mesh = load(minimal(tmp_path, edit)).scene.instances[0].mesh
    assert {tuple(np.roll(t, -int(np.argmin(t)))) for t in mesh.indices.tolist()} == {
        tuple(np.roll(t, -int(np.argmin(t)))) for t in want
    }


def test_normalised_signed_normals(tmp_path):
    """int8 normalised: c / 127, with −128 clamped to −1 (glTF §3.11)."""
    # Each VEC3 of bytes padded to 4 (byteStride 4).
    normals = np.array([[0, 0, 127, 0], [0, 0, 127, 0], [0, -128, 0, 0]], dtype=np.int8)
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32).tobytes()
    idx = np.array([0, 1, 2, 0], dtype=np.uint16).tobytes()
    data = pos + idx + normals.tobytes()

    def edit(doc):
        doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = 2
        doc["accessors"].append(
            {"bufferView": 2, "componentType": 5120, "normalized": True, "count": 3, "type": "VEC3"}
        )
        doc["bufferViews"].append(
            {"buffer": 0, "byteOffset": 44, "byteLength": 12, "byteStride": 4}
        )
        doc["buffers"][0] = {
            "byteLength": len(data),
            "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode(),
        }

    mesh = load(minimal(tmp_path, edit)).scene.instances[0].mesh
    assert np.array_equal(mesh.normals, [[0, 0, 1], [0, 0, 1], [0, -1, 0]])


def test_orthographic_deferred_needs_untiled_culling(renderer):
    """Deferred + orthographic: brute-force lighting matches forward (float32 rounding);
    tiled culling, whose tile frusta are perspective ones, is refused rather than wrong."""
    from vkrender import Camera, Material, Scene, plane

    scene = Scene()
    scene.add(plane(10.0), Material(albedo=(0.8, 0.8, 0.8)))
    for x in (-3.0, 0.0, 3.0):
        scene.add_light(PointLight((x, 1.0, 0.0), intensity=2.0, range=3.0))
    cam = Camera(eye=(0, 8, 0.01), target=(0, 0, 0), ortho_height=10.0, near=1, far=20)
    r = renderer(64, 64)
    forward = r.render(scene, cam).linear
    deferred = r.render(scene, cam, technique="deferred", culling="none").linear
    assert np.abs(forward - deferred).max() < 1e-4
    with pytest.raises(ValueError, match="orthographic camera needs culling='none'"):
        r.render(scene, cam, technique="deferred")
    perspective = Camera(eye=(0, 8, 0.01), target=(0, 0, 0), near=1, far=20)
    with r.prepare(scene, perspective, technique="deferred") as prepared:
        with pytest.raises(ValueError, match="orthographic camera needs culling='none'"):
            prepared.set_camera(cam)


@pytest.mark.parametrize(
    "edit, problem",
    [
        (lambda d: d["nodes"][0].update(translation=[1, 2]), "node 0: translation must be 3"),
        (lambda d: d["nodes"][0].update(rotation=[0, 0, 0, 0]), "non-zero quaternion"),
        (lambda d: d["nodes"][0].update(matrix=[1] * 15), "node 0: matrix must be 16 numbers"),
        (lambda d: d["bufferViews"][0].update(byteOffset=-4), "byteOffset must be an integer >= 0"),
        (lambda d: d["bufferViews"][0].pop("buffer"), "bufferView 0 names no buffer"),
        (lambda d: d["accessors"].__setitem__(0, 5), "malformed glTF document|not a valid glTF"),
    ],
)
def test_malformed_fields(tmp_path, edit, problem):
    """Fields of the wrong shape or type: still SceneFileError, naming file and field."""
    file = minimal(tmp_path, edit)
    with pytest.raises(SceneFileError, match=problem) as err:
        load(file)
    assert str(err.value).startswith(f"{file}: ")


def _quad_file(tmp_path, name, double_sided=False, scale=None, mesh=None):
    from vkrender.scene.geometry import plane

    w = assets.GltfWriter()
    mat = w.material(
        doubleSided=double_sided,
        pbrMetallicRoughness=w.lib.PbrMetallicRoughness(
            baseColorFactor=[0.6, 0.5, 0.4, 1.0], metallicFactor=0.0, roughnessFactor=0.6
        ),
    )
    w.node(mesh=w.mesh(mesh or plane(2.0), mat), **({"scale": scale} if scale else {}))
    return w.save(tmp_path / name)


def _view(r, loaded, above: bool):
    from vkrender import Camera

    loaded.scene.lights = [DirectionalLight((0.0, -1.0 if above else 1.0, 0.0), intensity=2.0)]
    y = 3.0 if above else -3.0
    cam = Camera(eye=(0, y, 0), target=(0, 0, 0), up=(0, 0, -1 if above else 1), fov_y_deg=60)
    return r.render(loaded.scene, cam)


def test_double_sided_lights_the_back_as_the_front(tmp_path, renderer):
    """A y-up quad seen from below, lit from below: single-sided it is culled (all sky);
    doubleSided it shows what the front shows seen and lit from above, mirrored top to
    bottom (the two views are each other's reflection in y = 0)."""
    r = renderer(64, 64)
    single = load(_quad_file(tmp_path, "one.glb"))
    double = load(_quad_file(tmp_path, "two.glb", double_sided=True))
    front = _view(r, single, above=True)
    assert (front.depth < 1).sum() > 500
    assert np.all(_view(r, single, above=False).depth == 1.0)
    back = _view(r, double, above=False)
    assert np.array_equal(back.depth < 1, np.flipud(front.depth < 1))
    assert np.abs(back.linear - np.flipud(front.linear)).max() < 1e-5
    assert np.abs(_view(r, double, above=True).linear - front.linear).max() < 1e-5


def test_mirrored_node_keeps_its_front_faces(tmp_path, renderer):
    """scale (−1, 1, 1) turns glTF's front faces clockwise (§3.7.4): the loader reverses the
    winding, so a mirrored cube (the same solid) renders as the unmirrored one."""
    from vkrender import Camera
    from vkrender.scene.geometry import cube

    r = renderer(64, 64)
    cam = Camera(eye=(1.5, 2.0, 3.0), target=(0, 0, 0))
    frames = []
    for name, s in (("plain.glb", None), ("mirror.glb", [-1.0, 1.0, 1.0])):
        loaded = load(_quad_file(tmp_path, name, scale=s, mesh=cube(1.0)))
        loaded.scene.lights = [DirectionalLight((-0.3, -1.0, -0.5), intensity=2.0)]
        frames.append(r.render(loaded.scene, cam))
    assert (frames[0].depth < 1).sum() > 300
    assert np.array_equal(frames[0].depth < 1, frames[1].depth < 1)
    assert np.abs(frames[0].linear - frames[1].linear).max() < 1e-4
