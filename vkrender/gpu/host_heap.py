"""The host heap under a CPU driver: keep freed memory instead of handing it back each frame.

lavapipe runs the vertex stage on its queue thread, and for every draw (every instance of
an instanced draw) its draw module mallocs the shaded vertices, about 2.3 MB for a
96×48 UV sphere, and frees them again. That thread allocates from a glibc thread arena,
and glibc trims the arena's top whenever it passes the trim threshold (``madvise``
``MADV_DONTNEED``), or unmaps a whole 64 MB arena heap once it is empty. Every draw then
writes to fresh pages: on spheres-1080p ~19 000 page faults a frame (~260 with this
tuning), and the G-buffer pass at 192×108, where geometry is all it does, took 69–74 ms
instead of 40–52.

`keep_freed_memory` raises glibc's trim threshold and top pad (``mallopt``) so the arena
keeps its pages and the next draw reuses them. It also caps glibc at one arena
(``M_ARENA_MAX``): otherwise glibc gives the driver's threads arenas of their own, up to
8 per core, and each new one keeps its own pages. Measured in 10-minute stress runs
(`vkrender.benchmarks.stress`, RSS in use): with per-thread arenas memory held at 129-132 MB for 65
renderers, then stepped once to 173-180 MB (+45 MB) and stayed; with one arena
(MALLOC_ARENA_MAX=1) it went 125.8 → 131.7 MB over 238 renderers, with no step.
spheres-1080p took the same time either way (alternated: forward 182-196 against 189-196
ms, deferred 125 against 116-126 ms). The settings are process-wide and glibc
offers no way back to its adaptive defaults, so it runs at most once; what it costs is
that the process keeps its peak heap resident instead of returning it to the system.
`Device` applies it when it opens a CPU device, unless ``VKRENDER_KEEP_HOST_HEAP=0``.
Without glibc (musl, macOS) it does nothing and returns False.
"""

from __future__ import annotations

import ctypes
import os
import sys
from typing import Any

ENV = "VKRENDER_KEEP_HOST_HEAP"
# mallopt parameters (malloc.h): M_TRIM_THRESHOLD, M_TOP_PAD, M_ARENA_MAX.
_M_TRIM_THRESHOLD = -1
_M_TOP_PAD = -2
_M_ARENA_MAX = -8
TRIM_THRESHOLD = 1 << 30  # never trim a heap's top below 1 GiB of free space
TOP_PAD = 64 << 20  # grow a heap by 64 MB at a time: one glibc thread-arena heap
ARENA_MAX = 1  # every thread allocates from the main arena (see the module doc)

_applied: bool | None = None  # None: not tried yet


def wanted() -> bool:
    """Whether the environment allows the tuning (``VKRENDER_KEEP_HOST_HEAP``, default on)."""
    return os.environ.get(ENV, "1").strip().lower() not in ("0", "false", "no", "off")


def keep_freed_memory() -> bool:
    """Set glibc to keep freed heap memory (once per process); True if it is in effect."""
    global _applied
    if _applied is None:
        _applied = (
            _mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD)
            and _mallopt(_M_TOP_PAD, TOP_PAD)
            and _mallopt(_M_ARENA_MAX, ARENA_MAX)
        )
    return _applied


def return_free_pages() -> bool:
    """Hand the heap's free pages back to the system now (glibc ``malloc_trim(0)``), so that
    the resident set size shows the memory in use rather than the free memory
    `keep_freed_memory` keeps; the next draws fault those pages in again. True if glibc
    released any. A measurement tool (the stress run), not something a frame needs."""
    trim = _glibc("malloc_trim", ctypes.c_size_t)
    return trim is not None and trim(0) == 1


def _mallopt(param: int, value: int) -> bool:
    mallopt = _glibc("mallopt", ctypes.c_int, ctypes.c_int)
    return mallopt is not None and mallopt(param, value) == 1


def _glibc(name: str, *argtypes: type) -> Any:
    """glibc's function ``name`` returning int, or None where there is no glibc."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        function = getattr(ctypes.CDLL(None), name)
    except (OSError, AttributeError):  # not glibc
        return None
    function.argtypes = argtypes
    function.restype = ctypes.c_int
    return function
