"""Fuzzing the scene files a user hands vkrender: mutated TOML scene files and mutated glTF
documents (JSON and GLB bytes) either load or raise `SceneFileError` naming the file, never
anything else (KeyError, IndexError, OverflowError, numpy's errors, ...); the unmutated
files load. What loads is well-formed (finite geometry, at least one instance).

Two kinds of mutation: structural (the document parsed, then values replaced by others of
any type, keys deleted, unknown keys added, then written back) and textual / byte-level
(characters or bytes changed, inserted, deleted; the file cut short). The normal suite
runs 300 examples of each kind (~15 s); ``pytest -m slow`` 2,400 of each.
"""

from __future__ import annotations

import json
import math
import struct
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vkrender.errors import SceneFileError
from vkrender.io import gltf, gltf_assets, scene_file, toml_schema

DEFAULT_TOML = Path(scene_file.__file__).parents[1] / "scenes" / "default.toml"
NORMAL, SLOW = 300, 2400


def fuzz(examples: int) -> settings:
    return settings(
        max_examples=examples,
        deadline=None,
        database=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


# -- the files mutated: the shipped default scene, a scene using every table, the assets --

RICH_TOML = """
ambient = [0.05, 0.05, 0.05]
background = [0.1, 0.1, 0.2]
technique = "deferred"
shading = "phong"

[camera]
eye = [0.0, 3.0, 6.0]
target = [0.0, 0.5, 0.0]
up = [0.0, 1.0, 0.0]
fov_y_deg = 50.0
near = 0.2
far = 50.0

[environment]
type = "sky"
zenith = [0.1, 0.2, 0.4]
sun = [10.0, 9.0, 8.0]
sun_direction = [0.0, 1.0, 0.5]
sun_radius_deg = 3.0
size = 16
background = true

[textures.grid]
checker = { size = 16, cells = 4, a = [0.9, 0.9, 0.9], b = [0.1, 0.1, 0.1] }
[textures.bands]
hue_bands = { size = 8, bands = 3, saturation = 0.5 }
[textures.bumps]
brick_normals = { size = 16, rows = 2, columns = 2, mortar = 0.2, depth = 0.01 }
srgb = false
mipmaps = false
[textures.photo]
file = "tex.png"

[materials.floor]
albedo = [1.0, 1.0, 1.0]
albedo_texture = "grid"
normal_texture = "bumps"
sampler = { mag = "nearest", mipmap = "nearest", wrap_u = "clamp_to_edge", anisotropy = 4.0 }
[materials.metal]
preset = "gold"
model = "ggx"
roughness = 0.3
[materials.pbr]
model = "metallic_roughness"
albedo = [0.5, 0.2, 0.1]
metallic = 1.0
roughness = 0.4
roughness_metallic_texture = "bands"
emissive_texture = "photo"
[materials.glass]
albedo = [0.2, 0.3, 0.9]
f0 = [0.04, 0.05, 0.06]
opacity = 0.5

[[objects]]
shape = "plane"
size = 8.0
material = "floor"
[[objects]]
shape = "sphere"
radius = 0.5
segments = 12
rings = 6
material = "metal"
translate = [0.0, 0.5, 0.0]
[[objects]]
shape = "cube"
size = 0.5
material = "glass"
rotate_deg = [0.0, 30.0, 10.0]
scale = [1.0, 2.0, 1.0]
[[objects]]
shape = "obj"
path = "tri.obj"
material = "pbr"
[[objects]]
shape = "gltf"
path = "spot.glb"
translate = [2.0, 0.0, 0.0]

[[lights]]
type = "point"
position = [1.0, 3.0, 1.0]
intensity = 5.0
range = 10.0
shadows = true
[[lights]]
type = "spot"
position = [0.0, 4.0, 0.0]
direction = [0.0, -1.0, 0.0]
inner_deg = 10.0
outer_deg = 20.0
[[lights]]
type = "directional"
direction = [0.3, -1.0, 0.2]
color = [1.0, 0.9, 0.8]
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """The files the scene files refer to, and the glTF assets."""
    from PIL import Image

    out = tmp_path_factory.mktemp("fuzz_scenes")
    Image.fromarray(np.full((4, 4, 3), 200, np.uint8)).save(out / "tex.png")
    (out / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    gltf_assets.textured_spot(out / "spot.glb")
    gltf_assets.textured_spot(out / "spot.gltf", embed=True)
    gltf_assets.nested_hierarchy(out / "nested.glb")
    gltf_assets.nested_hierarchy(out / "nested.gltf", embed=True)
    return out


def toml_sources(folder: Path) -> list[tuple[str, Path]]:
    return [(DEFAULT_TOML.read_text(), DEFAULT_TOML), (RICH_TOML, folder / "rich.toml")]


def check_loaded_toml(text: str, where: Path) -> None:
    """Load ``text`` as the scene file ``where``: a well-formed scene or `SceneFileError`."""
    try:
        loaded = scene_file.loads(text, where)
    except SceneFileError as exc:
        assert str(where) in str(exc), str(exc)  # the refusal names the file
        return
    assert loaded.scene.instances
    for inst in loaded.scene.instances:
        assert np.isfinite(inst.transform).all() and np.isfinite(inst.mesh.positions).all()


def check_loaded_gltf(path: Path) -> None:
    try:
        loaded = gltf.load(path)
    except SceneFileError as exc:
        assert str(path) in str(exc), str(exc)
        return
    assert loaded.scene.instances
    for inst in loaded.scene.instances:
        assert np.isfinite(inst.transform).all() and np.isfinite(inst.mesh.positions).all()
    loaded.camera()  # the first camera, or the default rig, is always there


def test_unmutated_files_load(folder):
    for text, where in toml_sources(folder):
        assert scene_file.loads(text, where).scene.instances
    for name in ("spot.glb", "spot.gltf", "nested.glb", "nested.gltf"):
        assert gltf.load(folder / name).scene.instances


# -- structural mutation of a parsed document -----------------------------------------------

SMALL_INTS = st.one_of(
    st.integers(-3, 40),
    st.sampled_from([1000, 4096, 4097, 16384, 2**31, 2**53 + 1, 2**63 - 1, -(2**63)]),
)
FLOATS = st.one_of(
    st.floats(-1e3, 1e3),
    st.sampled_from(
        [0.0, -0.0, 1e-300, 1e-40, 1e39, 1e300, math.inf, -math.inf, math.nan, 65504.0]
    ),
)
TEXT = st.one_of(
    st.sampled_from(
        ["", "x", "sphere", "gltf", "gold", "linear", "ggx", "floor", "point", "../", "tex.png"]
    ),
    st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=8),
)
SCALARS = st.one_of(st.booleans(), SMALL_INTS, FLOATS, TEXT)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(TEXT, inner, max_size=3)),
    max_leaves=6,
)


def _paths(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path inside ``doc`` (dict keys and list indices)."""
    out = []
    items = (
        doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else []
    )
    for key, value in items:
        out.append((*prefix, key))
        out += _paths(value, (*prefix, key))
    return out


@st.composite
def mutated(draw: st.DrawFn, doc: Any, json_safe: bool) -> Any:
    """``doc`` (a parsed TOML / JSON document, copied) with 1–3 random changes, each at a
    key path picked uniformly (hypothesis' own choices lean to the first ones)."""
    doc = json.loads(json.dumps(doc))
    rnd = draw(st.randoms(use_true_random=True))
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)
        if not paths:
            break
        path = rnd.choice(paths)
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        key = path[-1]
        op = draw(st.sampled_from(["number", "replace", "number", "delete", "add"]))
        if op == "delete":
            del parent[key]
        elif op == "add" and isinstance(parent, dict):
            parent[draw(TEXT)] = draw(VALUES)
        elif op == "number" and isinstance(parent[key], (int, float)):
            parent[key] = draw(st.one_of(SMALL_INTS, FLOATS))
        else:
            parent[key] = draw(VALUES)
    if json_safe:  # JSON has no NaN / infinity literals a parser must accept
        doc = json.loads(json.dumps(doc).replace("NaN", "1e999").replace("Infinity", "1e999"))
    return doc


