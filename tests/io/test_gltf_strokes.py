"""glTF POINTS, LINES, LINE_LOOP and LINE_STRIP primitives read as PointSets and LineSets:
the modes, strips and loops expanded into line lists (glTF 2.0 §3.7.2.1), colours from the
material's base colour × COLOR_0, and bad input refused naming the file and the item."""

from __future__ import annotations

import base64
import json

import numpy as np
import pytest

from vkrender.errors import SceneFileError
from vkrender.io import gltf_accessors
from vkrender.io import gltf_assets as assets
from vkrender.io.gltf import load
from vkrender.scene.strokes import LineSet, PointSet, strip_segments
from vkrender.scene.transforms import translate


def test_asset_modes_expansions_and_colours(tmp_path):
    loaded = load(assets.points_and_lines(tmp_path / "strokes.glb"))
    scene = loaded.scene
    assert len(scene.instances) == 1  # the floor
    assert not [n for n in loaded.notes if "mode" in n or "point" in n or "line" in n]
    (points,) = scene.points
    np.testing.assert_allclose(points.positions, assets.STROKE_POINTS)
    want_rgba = np.c_[assets.STROKE_POINT_COLORS, np.ones(len(assets.STROKE_POINTS))]
    np.testing.assert_allclose(points.colors, want_rgba)
    assert points.color == assets.STROKE_COLORS["points"] and points.point_size == 1.0
    np.testing.assert_allclose(points.transform, translate(assets.STROKES_TRANSLATION))
    lines, loop, strip = scene.lines  # primitive order
    np.testing.assert_allclose(lines.positions, assets.STROKE_LINES[assets.STROKE_LINE_INDICES])
    np.testing.assert_allclose(loop.positions, assets.STROKE_LOOP[[0, 1, 1, 2, 2, 0]])
    np.testing.assert_allclose(strip.positions, assets.STROKE_STRIP[[0, 1, 1, 2, 2, 3]])
    for name, got in (("lines", lines), ("loop", loop), ("strip", strip)):
        assert got.color == pytest.approx(assets.STROKE_COLORS[name]), name
        assert got.colors is None and got.name == "strokes"
    # The bounds hold the strokes too (they reach above the floor).
    top = float(np.max(assets.STROKE_POINTS[:, 1])) + assets.STROKES_TRANSLATION[1]
    assert loaded.bounds[1][1] == pytest.approx(top)


def one_primitive(tmp_path, mode, positions, indices=None, colors=None, name="s.gltf"):
    """A glTF whose one node draws one primitive of ``mode`` (float32 positions, uint16
    indices, float32 RGB colours), in an embedded buffer."""
    parts = [np.asarray(positions, np.float32).tobytes()]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3"}]
    attributes = {"POSITION": 0}
    prim = {"attributes": attributes, "mode": mode}
    if colors is not None:
        parts.append(np.asarray(colors, np.float32).tobytes())
        attributes["COLOR_0"] = len(accessors)
        accessors.append(
            {
                "bufferView": len(accessors),
                "componentType": 5126,
                "count": len(colors),
                "type": "VEC3",
            }
        )
    if indices is not None:
        raw = np.asarray(indices, np.uint16).tobytes()
        parts.append(raw + b"\0" * (-len(raw) % 4))
        prim["indices"] = len(accessors)
        accessors.append(
            {
                "bufferView": len(accessors),
                "componentType": 5123,
                "count": len(indices),
                "type": "SCALAR",
            }
        )
    views, at = [], 0
    for part in parts:
        views.append({"buffer": 0, "byteOffset": at, "byteLength": len(part)})
        at += len(part)
    data = b"".join(parts)
    doc = {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "wire"}],
        "meshes": [{"primitives": [prim], "name": "m"}],
        "materials": [],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [
            {
                "byteLength": len(data),
                "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode(),
            }
        ],
    }
    file = tmp_path / name
    file.write_text(json.dumps(doc))
    return file


SQUARE = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]


