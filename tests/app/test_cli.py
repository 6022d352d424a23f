"""The ``vkrender`` command renders a picture a person would recognise as lit spheres."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from vkrender import default_scene

ROOT = Path(__file__).resolve().parents[2]


def test_render_writes_png_of_lit_spheres(tmp_path):
    out = tmp_path / "render.png"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "vkrender",
            "render",
            "--out",
            str(out),
            "--width",
            "320",
            "--height",
            "180",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr
    assert str(out.resolve()) in proc.stdout
    img = np.asarray(Image.open(out))
    assert img.shape == (180, 320, 4)
    # The spheres: lit (bright, coloured) pixels exist, and the red sphere is red.
    rgb = img[..., :3].astype(int)
    assert (rgb.max(axis=2) > 200).sum() > 50
    scene, camera = default_scene()
    red = scene.instances[1]
    centre = red.transform[:3, 3]
    clip = camera.view_projection(320 / 180) @ np.r_[centre, 1.0]
    x = int((clip[0] / clip[3] + 1) / 2 * 320)
    y = int((clip[1] / clip[3] + 1) / 2 * 180)
    r, g, b = rgb[y, x]
    assert r > 2 * g and r > 2 * b, (r, g, b)


def test_the_default_scene_renders_deferred_with_gtao(tmp_path):
    """The shipped default scene asks for deferred frames with GTAO ([render] in
    scenes/default.toml): `vkrender render` writes, byte for byte, the library's frame with
    `AO("gtao")`; `--ao none` the deferred frame without it; `--technique forward` the
    forward frame, and so does `--msaa 4` (only forward multisamples), saying so (a scene
    file's AO applies to its deferred frames only)."""
    from vkrender import AO, Renderer

    scene, camera = default_scene()
    with Renderer(96, 64, ambient_occlusion=AO("gtao"), validation=True) as occluded:
        want_ao = occluded.render(scene, camera, technique="deferred").color
    with Renderer(96, 64, validation=True) as plain:
        want_plain = plain.render(scene, camera, technique="deferred").color
        want_forward = plain.render(scene, camera, technique="forward").color
    with Renderer(96, 64, msaa=4, validation=True) as multisampled:
        want_msaa = multisampled.render(scene, camera, technique="forward").color
    assert not np.array_equal(want_ao, want_plain)  # the AO darkens something
    runs = (
        ([], want_ao, ""),
        (["--ao", "none"], want_plain, ""),
        (["--technique", "forward"], want_forward, ""),
        (
            ["--msaa", "4"],
            want_msaa,
            "note: --msaa 4 renders forward (the scene asks for deferred)",
        ),
    )
    for k, (extra, want, note) in enumerate(runs):
        out = tmp_path / f"render{k}.png"
        proc = vkrender_cli("render", "-o", str(out), "--width", "96", "--height", "64", *extra)
        assert proc.returncode == 0, proc.stderr
        assert proc.stderr.strip() == note, extra
        assert np.array_equal(np.asarray(Image.open(out)), want), extra


def test_info_names_the_device():
    proc = subprocess.run(
        [sys.executable, "-m", "vkrender", "info"],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    assert proc.returncode == 0 and "llvmpipe" in proc.stdout


def vkrender_cli(*args: str, timeout: int = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "vkrender", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
    )


@pytest.fixture(scope="module")
def spot_glb(tmp_path_factory):
    from vkrender.io import gltf_assets

    return gltf_assets.textured_spot(tmp_path_factory.mktemp("cli") / "spot.glb")


@pytest.mark.parametrize("camera", [None, 1])
def test_render_gltf_scene_as_the_library_does(tmp_path, renderer, spot_glb, camera):
    """`vkrender render FILE.glb -o out.png [--camera N]` writes the frame the library
    renders from the same file and camera, byte for byte."""
    from vkrender.io import gltf

    out = tmp_path / "spot.png"
    extra = [] if camera is None else ["--camera", str(camera)]
    proc = vkrender_cli("render", str(spot_glb), "-o", str(out), "--width", "96",
                        "--height", "64", *extra)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert str(out.resolve()) in proc.stdout and proc.stderr == ""
    loaded = gltf.load(spot_glb)
    want = renderer(96, 64).render(loaded.scene, loaded.camera(camera)).color
    assert np.array_equal(np.asarray(Image.open(out)), want)


@pytest.mark.parametrize("technique, shading", [("deferred", "phong"), ("forward", "gouraud")])
def test_render_toml_scene_takes_its_technique(tmp_path, renderer, technique, shading):
    """A .toml SCENE renders with the technique and shading it names: the PNG equals the
    library's frame of that scene with them."""
    from vkrender.io import scene_file

    scene = tmp_path / "s.toml"
    scene.write_text(
        f'technique = "{technique}"\nshading = "{shading}"\n'
        "[camera]\neye = [0.0, 2.0, 5.0]\ntarget = [0.0, 0.5, 0.0]\n"
        '[[objects]]\nshape = "sphere"\nsegments = 16\nrings = 8\n'
        '[[objects]]\nshape = "plane"\nsize = 6.0\n'
        '[[lights]]\ntype = "point"\nposition = [1.0, 3.0, 2.0]\nintensity = 6.0\n'
    )
    out = tmp_path / "s.png"
    proc = vkrender_cli("render", str(scene), "--out", str(out), "--width", "96", "--height", "64")
    assert proc.returncode == 0, proc.stderr
    assert f"{technique}, {shading} shading" in proc.stdout
    sf = scene_file.load(scene)
    want = renderer(96, 64).render(sf.scene, sf.camera, technique=technique, shading=shading)
    assert np.array_equal(np.asarray(Image.open(out)), want.color)
    other = renderer(96, 64).render(sf.scene, sf.camera, technique="forward", shading="flat")
    assert not np.array_equal(want.color, other.color)  # the choice shows in the image


def test_render_builtin_name_is_the_shipped_default_file(tmp_path):
    """`render default` renders the shipped file as its [render] table asks."""
    from vkrender import AO, Renderer
    from vkrender.io import scene_file

    out = tmp_path / "d.png"
    proc = vkrender_cli("render", "default", "-o", str(out), "--width", "96", "--height", "64")
    assert proc.returncode == 0, proc.stderr
    shipped = scene_file.load(ROOT / "vkrender" / "scenes" / "default.toml")
    method = shipped.settings.ambient_occlusion
    assert method is not None
    with Renderer(96, 64, ambient_occlusion=AO(method), validation=True) as r:
        want = r.render(shipped.scene, shipped.camera, shipped.options).color
    assert np.array_equal(np.asarray(Image.open(out)), want)


def _broken_inputs(folder: Path, spot: Path) -> list[tuple[list[str], str]]:
    data = spot.read_bytes()
    (folder / "cut.glb").write_bytes(data[: len(data) // 2])
    doc = {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "buffers": [{"byteLength": 36, "uri": "missing.bin"}],
    }
    (folder / "nobuf.gltf").write_text(json.dumps(doc))
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + "A" * 48
    doc["images"] = [{"uri": "missing.png"}]
    doc["textures"] = [{"source": 0}]
    doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
    doc["meshes"][0]["primitives"][0]["material"] = 0
    (folder / "notex.gltf").write_text(json.dumps(doc))
    (folder / "typo.toml").write_text('[[objects]]\nshape = "cube"\nsclae = 2.0\n')
    (folder / "type.toml").write_text('[[objects]]\nshape = "cube"\nscale = "big"\n')
    (folder / "empty.toml").write_text("ambient = [0.1, 0.1, 0.1]\n")
    doc = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{}]}
    (folder / "empty.gltf").write_text(json.dumps(doc))
    return [
        (["cut.glb"], "cut.glb: truncated .glb"),
        (["nobuf.gltf"], "nobuf.gltf: buffer 0: file 'missing.bin' not found"),
        (["notex.gltf"], "notex.gltf: image 0: file 'missing.png' not found"),
        (["typo.toml"], "typo.toml: objects[0].sclae: unknown key; expected one of shape"),
        (["type.toml"], "type.toml: objects[0].scale: expected a number or an array of 3"),
        (["empty.toml"], "empty.toml: no geometry"),
        (["empty.gltf"], "empty.gltf: no geometry"),
        ([str(spot), "--camera", "7"], "camera 7 asked for, the file has cameras 0..1"),
        (["scene.stl"], "neither a .gltf, .glb, .obj or .toml file nor a built-in scene"),
    ]


def test_broken_scenes_one_line_exit_2_no_traceback(tmp_path, spot_glb):
    """Each broken input: exit status 2, one stderr line naming the file and the problem,
    no traceback, no image written."""
    for argv, problem in _broken_inputs(tmp_path, spot_glb):
        path = argv[0] if "/" in argv[0] else str(tmp_path / argv[0])
        out = tmp_path / "never.png"
        proc = vkrender_cli("render", path, *argv[1:], "-o", str(out), timeout=60)
        assert proc.returncode == 2, (argv, proc.stderr)
        lines = proc.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith("vkrender: error: "), proc.stderr
        assert problem in lines[0], (problem, lines[0])
        assert "Traceback" not in proc.stderr and not out.exists()


def test_render_help_names_scene_and_camera():
    proc = vkrender_cli("render", "--help")
    assert proc.returncode == 0
    for word in ("SCENE", ".gltf, .glb, .obj or .toml", "--camera N", "-o OUT, --out OUT"):
        assert word in proc.stdout, word


def test_gallery_renders_the_gltf_assets(tmp_path, renderer):
    """`vkrender gallery --sheet assets` writes the assets script's files and a sheet of
    them (the whole gallery's other sheets: tests/techniques/test_brdf.py): each cell is the
    library's render of that file from its own camera, byte for byte."""
    from vkrender.app import gallery
    from vkrender.io import gltf

    out, size = tmp_path / "g", 40
    proc = vkrender_cli("gallery", "--out", str(out), "--size", str(size), "--sheet", "assets")
    assert proc.returncode == 0, proc.stderr
    assert str((out / "assets.png").resolve()) in proc.stdout
    assert sorted(p.name for p in out.glob("*.png")) == ["assets.png"]  # only that sheet
    assets = sorted((out / "assets").glob("*.glb"))
    order = [  # write_all's order
        "textured_spot.glb", "nested_hierarchy.glb", "vertex_colored.glb", "animated_boxes.glb",
        "morphing_plane.glb", "skinned_column.glb", "points_and_lines.glb",
    ]  # fmt: skip
    assert [p.name for p in assets] == sorted(order)
    assert sorted(p.name for p in (out / "assets").glob("*.gltf")) == [
        "nested_hierarchy.gltf",
        "textured_spot.gltf",
    ]
    cell = gallery.ASSET_SCALE * size
    sheet = np.asarray(Image.open(out / "assets.png").convert("RGB"))
    assert sheet.shape == (cell + gallery.ASSET_LABEL, len(order) * cell, 3)
    for k, name in enumerate(order):
        loaded = gltf.load(out / "assets" / name)
        want = renderer(cell, cell).render(loaded.scene, loaded.camera()).color[..., :3]
        assert np.array_equal(sheet[:cell, k * cell : (k + 1) * cell], want), name
        label = sheet[cell:, k * cell : (k + 1) * cell]
        assert label.max() > 150  # the file name, light on dark


def test_toml_camera_option_takes_the_included_gltfs_camera(tmp_path, renderer, spot_glb):
    """`render scene.toml --camera N`: camera N of the scene file's first glTF object, moved
    with the object. The file moves the glTF (its geometry, lights and so its cameras) by 5
    along x, so the image equals the glTF's own through that camera, within 1 LSB for the
    rounding of the moved coordinates; the file's [camera] is overridden."""
    from vkrender.io import gltf, scene_file

    scene = tmp_path / "moved.toml"
    shutil.copy(spot_glb, tmp_path / "spot.glb")  # a scene file reads inside its own folder
    scene.write_text(
        "[camera]\neye = [0.0, 9.0, 9.0]\ntarget = [0.0, 0.0, 0.0]\n"
        '[[objects]]\nshape = "gltf"\npath = "spot.glb"\ntranslate = [5.0, 0.0, 0.0]\n'
    )
    size = ["--width", "96", "--height", "64"]
    allowed = [spot_glb.parent]  # the shared asset lies outside the scene file's folder
    for camera in ("0", "1"):
        out, direct = tmp_path / f"moved{camera}.png", tmp_path / f"direct{camera}.png"
        proc = vkrender_cli(
            "render", str(scene), "-o", str(out), "--camera", camera, *size,
            "--allow-path", str(spot_glb.parent),
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        proc = vkrender_cli("render", str(spot_glb), "-o", str(direct), "--camera", camera, *size)
        assert proc.returncode == 0, proc.stderr
        moved = np.asarray(Image.open(out)).astype(int)
        sf = scene_file.load(scene, gltf_camera=int(camera), allowed=allowed)
        want = renderer(96, 64).render(sf.scene, sf.camera).color
        assert np.array_equal(moved, want)
        own = gltf.load(spot_glb).camera(int(camera))
        assert np.allclose(sf.camera.eye, np.asarray(own.eye) + (5.0, 0.0, 0.0))
        diff = np.abs(moved - np.asarray(Image.open(direct)).astype(int))
        assert diff.max() <= 1, (camera, diff.max())  # measured: byte-identical
    file_camera = scene_file.load(scene, allowed=allowed).camera  # the file's [camera]
    assert np.allclose(file_camera.eye, (0.0, 9.0, 9.0))


def test_toml_camera_option_without_a_gltf_is_one_line(tmp_path):
    scene = tmp_path / "plain.toml"
    scene.write_text('[[objects]]\nshape = "cube"\n')
    proc = vkrender_cli("render", str(scene), "-o", str(tmp_path / "x.png"), "--camera", "0")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert (
        len(lines) == 1 and "plain.toml: gltf_camera = 0: no [[objects]] of shape gltf" in lines[0]
    )
    assert not (tmp_path / "x.png").exists()


def test_render_tone_options(tmp_path, spot_glb):
    """--tonemap / --exposure reach the renderer (the PNG is the library's render with
    them, and differs from the default clamp); a bad curve or EV is one error line."""
    from vkrender.io import gltf
    from vkrender.renderer import Renderer

    out = tmp_path / "t.png"
    proc = vkrender_cli("render", str(spot_glb), "-o", str(out), "--width", "64", "--height",
                        "48", "--tonemap", "reinhard", "--exposure", "2")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    loaded = gltf.load(spot_glb)
    with Renderer(64, 48, tonemap="reinhard", exposure=2.0) as r:
        want = r.render(loaded.scene, loaded.camera(0)).color
    with Renderer(64, 48) as r:
        clamped = r.render(loaded.scene, loaded.camera(0)).color
    got = np.asarray(Image.open(out))
    assert np.array_equal(got, want) and not np.array_equal(got, clamped)
    for extra, words in ((["--tonemap", "filmic"], "invalid choice: 'filmic'"),
                         (["--exposure", "nan"], "exposure must be a finite EV")):  # fmt: skip
        proc = vkrender_cli("render", str(spot_glb), "-o", str(tmp_path / "x.png"), *extra)
        assert proc.returncode == 2 and words in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
        assert not (tmp_path / "x.png").exists()


def test_render_msaa_option(tmp_path, spot_glb):
    """--msaa N reaches the renderer (the PNG is the library's multisampled render, and
    differs from the one-sample one); an unknown count, deferred or --cubemap with it is
    one error line, before anything is written."""
    from vkrender.io import gltf
    from vkrender.renderer import Renderer

    out = tmp_path / "aa.png"
    proc = vkrender_cli("render", str(spot_glb), "-o", str(out), "--width", "64", "--height",
                        "48", "--msaa", "4")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    loaded = gltf.load(spot_glb)
    with Renderer(64, 48, msaa=4) as r:
        want = r.render(loaded.scene, loaded.camera(0)).color
    with Renderer(64, 48) as r:
        single = r.render(loaded.scene, loaded.camera(0)).color
    got = np.asarray(Image.open(out))
    assert np.array_equal(got, want) and not np.array_equal(got, single)
    refused = (
        (["--msaa", "3"], "invalid choice: 3"),
        (["--msaa", "4", "--technique", "deferred"], "anti-aliases the forward technique only"),
        (["--msaa", "4", "--cubemap"], "cube maps (--cubemap) are not"),
    )
    for extra, words in refused:
        proc = vkrender_cli("render", str(spot_glb), "-o", str(tmp_path / "x.png"), *extra)
        assert proc.returncode == 2 and words in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
        assert not (tmp_path / "x.png").exists()
