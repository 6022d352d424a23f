"""Bad input fails with a clear error that names the input and the problem."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vkrender import Camera, Material, PointLight, Scene, ShaderError, uv_sphere
from vkrender.errors import NoDeviceError
from vkrender.gpu import shaders
from vkrender.gpu.device import Device

ROOT = Path(__file__).resolve().parents[2]


def test_glsl_compile_error_reports_file_and_line(tmp_path):
    src = tmp_path / "broken.frag"
    src.write_text(
        "#version 460\nlayout(location = 0) out vec4 o;\n"
        "void main() {\n    o = vec4(undeclared_thing);\n}\n"
    )
    with pytest.raises(ShaderError) as err:
        shaders.compile_glsl(src)
    msg = str(err.value)
    assert f"{src}:4:" in msg and "undeclared_thing" in msg


def test_glsl_error_in_an_include_names_the_included_file(tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "bad.glsl").write_text("float f(float x) {\n    return y;\n}\n")
    src = tmp_path / "uses.comp"
    src.write_text(
        "#version 460\n#extension GL_GOOGLE_include_directive : require\n"
        '#include "lib/bad.glsl"\nlayout(local_size_x = 1) in;\nvoid main() {}\n'
    )
    with pytest.raises(ShaderError) as err:
        shaders.compile_glsl(src)
    assert "bad.glsl:2:" in str(err.value) and "'y'" in str(err.value)


def test_compile_glsl_builds_valid_spirv():
    code = shaders.compile_glsl(ROOT / "glsl" / "forward.frag")
    r = shaders.reflect(code)
    assert code[:4] == b"\x03\x02\x23\x07"
    assert {(b.set, b.binding) for b in r.bindings} == {
        (0, 0),
        (0, 1),
        (0, 2),
        (0, 3),
        (0, 13),
        (0, 14),
        (0, 19),
        (0, 20),
        (0, 21),
        (0, 22),
    }
    baked = {f"baked_{k}_{f}" for k in range(32) for f in range(16)}
    assert (
        set(r.spec_ids)
        == {
            "SHADING",
            "ENCODE_SRGB",
            "TONEMAP",
            "EXPOSURE_SCALE",
            "BRDF_MODEL_MASK",
            "LIGHT_FEATURES",
            "CONST_SHININESS",
            "BAKED_LIGHTS",
            "SHADOWS",
            "SHADOW_SIZE",
            "SHADOW_PLANES",
            "SHADOW_CENTER_X",
            "SHADOW_CENTER_Y",
            "SHADOW_CENTER_Z",
            "SHADOW_RADIUS",
            "IBL",
            "IBL_LEVELS",
            "SHARED_MATERIAL",
            "FOG",
            *(f"FOG_{k}" for k in ("DENSITY", "FALLOFF", "HEIGHT", "G")),
            *(f"FOG_ALBEDO_{c}" for c in "RGB"),
            *(f"FOG_SUN_E_{c}" for c in "RGB"),
            *(f"FOG_SUN_{c}" for c in "XYZ"),
            *(
                f"shared_{k}"
                for k in (
                    "f0_r",
                    "f0_g",
                    "f0_b",
                    "shininess",
                    "roughness",
                    "metallic",
                    "model",
                    "anisotropy",
                )
            ),
        }
        | baked
    )
    assert r.spec_ids["baked_3_5"] == 64 + 16 * 3 + 5


def test_missing_spirv_says_to_run_make(monkeypatch, tmp_path):
    monkeypatch.setattr(shaders, "SPIRV_DIR", tmp_path)
    with pytest.raises(ShaderError, match="make shaders"):
        shaders.load_spirv("forward.vert")


def test_stale_spirv_is_refused(monkeypatch, tmp_path):
    """A .spv older than its GLSL (or an include) must not be used silently."""
    glsl = tmp_path / "glsl"
    spirv = tmp_path / "spirv"
    glsl.mkdir(), spirv.mkdir()
    (glsl / "a.comp").write_text("x")
    (spirv / "a.comp.spv").write_bytes(b"\0" * 8)
    os.utime(spirv / "a.comp.spv", (1_000_000, 1_000_000))
    monkeypatch.setattr(shaders, "GLSL_DIR", glsl)
    monkeypatch.setattr(shaders, "SPIRV_DIR", spirv)
    with pytest.raises(ShaderError, match="older than"):
        shaders.load_spirv("a.comp")


def _run_vkrender(args: list[str], **env: str) -> subprocess.CompletedProcess:
    full_env = {**os.environ, **env}
    return subprocess.run(
        [sys.executable, "-m", "vkrender", *args],
        capture_output=True,
        text=True,
        env=full_env,
        timeout=120,
        cwd=ROOT,
    )


def test_no_vulkan_device_names_the_package(tmp_path):
    """With no ICD the loader finds no device: the CLI says which Debian package to install."""
    missing = str(tmp_path / "no_such_icd.json")
    proc = _run_vkrender(
        ["info"], VK_ICD_FILENAMES=missing, VK_DRIVER_FILES=missing, VKRENDER_VALIDATION="0"
    )
    assert proc.returncode == 2, proc.stderr
    assert "mesa-vulkan-drivers" in proc.stderr and "no Vulkan device" in proc.stderr


def test_no_device_error_from_python(monkeypatch, tmp_path):
    missing = str(tmp_path / "none.json")
    monkeypatch.setenv("VK_ICD_FILENAMES", missing)
    monkeypatch.setenv("VK_DRIVER_FILES", missing)
    proc = subprocess.run(
        [sys.executable, "-c", "from vkrender.gpu.device import Device\nDevice(validation=False)"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert "NoDeviceError" in proc.stderr and "mesa-vulkan-drivers" in proc.stderr


def test_unknown_device_selector_lists_devices():
    with pytest.raises(NoDeviceError, match="available: 0: "):
        Device("no-such-gpu-anywhere", validation=False)


def test_bad_scene_inputs_name_the_field(renderer):
    with pytest.raises(ValueError, match="albedo"):
        Material(albedo=(2.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="shininess"):
        Material(shininess=-1)
    with pytest.raises(ValueError, match="transform"):
        Scene().add(uv_sphere(1.0, 8, 4), transform=np.eye(3))
    with pytest.raises(ValueError, match="range"):
        PointLight((0, 0, 0), range=0.0)
    r = renderer(32, 32)
    cam = Camera(eye=(0, 0, 3), target=(0, 0, 0))
    with pytest.raises(ValueError, match="no instances"):
        r.render(Scene(), cam)
    scene = Scene()
    scene.add(uv_sphere(1.0, 8, 4))
    with pytest.raises(ValueError, match="shading mode 'toon'"):
        r.render(scene, cam, shading="toon")


def test_bad_renderer_arguments():
    from vkrender.renderer import Renderer

    with pytest.raises(ValueError, match="render size"):
        Renderer(0, 10)
    with pytest.raises(ValueError, match="output format 'bc7'"):
        Renderer(8, 8, output_format="bc7")


def test_cli_reports_a_broken_obj(tmp_path):
    bad = tmp_path / "broken.obj"
    bad.write_text("v 0 0 0\nf 1 2 3 4 5\nthis is not obj\n")
    proc = _run_vkrender(
        [
            "render",
            "--obj",
            str(bad),
            "--out",
            str(tmp_path / "x.png"),
            "--width",
            "32",
            "--height",
            "32",
        ]
    )
    assert proc.returncode == 2
    assert str(bad) in proc.stderr
    missing = tmp_path / "missing.obj"
    proc = _run_vkrender(["render", "--obj", str(missing), "--out", str(tmp_path / "y.png")])
    assert proc.returncode == 2 and str(missing) in proc.stderr


def test_prepared_frame_outlives_its_renderer_safely():
    """Closing the Renderer first closes its open prepared frames; their own close() is then
    a no-op, and using them says so instead of touching freed Vulkan objects."""
    from vkrender import Renderer, default_scene

    scene, camera = default_scene()
    renderer = Renderer(32, 24)
    first = renderer.prepare(scene, camera)
    second = renderer.prepare(scene, camera, technique="deferred")
    first.run()
    first.close()
    first.close()  # twice is fine
    renderer.close()
    second.close()
    with pytest.raises(RuntimeError, match="closed"):
        second.run()