def toml_string(text: str) -> str:
    """``text`` as a TOML basic string (control characters and DEL escaped)."""
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_text(doc: dict[str, Any]) -> str:
    """``doc`` as TOML: every top-level key one ``key = value`` line, inline values."""

    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, int):
            return str(v)
        if isinstance(v, float):
            if math.isnan(v):
                return "nan"
            if math.isinf(v):
                return "inf" if v > 0 else "-inf"
            return repr(v)
        if isinstance(v, str):
            return toml_string(v)
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return "{" + ", ".join(f"{toml_string(k)} = {value(x)}" for k, x in v.items()) + "}"

    return "\n".join(f"{toml_string(k)} = {value(v)}" for k, v in doc.items()) + "\n"


def _toml_ok(doc: Any) -> bool:
    """TOML cannot hold an integer outside int64."""
    if isinstance(doc, dict):
        return all(_toml_ok(v) for v in doc.values())
    if isinstance(doc, list):
        return all(_toml_ok(v) for v in doc)
    return not isinstance(doc, int) or -(2**63) <= doc < 2**63


@st.composite
def mutated_toml(draw: st.DrawFn, folder: Path) -> tuple[str, Path]:
    text, where = draw(st.sampled_from(toml_sources(folder)))
    # The TOML reader scene files are read with (tomllib, or tomli on Python 3.10).
    doc = draw(mutated(toml_schema.tomllib.loads(text), json_safe=False))
    if not isinstance(doc, dict) or not _toml_ok(doc):
        doc = {"objects": doc} if _toml_ok(doc) else {}
    return toml_text(doc), where


