"""Where the shaders vkrender ships are found: GLSL sources and their compiled SPIR-V.

An installed wheel carries both inside the package, as ``vkrender/data/glsl`` and
``vkrender/data/spirv`` (``setup.py`` copies ``glsl/`` and compiles it while the wheel is
built). A source checkout (including an editable install) has neither there and uses the
repository's ``glsl/`` and ``spirv/`` (``make shaders``) instead. A wheel built without
``glslangValidator`` ships GLSL only; its SPIR-V is then compiled on first use into a
per-user cache (``$XDG_CACHE_HOME/vkrender/<version>-<digest>/spirv``).

``VKRENDER_GLSL_DIR`` and ``VKRENDER_SPIRV_DIR`` override either folder. Pure path logic:
no Vulkan; only the cache digest reads files.
"""

from __future__ import annotations

import hashlib
import os
from functools import cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
BUNDLED = PACKAGE_DIR / "data"
CHECKOUT = PACKAGE_DIR.parent


def installed() -> bool:
    """True when the package carries its own shaders (a wheel), False in a source checkout."""
    return (BUNDLED / "glsl").is_dir()


def glsl_dir() -> Path:
    """The folder of GLSL sources (stages at the top, includes under ``lib/``)."""
    env = os.environ.get("VKRENDER_GLSL_DIR")
    if env:
        return Path(env)
    return BUNDLED / "glsl" if installed() else CHECKOUT / "glsl"


def spirv_dir() -> Path:
    """The folder of compiled SPIR-V, ``<stage file>.spv`` (with depfiles in a checkout)."""
    env = os.environ.get("VKRENDER_SPIRV_DIR")
    if env:
        return Path(env)
    return BUNDLED / "spirv" if installed() else CHECKOUT / "spirv"


def package_version() -> str:
    """The installed distribution's version (written once, in pyproject.toml)."""
    try:
        return version("vkrender")
    except PackageNotFoundError:
        return "0+unknown"


def spirv_cache_dir(glsl: Path) -> Path:
    """Per-user folder for SPIR-V compiled on first use from the GLSL tree ``glsl``.

    Named by the package version and a digest of every source under ``glsl``, so a
    changed shader never meets SPIR-V compiled from an older one.
    """
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "vkrender" / f"{package_version()}-{_digest(glsl)}" / "spirv"


@cache
def _digest(glsl: Path) -> str:
    """A digest of every file under ``glsl``, read once per process: an installed package's
    sources do not change while it runs, and every pipeline build asks."""
    digest = hashlib.sha256()
    for path in sorted(glsl.rglob("*")):
        if path.is_file():
            digest.update(str(path.relative_to(glsl)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]