@pytest.mark.parametrize(
    "mode, indices, pairs",
    [
        (1, None, [0, 1, 2, 3]),  # LINES, in order
        (1, [3, 0, 1, 2], [3, 0, 1, 2]),  # LINES, indexed
        (3, None, [0, 1, 1, 2, 2, 3]),  # LINE_STRIP
        (2, None, [0, 1, 1, 2, 2, 3, 3, 0]),  # LINE_LOOP
        (2, [2, 0, 3], [2, 0, 0, 3, 3, 2]),  # LINE_LOOP, indexed
    ],
)
def test_lines_strips_and_loops_become_line_lists(tmp_path, mode, indices, pairs):
    loaded = load(one_primitive(tmp_path, mode, SQUARE, indices))
    assert not loaded.scene.instances and not loaded.scene.points
    (lines,) = loaded.scene.lines
    np.testing.assert_array_equal(lines.positions, np.asarray(SQUARE, float)[pairs])
    assert lines.color == (1.0, 1.0, 1.0)  # glTF's default material: white


def test_points_take_color_0_and_their_indices(tmp_path):
    colors = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]]
    loaded = load(one_primitive(tmp_path, 0, SQUARE, [2, 2, 0], colors))
    (points,) = loaded.scene.points
    np.testing.assert_array_equal(points.positions, np.asarray(SQUARE, float)[[2, 2, 0]])
    np.testing.assert_array_equal(points.colors[:, :3], np.asarray(colors, float)[[2, 2, 0]])
    np.testing.assert_array_equal(points.vertex_colors(), np.asarray(colors, float)[[2, 2, 0]])


@pytest.mark.parametrize(
    "mode, positions, indices, colors, problem",
    [
        (1, SQUARE, [0, 1, 2], None, r"mesh 0 \('m'\) primitive 0: 3 indices, not a multiple of 2"),
        (3, SQUARE, [0, 9], None, r"mesh 0 \('m'\) primitive 0: index 9 beyond its 4 vertices"),
        (0, SQUARE, None, [[2, 0, 0]] * 4, r"primitive 0: COLOR_0 must lie in \[0, 1\]"),
        (3, [[0, 0, 0]], None, None, r"no geometry"),  # a strip of one vertex draws nothing
        (0, [[0, 0, np.inf]], None, None, r"accessor 0: holds a non-finite value"),
    ],
)
def test_bad_strokes_name_the_file_and_the_item(
    tmp_path, mode, positions, indices, colors, problem
):
    file = one_primitive(tmp_path, mode, positions, indices, colors)
    with pytest.raises(SceneFileError, match=problem) as err:
        load(file)
    assert str(err.value).startswith(f"{file}: ")


def test_expanded_lines_count_against_the_decoded_limit(tmp_path, monkeypatch):
    """A loop's expansion (two vertices a segment) is charged before it is made."""
    n = 2000
    ring = np.c_[np.cos(np.arange(n)), np.sin(np.arange(n)), np.zeros(n)]
    file = one_primitive(tmp_path, 2, ring)
    monkeypatch.setattr(gltf_accessors, "MAX_DECODED_BYTES", 2 * n * 84 - 1)
    with pytest.raises(SceneFileError, match=r"primitive 0: its lines: decoding it brings"):
        load(file)


def test_strip_segments_and_set_checks():
    np.testing.assert_array_equal(strip_segments(3), [[0, 1], [1, 2]])
    np.testing.assert_array_equal(strip_segments(3, closed=True), [[0, 1], [1, 2], [2, 0]])
    assert strip_segments(1, closed=True).shape == (0, 2)
    with pytest.raises(ValueError, match="3 positions, not pairs"):
        LineSet(SQUARE[:3])
    with pytest.raises(ValueError, match=r"point_size must be a number in \(0, 4096\]"):
        PointSet(SQUARE, point_size=0)
    with pytest.raises(ValueError, match=r"colors must be \(4, 3\) or \(4, 4\)"):
        PointSet(SQUARE, colors=[[1, 1, 1]])
    with pytest.raises(TypeError, match="scene lines must be LineSets"):
        from vkrender import Scene

        Scene(lines=[PointSet(SQUARE)])


def test_a_toml_include_brings_the_strokes_under_its_transform(tmp_path):
    from vkrender.io import scene_file

    assets.points_and_lines(tmp_path / "strokes.glb")
    toml = tmp_path / "scene.toml"
    toml.write_text(
        '[[objects]]\nshape = "gltf"\npath = "strokes.glb"\ntranslate = [3.0, 0.0, 0.0]\n'
    )
    scene = scene_file.load(toml).scene
    assert len(scene.points) == 1 and len(scene.lines) == 3
    want = translate((3.0, 0.0, 0.0)) @ translate(assets.STROKES_TRANSLATION)
    for strokes in (*scene.points, *scene.lines):
        np.testing.assert_allclose(strokes.transform, want)