TOML_CHARS = st.sampled_from(list('[]{}=",.#\n -+_0123456789aeinfxz\\\'"') + ["\x00", "é"])


@st.composite
def edited_text(draw: st.DrawFn, text: str) -> str:
    """``text`` with 1–4 character-level edits (deletions, insertions, replacements) at
    uniformly picked places."""
    rnd = draw(st.randoms(use_true_random=True))
    for _ in range(draw(st.integers(1, 4))):
        i = rnd.randrange(len(text) + 1)
        j = min(len(text), i + rnd.randrange(7))
        insert = "".join(draw(st.lists(TOML_CHARS, max_size=4)))
        text = text[:i] + insert + text[j:]
    return text


# -- the tests --------------------------------------------------------------------------------


def _toml_structure(folder, data) -> None:
    text, where = data.draw(mutated_toml(folder))
    check_loaded_toml(text, where)


def _toml_text(folder, data) -> None:
    text, where = data.draw(st.sampled_from(toml_sources(folder)))
    check_loaded_toml(data.draw(edited_text(text)), where)


def _gltf_json(folder, data) -> None:
    name = data.draw(st.sampled_from(["spot.gltf", "nested.gltf"]))
    doc = json.loads((folder / name).read_text())
    bad = data.draw(mutated(doc, json_safe=True))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / name
        path.write_text(json.dumps(bad))
        check_loaded_gltf(path)


def glb_parts(blob: bytes) -> tuple[dict[str, Any], bytes]:
    """The JSON document and the BIN chunk of a .glb the assets script wrote."""
    (json_length,) = struct.unpack_from("<I", blob, 12)
    doc = json.loads(blob[20 : 20 + json_length])
    (bin_length,) = struct.unpack_from("<I", blob, 20 + json_length)
    start = 28 + json_length
    return doc, blob[start : start + bin_length]


def glb_pack(doc: dict[str, Any], binary: bytes) -> bytes:
    """A .glb with consistent header and chunk lengths (padded as the format says)."""
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    chunks = struct.pack("<II", len(text), 0x4E4F534A) + text
    chunks += struct.pack("<II", len(binary), 0x004E4942) + binary
    return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks


def _glb_bytes(folder, data) -> None:
    """Bytes changed anywhere (mostly the header and JSON chunk), or a well-formed
    container around a structurally mutated document and a maybe shortened BIN chunk."""
    name = data.draw(st.sampled_from(["spot.glb", "nested.glb"]))
    original = (folder / name).read_bytes()
    rnd = data.draw(st.randoms(use_true_random=True))
    if data.draw(st.booleans()):
        doc, binary = glb_parts(original)
        doc = data.draw(mutated(doc, json_safe=True))
        if data.draw(st.booleans()):
            binary = binary[: rnd.randrange(len(binary) + 1)]
        blob = bytearray(glb_pack(doc, binary))
    else:
        blob = bytearray(original)
        (json_length,) = struct.unpack_from("<I", blob, 12)
        for _ in range(data.draw(st.integers(1, 4))):
            top = rnd.choice([28 + json_length, len(blob)])
            i = rnd.randrange(max(1, min(top, len(blob))))
            op = data.draw(st.sampled_from(["flip", "set", "cut", "insert", "delete"]))
            if op == "flip" and blob:
                blob[i] ^= 1 << rnd.randrange(8)
            elif op == "set" and blob:
                blob[i] = rnd.choice([0, 0x22, 0x2C, 0x30, 0x7B, 0x7D, 0xFF])
            elif op == "cut":
                del blob[i:]
            elif op == "insert":
                blob[i:i] = data.draw(st.binary(min_size=1, max_size=4))
            else:
                del blob[i : i + rnd.randrange(1, 9)]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / name
        path.write_bytes(bytes(blob))
        check_loaded_gltf(path)


CASES = {
    "toml_structure": _toml_structure,
    "toml_text": _toml_text,
    "gltf_json": _gltf_json,
    "glb_bytes": _glb_bytes,
}


@pytest.mark.filterwarnings("error")  # a numpy warning means a value went unchecked
@pytest.mark.parametrize("case", CASES)
@fuzz(NORMAL)
@given(data=st.data())
def test_mutated_scene_files_raise_only_scene_file_error(folder, case, data):
    CASES[case](folder, data)


@pytest.mark.slow
@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("case", CASES)
@fuzz(SLOW)
@given(data=st.data())
def test_mutated_scene_files_raise_only_scene_file_error_slow(folder, case, data):
    CASES[case](folder, data)
