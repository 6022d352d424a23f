"""Scene files written by an adversary: path traversal in all its spellings, symbolic links,
special files, allocation bombs, deep nesting and huge numbers.

Each case runs in a fresh Python process (the loaders only, no Vulkan) so its peak memory
is its own: it must end in one `SceneFileError` naming the file and the rule, within 10 s
(the subprocess timeout: a hang fails the test) and 500 MB of peak RSS, and no byte from
outside the allowed tree may reach it. A secret file outside the scene's folder holds a
marker that must never appear in an error, and the outside target that matters most is a
FIFO: a loader that so much as opened it would block until the timeout.
"""

from __future__ import annotations

import base64
import json
import os
import struct
import subprocess
import sys
import textwrap
import zlib
from pathlib import Path

import numpy as np
import pytest

from vkrender.errors import SceneFileError

ROOT = Path(__file__).resolve().parents[2]
SECRET = "vkrender-test-secret-7f3a"
PEAK_RSS_LIMIT_KB = 500 * 1024
TIMEOUT_S = 10

_RUNNER = textwrap.dedent(
    """
    import json, sys
    from vkrender.errors import SceneFileError
    kind, path, allowed = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
    try:
        if kind == "gltf":
            from vkrender.io import gltf
            gltf.load(path, allowed=allowed)
        else:
            from vkrender.io import scene_file
            scene_file.load(path, allowed=allowed)
        outcome = {"error": None}
    except SceneFileError as exc:
        outcome = {"error": str(exc), "type": "SceneFileError"}
    except BaseException as exc:
        outcome = {"error": str(exc), "type": type(exc).__name__}
    with open("/proc/self/status") as status:  # this image's own peak: VmHWM restarts at
        # exec, while ru_maxrss keeps the forking parent's resident size
        outcome["peak_kb"] = next(int(l.split()[1]) for l in status if l.startswith("VmHWM:"))
    print(json.dumps(outcome))
    """
)


