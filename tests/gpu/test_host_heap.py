"""The host-heap setting for CPU drivers (vkrender/gpu/host_heap.py).

What it buys (no page faults in the driver's per-draw vertex buffers) is measured by
`make bench`; here: that it takes effect, only where it should, and that the environment
can turn it off.
"""

from __future__ import annotations

import os
import platform
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from vkrender.gpu import host_heap
from vkrender.scene.workloads import spheres_1080p

ROOT = Path(__file__).resolve().parents[2]
GLIBC = sys.platform.startswith("linux") and platform.libc_ver()[0] == "glibc"
turned_off = pytest.mark.skipif(
    not host_heap.wanted(), reason=f"{host_heap.ENV}=0 in the environment"
)


@pytest.mark.parametrize(
    "value, wanted", [("1", True), ("", True), ("0", False), ("off", False), ("no", False)]
)
def test_environment_switch(monkeypatch: pytest.MonkeyPatch, value: str, wanted: bool) -> None:
    monkeypatch.setenv(host_heap.ENV, value)
    assert host_heap.wanted() is wanted


@turned_off
def test_cpu_device_keeps_freed_memory(renderer) -> None:
    """The suite runs on lavapipe (a CPU device): the tuning is in effect on glibc."""
    device = renderer(16, 16).device
    assert device.info.device_type == "cpu"
    assert device.host_heap_kept is GLIBC
    assert host_heap.keep_freed_memory() is GLIBC  # idempotent


def test_environment_turns_it_off() -> None:
    code = (
        "from vkrender.gpu.device import Device\nwith Device() as d:\n    print(d.host_heap_kept)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        env={**os.environ, host_heap.ENV: "0"},
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["False"]


@turned_off
@pytest.mark.skipif(not GLIBC, reason="the tuning is glibc's")
def test_frames_stop_page_faulting(renderer) -> None:
    """What the tuning is for: lavapipe's per-instance vertex buffers reuse their pages.

    spheres-1080p's 65 draws a frame page-faulted ~19,000 times a frame without it (measured
    with VKRENDER_KEEP_HOST_HEAP=0), ~260 with it; the bound leaves room for the driver."""
    scene, camera = spheres_1080p()
    prepared = renderer(64, 36).prepare(scene, camera, technique="deferred", readback=False)
    try:
        for _ in range(3):
            prepared.run()
        before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(5):
            prepared.run()
        per_frame = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 5
    finally:
        prepared.close()
    assert per_frame < 3000, per_frame


_ARENAS = r"""
import ctypes, sys, tempfile, threading
from vkrender.gpu import host_heap

if sys.argv[1] == "kept":
    assert host_heap.keep_freed_memory()
libc = ctypes.CDLL(None)
libc.malloc.restype = ctypes.c_void_p
libc.malloc.argtypes = (ctypes.c_size_t,)
libc.free.argtypes = (ctypes.c_void_p,)
barrier = threading.Barrier(4)

def work():
    barrier.wait()  # all four threads allocate at once: each would get an arena
    blocks = [libc.malloc(4096) for _ in range(64)]
    barrier.wait()
    for b in blocks:
        libc.free(b)

threads = [threading.Thread(target=work) for _ in range(4)]
for t in threads:
    t.start()
for t in threads:
    t.join()
libc.fopen.restype = ctypes.c_void_p
libc.fopen.argtypes = (ctypes.c_char_p, ctypes.c_char_p)
libc.malloc_info.argtypes = (ctypes.c_int, ctypes.c_void_p)
libc.fclose.argtypes = (ctypes.c_void_p,)
with tempfile.NamedTemporaryFile(suffix=".xml") as f:
    fp = libc.fopen(f.name.encode(), b"w")
    libc.malloc_info(0, fp)
    libc.fclose(fp)
    print(open(f.name).read().count("<heap nr="))
"""


@pytest.mark.skipif(not GLIBC, reason="the arena cap is glibc's")
def test_threads_share_one_arena() -> None:
    """With the tuning, threads allocating at once share glibc's one arena (malloc_info
    lists one heap); without it they get arenas of their own."""

    def heaps(mode: str) -> int:
        proc = subprocess.run(
            [sys.executable, "-c", _ARENAS, mode],
            capture_output=True,
            text=True,
            timeout=60,
            cwd=ROOT,
            env={k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")},
        )
        assert proc.returncode == 0, proc.stderr
        return int(proc.stdout)

    assert heaps("kept") == 1
    assert heaps("default") > 1
