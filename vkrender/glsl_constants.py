"""Integer constants shared with the shaders, read from the GLSL that declares them.

Ids such as the BRDF model numbers (``#define BRDF_GGX 5`` in ``glsl/lib/material.glsl``) are
written once, in GLSL; Python reads them here, as `vkrender.gpu.shaders` reads binding numbers
from the SPIR-V. Pure text parsing: no Vulkan, so the scene layer may use it.
"""

from __future__ import annotations

import re
from functools import cache

from .package_data import glsl_dir

GLSL_DIR = glsl_dir()
_DEFINE = re.compile(r"^\s*#define\s+([A-Z][A-Z0-9_]*)\s+(-?\d+)[uU]?\b", re.MULTILINE)


@cache
def glsl_ids(source: str, prefix: str) -> dict[str, int]:
    """``{name: value}`` of every ``#define <prefix><NAME> <int>`` (or ``<int>u``) in
    ``glsl/<source>``.

    Names are lower-cased with the prefix removed (``BRDF_GGX`` → ``"ggx"``).
    """
    path = GLSL_DIR / source
    try:
        text = path.read_text()
    except OSError as exc:
        raise FileNotFoundError(f"{path}: GLSL source with the {prefix}* ids not found") from exc
    ids = {
        name[len(prefix) :].lower(): int(value)
        for name, value in _DEFINE.findall(text)
        if name.startswith(prefix)
    }
    if not ids:
        raise ValueError(f"{path} declares no '#define {prefix}<NAME> <int>' constants")
    return ids