def load_in_process(kind: str, path: Path, allowed: list[str] | None = None) -> dict:
    proc = subprocess.run(
        [sys.executable, "-c", _RUNNER, kind, str(path), json.dumps(allowed or [])],
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
        cwd=path.parent,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def refused(kind: str, path: Path, *phrases: str) -> str:
    """Load ``path`` in its own process: one SceneFileError naming the file and each of
    ``phrases``, within the time and memory bounds, never the secret."""
    out = load_in_process(kind, path)
    assert out["type"] == "SceneFileError", out
    assert out["peak_kb"] < PEAK_RSS_LIMIT_KB, out
    message = out["error"]
    assert str(path) in message and SECRET not in message, message
    for phrase in phrases:
        assert phrase in message, message
    return message


def triangle_doc(buffer_uri: str | None = None, **parts: object) -> dict:
    """A one-triangle glTF whose buffer is ``buffer_uri`` (else embedded)."""
    data = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    uri = buffer_uri or "data:application/octet-stream;base64," + base64.b64encode(data).decode()
    doc: dict = {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "buffers": [{"byteLength": 36, "uri": uri}],
    }
    doc.update(parts)
    return doc


@pytest.fixture
def tree(tmp_path: Path) -> dict[str, Path]:
    """A scene folder, and beside it (outside) a secret file and a FIFO."""
    scene_dir = tmp_path / "scene"
    outside = tmp_path / "outside"
    scene_dir.mkdir()
    outside.mkdir()
    secret = outside / "secret.bin"
    secret.write_bytes((SECRET * 8).encode()[:36])
    fifo = outside / "pipe.bin"
    os.mkfifo(fifo)
    return {"dir": scene_dir, "outside": outside, "secret": secret, "fifo": fifo}


def write_gltf(folder: Path, doc: dict, name: str = "scene.gltf") -> Path:
    path = folder / name
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize(
    "spelling",
    [
        "../outside/pipe.bin",
        "%2e%2e/outside/pipe.bin",
        "%2E%2E%2Foutside%2Fpipe.bin",
        "sub/../../outside/pipe.bin",
        "ABSOLUTE",
    ],
)
def test_buffer_uris_outside_the_folder_are_refused_unopened(tree, spelling) -> None:
    """Every spelling of ../ and an absolute path; the target is a FIFO outside, so a
    loader that opened it would hang past the timeout."""
    uri = str(tree["fifo"]) if spelling == "ABSOLUTE" else spelling
    path = write_gltf(tree["dir"], triangle_doc(uri))
    refused("gltf", path, "buffer 0", "outside the scene file's folder", "--allow-path")


def test_the_error_does_not_say_whether_an_outside_file_exists(tree) -> None:
    there = refused("gltf", write_gltf(tree["dir"], triangle_doc("../outside/secret.bin")))
    absent = refused("gltf", write_gltf(tree["dir"], triangle_doc("../outside/none.bin")))
    assert there.replace("secret", "none") == absent


def test_a_symlink_out_of_the_folder_is_refused(tree) -> None:
    (tree["dir"] / "link.bin").symlink_to(tree["secret"])
    path = write_gltf(tree["dir"], triangle_doc("link.bin"))
    refused("gltf", path, "outside the scene file's folder", "symbolic link")


@pytest.mark.parametrize(
    "uri",
    ["/proc/self/environ", "/etc/passwd", "/dev/zero", "file:///etc/passwd", "http://127.0.0.1/b"],
)
def test_system_files_and_urls_are_refused(tree, uri) -> None:
    path = write_gltf(tree["dir"], triangle_doc(uri))
    message = refused("gltf", path, "buffer 0")
    assert "outside the scene file's folder" in message or "is a URL" in message


def test_image_uris_follow_the_same_rule(tree) -> None:
    doc = triangle_doc(
        images=[{"uri": "../outside/pipe.bin"}],
        textures=[{"source": 0}],
        materials=[{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
    )
    doc["meshes"][0]["primitives"][0]["material"] = 0
    refused("gltf", write_gltf(tree["dir"], doc), "image 0", "outside the scene file's folder")


def test_a_fifo_inside_the_folder_is_refused_not_waited_on(tree) -> None:
    os.mkfifo(tree["dir"] / "buffer.bin")
    path = write_gltf(tree["dir"], triangle_doc("buffer.bin"))
    refused("gltf", path, "buffer 0", "not a regular file")


def test_allowed_folders_widen_the_rule(tree) -> None:
    """The trusted use: ``allowed=[folder]`` lets the file read a buffer there."""
    data = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    (tree["outside"] / "tri.bin").write_bytes(data)
    path = write_gltf(tree["dir"], triangle_doc("../outside/tri.bin"))
    assert load_in_process("gltf", path, [str(tree["outside"])])["error"] is None
    refused("gltf", path, "outside the scene file's folder")


def test_an_accessor_without_a_buffer_view_is_bounded(tree) -> None:
    """count 2^31 of VEC3 floats: 24 GiB of zeros declared by a few hundred bytes."""
    doc = triangle_doc()
    doc["accessors"][0] = {"componentType": 5126, "count": 2**31, "type": "VEC3"}
    refused("gltf", write_gltf(tree["dir"], doc), "accessor 0", "over the limit")


def test_a_hierarchy_of_two_to_the_forty_paths_is_bounded(tree) -> None:
    """40 nodes each listing the next twice: the walk stops at the placement limit."""
    nodes = [{"children": [k + 1, k + 1]} for k in range(40)] + [{"mesh": 0}]
    doc = triangle_doc(nodes=nodes)
    refused("gltf", write_gltf(tree["dir"], doc), "places more than")


def png_header(width: int, height: int, depth: int = 8, color_type: int = 6) -> bytes:
    """A PNG whose IHDR declares ``width`` × ``height`` and whose data is one tiny block."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    ihdr = struct.pack(">IIBBBBB", width, height, depth, color_type, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(b"\0" * 64))
        + chunk(b"IEND", b"")
    )


@pytest.mark.parametrize(("depth", "side"), [(8, 100_000), (16, 60_000)])
def test_an_image_that_declares_too_many_pixels_is_refused_before_decoding(
    tree, depth, side
) -> None:
    (tree["dir"] / "bomb.png").write_bytes(png_header(side, side, depth))
    doc = triangle_doc(
        images=[{"uri": "bomb.png"}],
        textures=[{"source": 0}],
        materials=[{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
    )
    doc["meshes"][0]["primitives"][0]["material"] = 0
    refused("gltf", write_gltf(tree["dir"], doc), "image 0", f"{side}x{side}", "16384")


def test_json_nested_a_hundred_thousand_deep_is_refused(tree) -> None:
    path = tree["dir"] / "deep.gltf"
    path.write_text(
        '{"asset": {"version": "2.0"}, "extras": ' + "[" * 100_000 + "]" * 100_000 + "}"
    )
    refused("gltf", path, "nested deeper than 64")


def write_toml(folder: Path, text: str, name: str = "scene.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


SPHERE = '[[objects]]\nshape = "sphere"\n'


def test_toml_nested_a_hundred_thousand_deep_is_refused(tree) -> None:
    path = write_toml(tree["dir"], "x = " + "[" * 100_000 + "]" * 100_000 + "\n" + SPHERE)
    refused("toml", path, "not valid TOML")


def test_a_five_thousand_digit_integer_is_refused_naming_the_file(tree) -> None:
    path = write_toml(tree["dir"], "ambient = " + "9" * 5000 + "\n" + SPHERE)
    refused("toml", path, "not valid TOML")


@pytest.mark.parametrize("spelling", ["../outside/pipe.bin", "ABSOLUTE"])
def test_toml_file_paths_outside_the_folder_are_refused(tree, spelling) -> None:
    target = str(tree["fifo"]) if spelling == "ABSOLUTE" else spelling
    for key, text in (
        ("objects[0].path", f'[[objects]]\nshape = "obj"\npath = "{target}"\n'),
        ("textures.t.file", f'[textures.t]\nfile = "{target}"\n' + SPHERE),
        (
            "environment.file",
            f'[environment]\ntype = "equirect"\nfile = "{target}"\n' + SPHERE,
        ),
    ):
        refused("toml", write_toml(tree["dir"], text), key, "outside the scene file's folder")


def test_a_npy_header_declaring_sixteen_tebibytes_is_refused(tree) -> None:
    header = {"descr": "<f4", "fortran_order": False, "shape": (1 << 20, 1 << 20, 4)}
    text = repr(header).encode()
    text += b" " * (63 - (len(text) + 10) % 64) + b"\n"
    npy = b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text + b"\0" * 64
    (tree["dir"] / "sky.npy").write_bytes(npy)
    path = write_toml(tree["dir"], '[environment]\ntype = "equirect"\nfile = "sky.npy"\n' + SPHERE)
    refused("toml", path, "environment.file", "declares a", "holds 64 bytes")


def test_a_gltf_included_from_toml_reads_under_the_toml_files_rule(tree) -> None:
    """An include one folder down may not climb out of the TOML file's folder either."""
    sub = tree["dir"] / "models"
    sub.mkdir()
    write_gltf(sub, triangle_doc("../../outside/pipe.bin"), "m.gltf")
    text = '[[objects]]\nshape = "gltf"\npath = "models/m.gltf"\n'
    refused("toml", write_toml(tree["dir"], text), "objects[0].path", "outside")


def test_procedural_textures_are_capped_and_the_largest_fits_the_bound(tree) -> None:
    """A 16384² checker asked for 12 GiB of numpy temporaries (found by the fuzzer); the
    cap is 4096 texels, and the costliest texture of that size, a brick normal map, loads
    within the memory bound."""
    text = "[textures.t]\nchecker = { size = 16384 }\n" + SPHERE
    refused("toml", write_toml(tree["dir"], text), "textures.t.checker.size", "1..4096")
    text = (
        "[textures.b]\nbrick_normals = { size = 4096 }\n"
        '[materials.m]\nnormal_texture = "b"\n'
        '[[objects]]\nshape = "sphere"\nmaterial = "m"\n'
    )
    out = load_in_process("toml", write_toml(tree["dir"], text))
    assert out["error"] is None, out
    assert out["peak_kb"] < PEAK_RSS_LIMIT_KB, out


def test_many_empty_morph_targets_are_refused_before_their_deltas(tree) -> None:
    """100,000 targets ``{}`` on 30,000 vertices: 65 GB of zero deltas declared by 300 KB."""
    doc = triangle_doc()
    doc["accessors"][0] = {"componentType": 5126, "count": 30_000, "type": "VEC3"}
    doc["meshes"][0]["primitives"][0]["targets"] = [{}] * 100_000
    refused("gltf", write_gltf(tree["dir"], doc), "morph targets", "over the limit")


def test_a_deformed_mesh_on_many_nodes_counts_each_copy(tree, monkeypatch) -> None:
    """A morphed mesh is read once per node that draws it (each has its own pose), so one
    mesh on many nodes counts against the load's total each time (the limit lowered here
    to what a few copies take)."""
    from vkrender.io import gltf, gltf_accessors

    doc = triangle_doc()
    doc["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": 0}]
    doc["nodes"] = [{"children": list(range(1, 201))}] + [{"mesh": 0}] * 200
    path = write_gltf(tree["dir"], doc)
    assert len(gltf.load(path).scene.instances) == 200
    monkeypatch.setattr(gltf_accessors, "MAX_DECODED_BYTES", 20_000)
    with pytest.raises(SceneFileError, match=r"scene\.gltf: .*over the limit of 20000"):
        gltf.load(path)


def test_an_hdr_environment_declaring_ten_billion_pixels_is_refused(tree) -> None:
    """A Radiance header of 100000 × 100000 and a few run-length rows: the side is checked
    before the pixels are allocated."""
    row = b"\x02\x02\x01\x00" + (b"\xff\x00\xff\x00\x01\x00" + b"\xff\x80" * 3) * 4
    (tree["dir"] / "big.hdr").write_bytes(
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100000 +X 100000\n" + row * 4
    )
    path = write_toml(tree["dir"], '[environment]\ntype = "equirect"\nfile = "big.hdr"\n')
    refused("toml", path, "environment.file", "100000x100000", "16384 pixels a side")
