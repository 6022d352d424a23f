"""Integer constants shared with the shaders, read from the GLSL that declares them.

Ids such as the BRDF model numbers (``#define BRDF_GGX 5`` in ``glsl/lib/material.glsl``) are
written once, in GLSL; Python reads them here, as `vkrender.gpu.shaders` reads binding numbers
from the SPIR-V. Pure text parsing: no Vulkan, so the scene layer may use it.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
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


def checked_ids(
    source: str, prefix: str, names: Iterable[str], what: str, ordered: bool = False
) -> dict[str, int]:
    """`glsl_ids` of ``source`` and ``prefix``, which must name exactly ``names`` (the
    Python side's vocabulary of ``what``; with ``ordered`` also numbered 0, 1, ... in the
    order of ``names``); ValueError naming the file and the difference otherwise, so that
    an id added or moved on one side only fails at import."""
    ids = glsl_ids(source, prefix)
    expected = list(names)
    glsl_only = [n for n in ids if n not in expected]
    python_only = [n for n in expected if n not in ids]
    if glsl_only or python_only:
        raise ValueError(
            f"{GLSL_DIR / source}: its {prefix}* ids ({', '.join(ids)}) differ from the "
            f"{what} ({', '.join(expected)}): only in GLSL: {', '.join(glsl_only) or 'none'}; "
            f"only in Python: {', '.join(python_only) or 'none'}"
        )
    if ordered and [ids[n] for n in expected] != list(range(len(expected))):
        numbered = ", ".join(f"{n} = {ids[n]}" for n in expected)
        raise ValueError(
            f"{GLSL_DIR / source}: its {prefix}* ids must number the {what} 0, 1, ... in "
            f"the order {', '.join(expected)}; they are {numbered}"
        )
    return ids
