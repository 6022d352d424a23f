"""The TOML scene file (vkrender.io.scene_file): the shipped default scene, includes, and errors
that name the file, the key path and what was expected."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

import vkrender
from vkrender.errors import SceneFileError
from vkrender.io import gltf, gltf_assets, scene_file
from vkrender.scene.lights import SpotLight
from vkrender.scene.transforms import rotate_y, scale, translate

DEFAULT = Path(vkrender.__file__).parent / "scenes" / "default.toml"


def test_default_file_is_the_default_scene():
    """Same instances (meshes shared alike), materials, transforms, lights and camera as
    default_scene(): the file is that scene, not an approximation of it."""
    got = scene_file.load(DEFAULT)
    want, camera = vkrender.default_scene()
    assert len(got.scene.instances) == len(want.instances)
    for a, b in zip(got.scene.instances, want.instances, strict=True):
        assert np.array_equal(a.transform, b.transform)
        assert np.array_equal(a.mesh.positions, b.mesh.positions)
        for name in ("albedo", "f0", "shininess", "model", "opacity", "sampler"):
            assert getattr(a.material, name) == getattr(b.material, name), name
        for ta, tb in zip(a.material.textures, b.material.textures, strict=True):
            assert (ta is None) == (tb is None)
            if ta is not None:
                assert np.array_equal(ta.pixels, tb.pixels) and ta.format == tb.format
    ids = [id(i.mesh) for i in got.scene.instances]
    want_ids = [id(i.mesh) for i in want.instances]
    assert [ids.index(i) for i in ids] == [want_ids.index(i) for i in want_ids]
    assert got.scene.lights == want.lights
    assert (got.scene.ambient, got.scene.background) == (want.ambient, want.background)
    ge, we = got.scene.environment, want.environment
    assert ge is not None and we is not None
    for name in ("kind", "size", "zenith", "horizon", "ground", "sun", "sun_direction"):
        assert getattr(ge, name) == getattr(we, name), name
    assert ge.background == we.background
    assert np.array_equal(got.camera.view(), camera.view())
    assert got.camera.fov_y_deg == camera.fov_y_deg


def test_default_file_renders_the_same_image(renderer):
    r = renderer(160, 90)
    got = scene_file.load(DEFAULT)
    want, camera = vkrender.default_scene()
    a, b = r.render(got.scene, got.camera), r.render(want, camera)
    assert np.array_equal(a.color, b.color) and np.array_equal(a.linear, b.linear)


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    file = tmp_path / name
    file.write_text(text)
    return file


BASE = """
[camera]
eye = [0.0, 2.0, 6.0]
target = [0.0, 0.0, 0.0]

[materials.red]
albedo = [0.8, 0.1, 0.1]

[[objects]]
shape = "cube"
size = 2.0
material = "red"
translate = [1.0, 2.0, 3.0]
rotate_deg = [30.0, 45.0, 60.0]
scale = [1.0, 2.0, 3.0]

