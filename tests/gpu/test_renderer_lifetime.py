"""A Renderer shared by two threads, and Renderers and prepared frames dropped unclosed.

Threads: the Renderer's lock makes several threads' calls run one after the other, so the
validation layer (synchronisation validation on, `conftest`) sees the queue, the command
pool and the fences used by one thread at a time, and each thread gets the frame a
single thread renders.

Garbage: a dropped Renderer would keep its device, the driver's threads (one per lavapipe
worker) and their memory for the life of the process; its finalizer closes them, warning
with the line that created it. 1,000 Renderers dropped unclosed (a device each, ~15 ms
without the validation layer on the 2-core machine) must leave the process's threads and
resident memory within 5 % of where they started.
"""

from __future__ import annotations

import gc
import os
import threading
import warnings
from pathlib import Path

import numpy as np
import pytest

from vkrender import default_scene
from vkrender.renderer import Renderer

DROPPED = 1000
SIZE = (40, 30)
THREADS, RUNS = 3, 8
"""Enough to be caught: without the lock, the layer reports the command pool used by two
threads at once (UNASSIGNED-Threading-MultipleThreads) in such a run."""


def threads() -> int:
    return len(os.listdir("/proc/self/task"))


def resident_bytes() -> int:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    raise AssertionError("no VmRSS in /proc/self/status")


def test_threads_share_one_renderer_without_validation_messages() -> None:
    scene, camera = default_scene()
    with Renderer(*SIZE, validation=True) as renderer:
        expected = renderer.render(scene, camera).color
        results: list[np.ndarray] = []
        errors: list[BaseException] = []

        def work() -> None:
            try:
                with renderer.prepare(scene, camera) as prepared:
                    for _ in range(RUNS):
                        prepared.run()
                        results.append(prepared.frame().color)
                for _ in range(2):
                    results.append(renderer.render(scene, camera).color)
            except BaseException as exc:  # noqa: BLE001 - reported below
                errors.append(exc)

        workers = [threading.Thread(target=work) for _ in range(THREADS)]
        for worker in workers:
            worker.start()
        for worker in workers:
            worker.join()
        assert not errors, errors
        renderer.device.check_validation()
    assert len(results) == THREADS * (RUNS + 2)
    for color in results:
        np.testing.assert_array_equal(color, expected)


def test_dropped_renderers_release_their_devices(recwarn) -> None:
    for _ in range(3):  # the driver's and numpy's one-time allocations
        Renderer(*SIZE, validation=False).close()
    gc.collect()
    before_threads, before_bytes = threads(), resident_bytes()
    warnings.simplefilter("always", ResourceWarning)
    for k in range(DROPPED):
        renderer = Renderer(*SIZE, validation=False)
        assert threads() > before_threads, "the device has its driver threads"
        del renderer
        if k % 10 == 9:
            gc.collect()
    gc.collect()
    after_threads, after_bytes = threads(), resident_bytes()
    assert abs(after_threads - before_threads) <= max(1, 0.05 * before_threads), (
        before_threads,
        after_threads,
    )
    assert abs(after_bytes - before_bytes) <= 0.05 * before_bytes, (before_bytes, after_bytes)
    dropped = [w for w in recwarn.list if issubclass(w.category, ResourceWarning)]
    assert len(dropped) == DROPPED
    assert all(w.filename == __file__ for w in dropped), "the warning points at the creation"
    assert f"Renderer created at {__file__}:" in str(dropped[0].message)


def test_a_dropped_prepared_frame_and_renderer_are_released_without_leaks() -> None:
    scene, camera = default_scene()
    renderer = Renderer(*SIZE, validation=True)
    device = renderer.device
    with pytest.warns(ResourceWarning, match=r"PreparedFrame created at .*test_renderer_lifetime"):
        prepared = renderer.prepare(scene, camera)
        prepared.run()
        del prepared
        gc.collect()
    assert renderer._prepared == {}, "the renderer no longer holds it"
    frame = renderer.render(scene, camera)  # still usable
    assert frame.color.shape == (SIZE[1], SIZE[0], 4)
    # Both dropped: the frame holds the renderer, so its buffers are freed before the
    # device (the validation layer reports any object left when the device is destroyed).
    prepared = renderer.prepare(scene, camera)
    with pytest.warns(ResourceWarning) as caught:
        del renderer, prepared
        gc.collect()
    names = sorted(str(w.message).split()[0] for w in caught)
    assert names == ["PreparedFrame", "Renderer"], names
    assert device.closed
    assert device.log.take() == [], "nothing left when the device was destroyed"


def test_creation_site_names_the_callers_line() -> None:
    from vkrender.lifetime import creation_site

    here = creation_site()
    assert here == (__file__, test_creation_site_names_the_callers_line.__code__.co_firstlineno + 3)
    assert Path(here[0]).name == "test_renderer_lifetime.py"
