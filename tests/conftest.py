"""Test-suite set-up: validation on for every Vulkan object, and a shared renderer cache.

The Khronos validation layer (with synchronisation validation) is switched on before
vkrender is imported; every message it prints during a test fails that test.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

os.environ["VKRENDER_VALIDATION"] = "1"
_TESTS_DIR = str(Path(__file__).resolve().parent)
if _TESTS_DIR not in sys.path:
    sys.path.insert(0, _TESTS_DIR)

from vkrender.gpu.device import PROCESS_LOG  # noqa: E402  (needs the env var above)

# Markers by where a test lives, so `make test-fast` can leave out the slow areas: the
# two-node Ray cluster tests, the wheel built and installed into a new venv, and the
# benchmark's own end-to-end runs (markers are registered in pyproject.toml).
_AREA_MARKERS = {
    "batch/test_batch_cluster.py": "cluster",
    "packaging/": "packaging",
    "benchmarks/": "benchmark",
}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark each test with the marker of the area its file lives in (above)."""
    for item in items:
        where = Path(str(item.fspath)).resolve().relative_to(_TESTS_DIR).as_posix()
        for prefix, marker in _AREA_MARKERS.items():
            if where.startswith(prefix):
                item.add_marker(marker)


@pytest.fixture(autouse=True)
def no_validation_messages() -> Iterator[None]:
    """Fail the test if the validation layer said anything while it ran."""
    PROCESS_LOG.take()
    yield
    messages = PROCESS_LOG.take()
    assert not messages, f"{len(messages)} validation message(s):\n" + "\n".join(messages)


@pytest.fixture(scope="session")
def renderer() -> Iterator[Callable[..., object]]:
    """``renderer(width, height, output_format="rgba8")``: a cached, validated Renderer."""
    from vkrender.renderer import Renderer

    cache: dict[tuple, Renderer] = {}

    def get(width: int, height: int, output_format: str = "rgba8") -> Renderer:
        key = (width, height, output_format)
        if key not in cache:
            cache[key] = Renderer(width, height, output_format=output_format, validation=True)
        return cache[key]

    yield get
    for r in reversed(list(cache.values())):
        r.close()