[[lights]]
type = "spot"
position = [0.0, 4.0, 0.0]
direction = [0.0, -1.0, 0.0]
inner_deg = 10.0
outer_deg = 20.0
"""


def test_primitives_transform_and_lights(tmp_path):
    """translate × Rz Ry Rx × scale, rotations in degrees about X first (numpy reference)."""
    loaded = scene_file.load(write(tmp_path, BASE))
    (inst,) = loaded.scene.instances
    ax, ay, az = (math.radians(a) for a in (30, 45, 60))
    cx, sx, cy, sy, cz, sz = (math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay),
                              math.cos(az), math.sin(az))  # fmt: skip
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    want = np.eye(4)
    want[:3, :3] = rz @ ry @ rx @ np.diag([1.0, 2.0, 3.0])
    want[:3, 3] = (1, 2, 3)
    assert np.allclose(inst.transform, want, atol=1e-12)
    assert inst.material.albedo == (0.8, 0.1, 0.1)
    assert np.ptp(inst.mesh.positions, axis=0).tolist() == [2.0, 2.0, 2.0]
    (spot,) = loaded.scene.lights
    assert isinstance(spot, SpotLight) and (spot.inner_deg, spot.outer_deg) == (10.0, 20.0)
    assert (loaded.technique, loaded.shading) == ("forward", "phong")


def test_gltf_and_obj_includes(tmp_path):
    """A glTF object brings its instances, its lights and, without [camera], its first camera
    (all under the object's transform); an OBJ object its mesh."""
    gltf_assets.textured_spot(tmp_path / "spot.glb")
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    text = """
[[objects]]
shape = "gltf"
path = "spot.glb"
translate = [10.0, 0.0, 0.0]

[[objects]]
shape = "obj"
path = "tri.obj"
"""
    loaded = scene_file.load(write(tmp_path, text))
    floor, tri = loaded.scene.instances
    assert np.allclose(floor.transform[:3, 3], (10, 0, 0))
    assert floor.material.albedo_texture is not None
    assert tri.mesh.triangle_count == 1
    (spot,) = loaded.scene.lights
    assert np.allclose(spot.position, (10, gltf_assets.SPOT_HEIGHT, 0))
    # The file's own camera, moved with its geometry and lights (it used to stay at the
    # origin, looking down beside the moved floor).
    assert np.allclose(loaded.camera.eye, (10, gltf_assets.CAMERA_HEIGHT, 0))


@pytest.mark.parametrize(
    "edit, where, expected",
    [
        (
            ("[camera]", "ambiant = [0.1, 0.1, 0.1]\n[camera]"),
            "ambiant: unknown key",
            "expected one of ambient, background",
        ),
        (
            ("albedo = [0.8, 0.1, 0.1]", "albdo = [0.8, 0.1, 0.1]"),
            "materials.red.albdo: unknown",
            "expected one of preset, albedo",
        ),
        (
            ("translate = [1.0", "translat = [1.0"),
            r"objects\[0\].translat: unknown key",
            "expected one of shape",
        ),
        (("inner_deg", "inner_degs"), r"lights\[0\].inner_degs: unknown key", "expected one of"),
        (
            ("scale = [1.0, 2.0, 3.0]", 'scale = "big"'),
            r"objects\[0\].scale:",
            "expected a number or an array of 3 numbers, got 'big'",
        ),
        (
            ("eye = [0.0, 2.0, 6.0]", "eye = [0.0, 2.0]"),
            "camera.eye:",
            "expected an array of 3 finite numbers",
        ),
        (
            ('shape = "cube"', 'shape = "cubes"'),
            r"objects\[0\].shape:",
            "expected one of sphere, plane",
        ),
        (
            ('material = "red"', 'material = "blue"'),
            r"objects\[0\].material:",
            "no material 'blue' in \\[materials\\] \\(known: red\\)",
        ),
        (
            ('type = "spot"', 'type = "spot"\nshadows = true'),
            r"lights\[0\].shadows:",
            "not used by a spot light",
        ),
        (('shape = "cube"\n', ""), r"objects\[0\].shape: missing", "expected a string"),
        (("size = 2.0", "size = true"), r"objects\[0\].size:", "expected a number"),
        (
            ("albedo = [0.8, 0.1, 0.1]", "albedo = [1.8, 0.1, 0.1]"),
            "materials.red:",
            "albedo must be <= 1",
        ),
    ],
)
def test_errors_name_file_key_path_and_expectation(tmp_path, edit, where, expected):
    old, new = edit
    assert old in BASE
    file = write(tmp_path, BASE.replace(old, new, 1))
    with pytest.raises(SceneFileError, match=f"{where}.*{expected}") as err:
        scene_file.load(file)
    assert str(err.value).startswith(f"{file}: ")


def test_other_errors(tmp_path):
    with pytest.raises(SceneFileError, match="missing.toml: file not found"):
        scene_file.load(tmp_path / "missing.toml")
    with pytest.raises(SceneFileError, match="not valid TOML"):
        scene_file.load(write(tmp_path, "a = [1,"))
    with pytest.raises(SceneFileError, match="no geometry"):
        scene_file.load(write(tmp_path, "ambient = [0.1, 0.1, 0.1]"))
    with pytest.raises(SceneFileError, match=r"objects\[0\]\.path: .*not found"):
        scene_file.load(write(tmp_path, '[[objects]]\nshape = "obj"\npath = "gone.obj"'))
    with pytest.raises(SceneFileError, match="objects\\[0\\].path: file 'gone.glb' not found"):
        scene_file.load(write(tmp_path, '[[objects]]\nshape = "gltf"\npath = "gone.glb"'))
    with pytest.raises(
        SceneFileError, match=r"textures\.t\.checker\.cells: expected an integer in 1"
    ):
        scene_file.load(write(tmp_path, "[textures.t]\nchecker = { cells = 0 }\n" + BASE))
    with pytest.raises(SceneFileError, match=r"textures\.t: expected exactly one of file, checker"):
        scene_file.load(write(tmp_path, "[textures.t]\nsrgb = true\n" + BASE))
    with pytest.raises(SceneFileError, match="technique: expected one of forward, deferred"):
        scene_file.load(write(tmp_path, 'technique = "raytraced"\n' + BASE))


ONE_CUBE = '[[objects]]\nshape = "cube"\n'


def test_environment_table(tmp_path):
    """[environment]: each type reaches the scene's Environment with its values."""
    f = tmp_path / "e.toml"
    f.write_text(
        '[environment]\ntype = "constant"\nradiance = [0.5, 1.0, 2.0]\nsize = 16\n' + ONE_CUBE
    )
    env = scene_file.load(f).scene.environment
    assert (env.kind, env.radiance, env.size, env.background) == (
        "constant",
        (0.5, 1.0, 2.0),
        16,
        True,
    )
    f.write_text(
        '[environment]\ntype = "sky"\nsun = [1.0, 2.0, 3.0]\nbackground = false\n' + ONE_CUBE
    )
    env = scene_file.load(f).scene.environment
    assert env.kind == "sky" and env.sun == (1.0, 2.0, 3.0) and env.background is False
    assert env.zenith == vkrender.Environment.sky().zenith  # the others keep their defaults
    image = np.linspace(0, 1, 8 * 16 * 3, dtype=np.float32).reshape(8, 16, 3)
    np.save(tmp_path / "studio.npy", image)
    f.write_text('[environment]\ntype = "equirect"\nfile = "studio.npy"\n' + ONE_CUBE)
    env = scene_file.load(f).scene.environment
    assert env.kind == "equirect" and np.array_equal(env.image[..., :3], image)


@pytest.mark.parametrize(
    "table, expected",
    [
        ('type = "studio"', "environment.type: expected one of sky, constant, equirect"),
        ('type = "constant"\nsun = [1.0, 1.0, 1.0]', "environment.sun: not a key of a constant"),
        ('type = "sky"\nsize = 100', "environment: environment size must be a power of two"),
        ('type = "equirect"', "environment.file: missing"),
        (
            'type = "equirect"\nfile = "nothere.npy"',
            "environment.file: file 'nothere.npy' not found",
        ),
        (
            'type = "equirect"\nfile = "e.toml"',
            "environment.file: 'e.toml' is not a .npy, .exr or .hdr",
        ),
        ('type = "sky"\nzenit = [0.0, 0.0, 1.0]', "environment.zenit: unknown key"),
    ],
)
def test_environment_errors_name_the_key(tmp_path, table, expected):
    f = tmp_path / "e.toml"
    f.write_text(f"[environment]\n{table}\n" + ONE_CUBE)
    with pytest.raises(SceneFileError, match=re.escape(expected)) as info:
        scene_file.load(f)
    assert str(f) in str(info.value)


@pytest.mark.parametrize(
    "table, where, expected",
    [
        # Found by fuzzing: a zero mortar divided by zero (NaN heights, a broken normal map).
        ("brick_normals = { mortar = 0.0 }", "brick_normals.mortar", r"in \(0.0, 1.0\], got 0.0"),
        ("brick_normals = { depth = 1e300 }", "brick_normals.depth", r"in \[0.0, 1.0\]"),
        ("hue_bands = { saturation = 2.0 }", "hue_bands.saturation", r"in \[0.0, 1.0\]"),
        ("checker = { a = [255.0, 0.0, 0.0] }", "checker.a", r"linear RGB colour in \[0, 1\]"),
    ],
)
def test_procedural_texture_values_are_checked(tmp_path, table, where, expected):
    file = write(tmp_path, f"[textures.t]\n{table}\n" + BASE)
    with pytest.raises(SceneFileError, match=rf"textures\.t\.{where}: expected .*{expected}"):
        scene_file.load(file)


def test_gltf_camera_moves_with_its_object(tmp_path):
    """`[camera] gltf_camera = n` (and `load(..., gltf_camera=n)`) is the glTF's camera n
    under the object's transform: eye and target moved, up turned, near / far scaled."""
    glb = gltf_assets.textured_spot(tmp_path / "spot.glb")
    own = gltf.load(glb).camera(0)
    text = (
        "[camera]\ngltf_camera = 0\n"
        '[[objects]]\nshape = "gltf"\npath = "spot.glb"\n'
        "translate = [1.0, 2.0, 3.0]\nrotate_deg = [0.0, 90.0, 0.0]\nscale = 2.0\n"
    )
    m = translate((1.0, 2.0, 3.0)) @ rotate_y(np.pi / 2) @ scale(2.0)
    for loaded in (
        scene_file.load(write(tmp_path, text)),
        scene_file.load(
            write(
                tmp_path,
                text.replace("gltf_camera = 0", "eye = [9.0, 9.0, 9.0]\ntarget = [0.0, 0.0, 0.0]"),
            ),
            gltf_camera=0,
        ),
    ):
        cam = loaded.camera
        assert np.allclose(cam.eye, (m @ np.r_[own.eye, 1.0])[:3])
        assert np.allclose(cam.target, (m @ np.r_[own.target, 1.0])[:3])
        assert np.allclose(cam.up, m[:3, :3] @ own.up / np.linalg.norm(m[:3, :3] @ own.up))
        assert np.isclose(cam.near, 2.0 * own.near) and np.isclose(cam.far, 2.0 * own.far)
        assert cam.fov_y_deg == own.fov_y_deg
    with pytest.raises(SceneFileError, match=r"camera\.gltf_camera: .*camera 5 asked for"):
        scene_file.load(write(tmp_path, text.replace("gltf_camera = 0", "gltf_camera = 5")))


def test_a_broken_gltf_include_names_the_scene_file_and_key(tmp_path):
    """Found by fuzzing: a missing or broken glTF include named only the glTF file; the
    error now starts with the scene file and the key path, then the glTF's own problem."""
    (tmp_path / "cut.glb").write_bytes(b"glTF\x02\x00\x00\x00")
    for name, problem in (("gone.glb", "file 'gone.glb' not found"), ("cut.glb", "cut.glb: ")):
        file = write(tmp_path, f'[[objects]]\nshape = "gltf"\npath = "{name}"\n')
        with pytest.raises(SceneFileError) as err:
            scene_file.load(file)
        assert str(err.value).startswith(f"{file}: objects[0].path: "), str(err.value)
        assert problem in str(err.value)


def test_a_gltf_include_brings_its_notes_and_default_lights(tmp_path):
    """What a glTF's loader left out reaches the scene file's notes (and `vkrender render`
    through `scene_sources`), named by the glTF file; a glTF with no lights of its own,
    in a scene file with none, is lit by its default rig turned by the object's transform,
    as it is when rendered alone."""
    from vkrender.io import scene_sources

    gltf_assets.vertex_colored(tmp_path / "colors.gltf")
    doc = json.loads((tmp_path / "colors.gltf").read_text())
    doc.pop("extensions", None)  # no lights of its own: the default rig lights it
    for node in doc["nodes"]:
        node.pop("extensions", None)
    doc["extensionsUsed"] = ["KHR_materials_sheen"]
    (tmp_path / "colors.gltf").write_text(json.dumps(doc))
    alone = gltf.load(tmp_path / "colors.gltf")
    assert alone.default_lights and "extension KHR_materials_sheen is not read" in alone.notes
    text = '[[objects]]\nshape = "gltf"\npath = "colors.gltf"\nrotate_deg = [0.0, 90.0, 0.0]\n'
    loaded = scene_file.load(write(tmp_path, text))
    assert "colors.gltf: extension KHR_materials_sheen is not read" in loaded.notes
    assert len(loaded.scene.lights) == len(alone.scene.lights) == 2
    turn = rotate_y(math.radians(90.0))[:3, :3]
    for light, own in zip(loaded.scene.lights, alone.scene.lights, strict=True):
        want = turn @ np.asarray(own.direction)
        assert np.allclose(light.direction, want / np.linalg.norm(want), atol=1e-6)
        assert light.shadows
    source = scene_sources.load(str(write(tmp_path, text)))
    assert source.notes == loaded.notes
    lit = write(
        tmp_path, text + '[[lights]]\ntype = "point"\nposition = [0.0, 2.0, 0.0]\n', "l.toml"
    )
    assert len(scene_file.load(lit).scene.lights) == 1
