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

ROOT = Path(__file__).resolve().parents[1]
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
