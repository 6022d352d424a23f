"""Fuzzing the inputs a user hands vkrender: OBJ files and scene construction raise only
their documented errors (``ValueError`` for a bad value, ``TypeError`` for a wrong type,
``FileNotFoundError`` for a missing file), never an internal one (IndexError, numpy's
MemoryError, OverflowError, AttributeError...), and what they accept is well-formed."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vkrender import Camera, Material, Mesh, Scene
from vkrender.scene import cube, load_obj, plane, uv_sphere
from vkrender.scene.lights import DirectionalLight, PointLight, SpotLight
from vkrender.scene.materials import BRDF_MODELS
from vkrender.scene.scene import Instance

DOCUMENTED = (ValueError, TypeError)
_fuzz = settings(
    max_examples=150,
    deadline=None,
    database=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

number_text = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**40), 10**40).map(str),
    st.sampled_from(["nan", "inf", "-inf", "1e39", "-1e400", "x", "", "0x10", "1,5"]),
)
index_text = st.one_of(
    st.integers(-6, 8).map(str), st.sampled_from(["", "a", "1.5", "99999999999999999999"])
)
face_token = st.one_of(
    index_text,
    st.tuples(index_text, index_text).map("/".join),
    st.tuples(index_text, index_text).map(lambda t: f"{t[0]}//{t[1]}"),
    st.tuples(index_text, index_text, index_text).map("/".join),
)
obj_line = st.one_of(
    st.lists(number_text, min_size=2, max_size=4).map(lambda w: "v " + " ".join(w)),
    st.lists(number_text, min_size=1, max_size=3).map(lambda w: "vt " + " ".join(w)),
    st.lists(number_text, min_size=2, max_size=4).map(lambda w: "vn " + " ".join(w)),
    st.lists(face_token, min_size=1, max_size=5).map(lambda w: "f " + " ".join(w)),
    st.sampled_from(["o part", "g group", "usemtl none", "mtllib missing.mtl", "s 1", "#", ""]),
    st.text(max_size=20).filter(lambda t: "\x00" not in t),
)
valid_vertex = st.tuples(*[st.floats(-10, 10)] * 3).map(lambda p: "v " + " ".join(map(repr, p)))


@st.composite
def obj_text(draw: st.DrawFn) -> bytes:
    """Mostly-valid OBJ: some real vertices and faces among fuzzed lines, maybe a BOM."""
    lines = draw(st.lists(st.one_of(obj_line, valid_vertex, valid_vertex), max_size=14))
    if draw(st.booleans()):
        lines += ["v 0 0 0", "v 1 0 0", "v 0 1 0", "f 1 2 3"]
    draw(st.randoms()).shuffle(lines)
    text = "\n".join(lines).encode("utf-8", errors="surrogatepass")
    return (b"\xef\xbb\xbf" if draw(st.booleans()) else b"") + text


@_fuzz
@given(obj_text())
def test_obj_loader_raises_only_documented_errors(tmp_path, data):
    path = tmp_path / "fuzz.obj"
    path.write_bytes(data)
    try:
        mesh = load_obj(path)
    except ValueError as exc:
        assert str(path) in str(exc)  # every refusal names the file
        return
    assert isinstance(mesh, Mesh) and mesh.triangle_count >= 1
    assert np.isfinite(mesh.positions).all()
    assert int(mesh.indices.max()) < mesh.vertex_count


@settings(
    max_examples=60,
    deadline=None,
    database=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(st.binary(max_size=200))
def test_obj_loader_refuses_binary_noise(tmp_path, data):
    path = tmp_path / "noise.obj"
    path.write_bytes(data)
    try:
        load_obj(path)
    except ValueError as exc:
        assert str(path) in str(exc)


coordinate = st.floats(-20, 20)
specials = st.sampled_from(
    [math.inf, -math.inf, math.nan, 1e308, 3.5e38, 2**64, -1, 0, 1, True, "1", None, [], ()]
)
anything = st.one_of(
    specials,
    specials,
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**30), 10**30),
    st.booleans(),
    st.none(),
    st.text(max_size=4),
    st.lists(st.floats(allow_nan=True), max_size=4),
    st.tuples(st.floats(-1e40, 1e40), st.floats(-1e40, 1e40), st.floats(-1e40, 1e40)),
    st.tuples(st.integers(-3, 3), st.integers(-3, 3), st.integers(-3, 3)),
)


def mostly(valid: st.SearchStrategy, other: st.SearchStrategy = anything) -> st.SearchStrategy:
    """``valid`` 3 times in 4, else ``other``: most examples then reach past the first
    argument's check to the later ones."""
    return st.integers(0, 3).flatmap(lambda k: valid if k else other)


