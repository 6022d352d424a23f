"""Test-suite set-up: validation on for every Vulkan object, and a shared renderer cache.

The Khronos validation layer (with synchronisation validation) is switched on before
vkrender is imported; every message it prints during a test fails that test.
"""

from __future__ import annotations

import json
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

# Seconds of the tests that take at least half a second on a quiet 2-core machine (two test
# processes), written by tools/test_durations.py from a run of the whole suite. The long
# tests are handed out first (`long_tests_first`); those of HEAVY_S seconds or more outside the
# areas above are marked ``heavy``, which `make test-fast` leaves out (`make test` runs
# them). A test missing from the file counts as quick: rerun the tool after adding long ones.
# (A copy of this file elsewhere, as tests/gpu/test_validation.py makes, runs without it.)
_DURATIONS = Path(_TESTS_DIR) / "durations.json"
DURATIONS: dict[str, float] = json.loads(_DURATIONS.read_text()) if _DURATIONS.exists() else {}
HEAVY_S = 0.6


def _relative(item: pytest.Item) -> str:
    return Path(str(item.fspath)).resolve().relative_to(_TESTS_DIR).as_posix()


def _seconds(item: pytest.Item) -> float:
    return DURATIONS.get(f"{_relative(item)}::{item.name}", 0.0)


def long_tests_first(items: list[pytest.Item], workers: int) -> list[pytest.Item]:
    """``items`` reordered so that the long tests (DURATIONS) start first and are spread
    over the workers: pytest-xdist's worksteal scheduler first hands each of ``workers``
    processes one contiguous block of the collection, then moves tests from the ends of
    the longest queues, so a long test at the end of a block would start last. Each long
    test, longest first, goes to the front of the block with the fewest long seconds; the
    others keep their order."""
    seconds = {id(item): _seconds(item) for item in items}
    long = sorted((i for i in items if seconds[id(i)] > 0), key=lambda i: -seconds[id(i)])
    rest = [i for i in items if seconds[id(i)] == 0]
    sizes, left = [], len(items)
    for k in range(workers):  # the blocks' sizes, as the scheduler cuts them
        sizes.append(left // (workers - k))
        left -= sizes[-1]
    blocks: list[list[pytest.Item]] = [[] for _ in sizes]
    load = [0.0] * len(sizes)
    for item in long:
        open_blocks = [k for k in range(len(sizes)) if len(blocks[k]) < sizes[k]]
        k = min(open_blocks, key=lambda b: load[b])
        blocks[k].append(item)
        load[k] += seconds[id(item)]
    for k, block in enumerate(blocks):
        while len(block) < sizes[k]:
            block.append(rest.pop(0))
    return [item for block in blocks for item in block]


@pytest.hookimpl(hookwrapper=True)
def pytest_collection_modifyitems(items: list[pytest.Item]) -> Iterator[None]:
    """Mark each test with the marker of the area its file lives in, or ``heavy`` (above),
    before ``-m`` deselects by them; then put the long tests of those kept first
    (`long_tests_first`)."""
    for item in items:
        where = _relative(item)
        areas = [marker for prefix, marker in _AREA_MARKERS.items() if where.startswith(prefix)]
        for marker in areas:
            item.add_marker(marker)
        if not areas and _seconds(item) >= HEAVY_S:
            item.add_marker("heavy")
    yield
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    items[:] = long_tests_first(items, max(1, workers))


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
