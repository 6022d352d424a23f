"""Build step that puts the shaders inside the package (metadata lives in pyproject.toml).

A wheel must carry everything vkrender reads at run time, so ``build_py`` copies ``glsl/``
to ``vkrender/data/glsl`` and compiles every stage with glslangValidator into
``vkrender/data/spirv`` (the same flags as the Makefile). Without glslangValidator the wheel
ships GLSL only and vkrender compiles each stage on first use (`vkrender.package_data`).
An editable install keeps using the checkout's ``glsl/`` and ``spirv/``.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
STAGE_SUFFIXES = (".vert", ".frag", ".geom", ".comp")


def _target_env() -> str:
    """The SPIR-V target environment, declared once in vkrender/gpu/shaders.py."""
    text = (HERE / "vkrender" / "gpu" / "shaders.py").read_text()
    match = re.search(r'^TARGET_ENV = "([^"]+)"', text, re.MULTILINE)
    if match is None:
        raise RuntimeError("vkrender/gpu/shaders.py: TARGET_ENV not found")
    return match.group(1)


class BuildWithShaders(build_py):
    """build_py, then GLSL sources and their SPIR-V as package data."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return
        data = Path(self.build_lib) / "vkrender" / "data"
        glsl, spirv = data / "glsl", data / "spirv"
        shutil.rmtree(data, ignore_errors=True)
        shutil.copytree(HERE / "glsl", glsl)
        exe = shutil.which("glslangValidator")
        if exe is None:
            self.warn(
                "glslangValidator not found (Debian package glslang-tools): the wheel "
                "ships GLSL only and compiles it on first use"
            )
            return
        spirv.mkdir(parents=True)
        for stage in sorted(glsl.iterdir()):
            if stage.suffix not in STAGE_SUFFIXES:
                continue
            proc = subprocess.run(
                [
                    exe,
                    "-V",
                    "--target-env",
                    _target_env(),
                    f"-I{glsl}",
                    "-o",
                    str(spirv / f"{stage.name}.spv"),
                    str(stage),
                ],
                capture_output=True,
                text=True,
            )
            if proc.returncode != 0:
                raise RuntimeError(
                    f"glsl/{stage.name}: GLSL compile failed:\n{proc.stdout}{proc.stderr}"
                )


setup(cmdclass={"build_py": BuildWithShaders})
