"""The wheel works on its own: built, installed into a new venv, used from outside the tree.

Also the first-use compile of a wheel built without glslangValidator (its shaders go to a
per-user cache) and the error that names the missing Debian package.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from vkrender import AO, Renderer, ShaderError, default_scene, package_data
from vkrender.gpu import shaders

ROOT = Path(__file__).resolve().parents[2]
_NOT_SOURCES = shutil.ignore_patterns(
    ".git",
    ".venv",
    ".make",
    "out",
    "build",
    "dist",
    "*.egg-info",
    "__pycache__",
    ".pytest_cache",
    ".mypy_cache",
    ".ruff_cache",
    "*.spv",
    "*.d",
    "*.log",
)
_PROBE = """
import sys
import numpy as np
import vkrender
from vkrender import package_data
from vkrender.gpu.device import PROCESS_LOG
assert package_data.installed(), "the installed package does not carry its shaders"
for folder in (package_data.glsl_dir(), package_data.spirv_dir(), vkrender.__file__):
    assert "site-packages" in str(folder), folder
from pathlib import Path
from vkrender import colorimetry
from vkrender.io import scene_file
assert colorimetry.cmf_table("1964")[1].shape == (471, 3)  # the CIE tables are package data
scene, camera = vkrender.default_scene()
shipped = scene_file.load(Path(vkrender.__file__).parent / "scenes" / "default.toml")
with vkrender.Renderer(64, 48, validation=True) as r:
    frame = r.render(scene, camera)
    assert np.array_equal(r.render(shipped.scene, shipped.camera).color, frame.color)
assert not PROCESS_LOG.messages, PROCESS_LOG.messages
np.save(sys.argv[1], frame.color)
print(vkrender.__version__)
"""


def _clean_env() -> dict[str, str]:
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("VKRENDER_GLSL", "VKRENDER_SPIRV", "PYTHON", "VIRTUAL_ENV"))
    }
    env["VKRENDER_VALIDATION"] = "1"
    return env


def _run(cmd: list[str], cwd: Path, timeout: int = 300) -> subprocess.CompletedProcess:
    proc = subprocess.run(
        cmd, cwd=cwd, env=_clean_env(), capture_output=True, text=True, timeout=timeout
    )
    assert proc.returncode == 0, f"{' '.join(cmd)} failed:\n{proc.stdout}\n{proc.stderr}"
    return proc


def test_wheel_installs_and_renders_outside_the_source_tree(tmp_path, renderer):
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=_NOT_SOURCES)
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "-q",
            "-w",
            str(tmp_path / "dist"),
            str(src),
        ],
        cwd=tmp_path,
    )
    wheel = next((tmp_path / "dist").glob("vkrender-*.whl"))
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], cwd=tmp_path)
    _run([str(venv / "bin" / "python"), "-m", "pip", "install", "-q", str(wheel)], cwd=tmp_path)
    shutil.rmtree(src)  # nothing of the source tree is left to read

    work = tmp_path / "elsewhere"
    work.mkdir()
    probe = work / "probe.py"
    probe.write_text(_PROBE)
    out = _run([str(venv / "bin" / "python"), str(probe), str(work / "color.npy")], cwd=work)
    assert out.stdout.strip() == package_data.package_version()
    scene, camera = default_scene()
    expected = renderer(64, 48).render(scene, camera).color
    np.testing.assert_array_equal(np.load(work / "color.npy"), expected)

    cli = _run(
        [
            str(venv / "bin" / "vkrender"),
            "render",
            "--out",
            str(work / "cli.png"),
            "--width",
            "64",
            "--height",
            "48",
        ],
        cwd=work,
    )
    assert str(work / "cli.png") in cli.stdout
    # The command renders the default scene as scenes/default.toml's [render] asks: deferred,
    # with GTAO (so the AO shaders ship too).
    with Renderer(64, 48, ambient_occlusion=AO("gtao"), validation=True) as occluded:
        as_shipped = occluded.render(scene, camera, technique="deferred").color
    np.testing.assert_array_equal(np.asarray(Image.open(work / "cli.png")), as_shipped)


def test_wheel_without_spirv_compiles_on_first_use(monkeypatch, tmp_path):
    if shutil.which("glslangValidator") is None:
        pytest.fail("glslangValidator missing: make test installs glslang-tools")
    monkeypatch.setattr(package_data, "installed", lambda: True)
    monkeypatch.setattr(shaders, "SPIRV_DIR", tmp_path / "shipped-none")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    code = shaders.load_spirv("forward.frag")
    cached = list((tmp_path / "cache" / "vkrender").glob("*/spirv/forward.frag.spv"))
    assert len(cached) == 1 and cached[0].read_bytes() == code
    assert (
        shaders.reflect(code).stage
        == shaders.reflect((ROOT / "spirv" / "forward.frag.spv").read_bytes()).stage
    )
    assert shaders.load_spirv("forward.frag") == code  # second use reads the cache


def test_wheel_without_spirv_or_compiler_names_the_package(monkeypatch, tmp_path):
    monkeypatch.setattr(package_data, "installed", lambda: True)
    monkeypatch.setattr(shaders, "SPIRV_DIR", tmp_path / "shipped-none")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(shaders.shutil, "which", lambda name: None)
    with pytest.raises(ShaderError, match="glslang-tools"):
        shaders.load_spirv("forward.vert")