unit = st.floats(0.01, 1)
vec = mostly(st.tuples(coordinate, coordinate, coordinate))
maybe = mostly(unit, st.one_of(st.floats(0, 1e40), anything))
color = mostly(st.tuples(unit, unit, unit), st.one_of(st.tuples(maybe, maybe, maybe), anything))


CONSTRUCTORS = {
    "Material": st.builds(
        Material,
        albedo=color,
        f0=st.one_of(maybe, color),
        shininess=maybe,
        model=st.one_of(st.sampled_from(list(BRDF_MODELS)), anything),
        roughness=maybe,
        metallic=maybe,
        anisotropy=maybe,
    ),
    "PointLight": st.builds(
        PointLight, position=vec, color=color, intensity=maybe, range=st.one_of(st.none(), maybe)
    ),
    "SpotLight": st.builds(
        SpotLight,
        position=vec,
        direction=vec,
        color=color,
        intensity=maybe,
        inner_deg=st.one_of(st.floats(0, 45), maybe),
        outer_deg=st.one_of(st.floats(0, 90), st.floats(45, 90), anything),
        range=st.one_of(st.none(), maybe),
    ),
    "DirectionalLight": st.builds(DirectionalLight, direction=vec, color=color, intensity=maybe),
    "Camera": st.builds(
        Camera,
        eye=vec,
        target=vec,
        up=st.one_of(st.just((0.0, 1.0, 0.0)), vec),
        fov_y_deg=st.one_of(st.floats(1, 179), maybe),
        near=maybe,
        far=st.one_of(st.floats(1, 1e8), maybe),
    ),
    "uv_sphere": st.builds(
        uv_sphere,
        radius=maybe,
        segments=mostly(st.integers(3, 40), st.one_of(st.integers(-2, 10**6), anything)),
        rings=mostly(st.integers(2, 20), st.one_of(st.integers(-2, 10**6), anything)),
    ),
    "plane": st.builds(plane, size=maybe, y=maybe),
    "cube": st.builds(cube, size=maybe),
    "Scene": st.builds(Scene, ambient=color, background=color),
    "Instance": st.builds(
        lambda m, t: Instance(cube(), transform=m if t else np.eye(4) * m),
        st.one_of(st.floats(allow_nan=True, allow_infinity=True), anything),
        st.booleans(),
    ),
}


@pytest.mark.parametrize("name", list(CONSTRUCTORS))
@settings(max_examples=150, deadline=None, database=None, derandomize=True)
@given(data=st.data())
def test_scene_construction_raises_only_documented_errors(name, data):
    try:
        value = data.draw(CONSTRUCTORS[name])
    except DOCUMENTED:
        return
    # What was accepted holds finite numbers a shader can take.
    if isinstance(value, Material):
        assert 0 <= value.shininess <= 1e6 and all(map(math.isfinite, value.albedo))
    elif isinstance(value, PointLight | SpotLight | DirectionalLight):
        assert max(value.color) * value.intensity <= 1e6
    elif isinstance(value, Mesh):
        assert np.isfinite(value.positions).all() and value.triangle_count >= 1
