"""The benchmark's peer in a process of its own: ``python -m vkrender.benchmarks.peers.process``.

In the benchmark's process a peer would share it with a Vulkan device, lavapipe's threads
and vkrender's process-wide settings (glibc's heap tuning, `vkrender.gpu.host_heap`); in a
process of its own it runs as a standalone OpenGL program does. `run_peer` (the parent side,
no moderngl needed) starts ``python -m vkrender.benchmarks.peers.process`` with a workload's
name — the workloads are deterministic, so the child builds the same scene itself — and one variant.
The child (`main`) renders warm-up and timed frames, times them itself, and writes its
samples, their summary and its last image into a folder the parent names, with whether the
Vulkan bindings were imported or a Vulkan loader is mapped into it (neither should be).
`combine` merges the samples of several runs of one variant into one result.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ...options import RASTER_TECHNIQUES
from ...scene.workloads import spheres_1080p
from .child import run_child

WORKLOADS = {"spheres-1080p": spheres_1080p}
PEERS = ("moderngl",)
RESULT, IMAGE = "result.json", "image.npy"
_PACKAGE_ROOT = Path(__file__).resolve().parents[3]  # the folder that holds vkrender/


class PeerProcessError(RuntimeError):
    """The peer's process failed; the message ends with what it printed on stderr."""


def run_peer(
    variant: str,
    width: int,
    height: int,
    frames: int,
    warmup: int,
    *,
    readback: bool = False,
    workload: str = "spheres-1080p",
    peer: str = "moderngl",
    timeout_s: float = 600.0,
    tessellation: tuple[int, int] | None = None,
    lights: int | None = None,
) -> tuple[dict[str, Any], np.ndarray]:
    """Run ``warmup`` + ``frames`` frames of the peer's ``variant`` in a new process.

    ``tessellation`` (segments, rings) and ``lights``: the workload's spheres and light count
    where they differ from its defaults (`vkrender.scene.workloads.spheres_1080p`).

    Returns the child's result (its per-frame samples, their summary and what it says about
    its process) and its last frame, (H, W, 4) uint8 sRGB, row 0 = top. Raises
    PeerProcessError with the child's error output if it fails (e.g. moderngl or EGL missing).
    """
    if peer not in PEERS:
        raise ValueError(f"unknown peer {peer!r}; choose one of {', '.join(PEERS)}")
    env = dict(os.environ)
    # The child imports this same vkrender, wherever the parent found it.
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(_PACKAGE_ROOT), env.get("PYTHONPATH")) if p)
    with tempfile.TemporaryDirectory(prefix="vkrender-peer-") as out:
        cmd = [sys.executable, "-m", "vkrender.benchmarks.peers.process", "--peer", peer]
        cmd += ["--workload", workload, "--variant", variant, "--size", f"{width}x{height}"]
        cmd += ["--frames", str(frames), "--warmup", str(warmup), "--out", out]
        if readback:
            cmd.append("--readback")
        if tessellation is not None:
            cmd += ["--tessellation", f"{tessellation[0]}x{tessellation[1]}"]
        if lights is not None:
            cmd += ["--lights", str(lights)]
        run_child(cmd, env, timeout_s, f"the {peer} peer process", PeerProcessError)
        result = json.loads((Path(out) / RESULT).read_text())
        image = np.load(Path(out) / IMAGE)
    return result, image


def summarise(samples: list[dict[str, Any]], readback: bool) -> dict[str, Any]:
    """Median, min and max wall ms of timed frames, and per-pass medians (wall and GL timer)."""
    wall = [s["wall"] for s in samples]
    passes = list(samples[0]["pass_gl"])
    out: dict[str, Any] = {
        "frames": len(samples),
        "ms_median": round(statistics.median(wall), 3),
        "ms_min": round(min(wall), 3),
        "ms_max": round(max(wall), 3),
        "pass_ms": {
            p: round(statistics.median(s["pass_wall"][p] for s in samples), 3) for p in passes
        },
        "pass_gl_timer_ms": {
            p: round(statistics.median(s["pass_gl"][p] for s in samples), 3) for p in passes
        },
    }
    if readback:
        out["readback_ms"] = round(statistics.median(s["read"] for s in samples), 3)
    return out


def combine(results: list[dict[str, Any]]) -> dict[str, Any]:
    """One result from several runs of the same variant: the summary of all their samples."""
    first = results[0]
    samples = [s for r in results for s in r["samples"]]
    process = {
        **first["peer"],
        "runs": len(results),
        "pids": [r["peer"]["pid"] for r in results],
        "frames_per_run": [len(r["samples"]) for r in results],
        "vulkan_imported": any(r["peer"]["vulkan_imported"] for r in results),
        "libvulkan_mapped": any(r["peer"]["libvulkan_mapped"] for r in results),
    }
    process.pop("pid")
    keep = {
        k: first[k]
        for k in ("variant", "readback", "width", "height", "device", "driver", "host_heap_kept")
    }
    return {**keep, **summarise(samples, first["readback"]), "peer": process}


def _libvulkan_mapped() -> bool:
    """Whether a Vulkan loader (libvulkan) is mapped into this process."""
    try:
        return "libvulkan" in Path("/proc/self/maps").read_text()
    except OSError:
        return False


def _size(text: str) -> tuple[int, int]:
    w, _, h = text.lower().partition("x")
    return int(w), int(h)


def main(argv: list[str] | None = None) -> int:
    """The child: render, time and report one variant of the peer (see the module docstring)."""
    p = argparse.ArgumentParser(
        prog="python -m vkrender.benchmarks.peers.process",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--peer", choices=PEERS, default="moderngl")
    p.add_argument("--workload", choices=sorted(WORKLOADS), default="spheres-1080p")
    p.add_argument("--variant", choices=RASTER_TECHNIQUES, required=True)
    p.add_argument("--readback", action="store_true", help="read each frame into numpy")
    p.add_argument("--size", type=_size, required=True, help="WxH")
    p.add_argument("--frames", type=int, required=True)
    p.add_argument("--warmup", type=int, default=2)
    p.add_argument("--out", type=Path, required=True, help=f"folder for {RESULT}, {IMAGE}")
    p.add_argument("--tessellation", type=_size, default=None, help="spheres' SEGMENTSxRINGS")
    p.add_argument("--lights", type=int, default=None, help="how many point lights")
    args = p.parse_args(argv)
    if args.frames < 1:
        p.error("--frames must be >= 1")

    from .moderngl_peer import ModernGLPeer

    shape: dict[str, int] = {}
    if args.tessellation is not None:
        shape["segments"], shape["rings"] = args.tessellation
    if args.lights is not None:
        shape["lights"] = args.lights
    scene, camera = WORKLOADS[args.workload](**shape)
    width, height = args.size
    try:
        peer = ModernGLPeer(scene, camera, width, height)
    except RuntimeError as exc:
        print(f"vkrender peer: {exc}", file=sys.stderr)
        return 2
    with peer:
        frame = peer.frame_timer(args.variant, readback=args.readback)
        for _ in range(args.warmup):
            frame()
        samples = [frame() for _ in range(args.frames)]
        image = peer.read()
        info = peer.ctx.info
        result = {
            "variant": args.variant,
            "readback": args.readback,
            "width": width,
            "height": height,
            "workload": args.workload,
            "device": str(info.get("GL_RENDERER", "?")),
            "driver": f"OpenGL {info.get('GL_VERSION', '?')}",
            "host_heap_kept": False,  # this process never tunes glibc's heap
            **summarise(samples, args.readback),
            "samples": samples,
            "peer": {
                "renderer": args.peer,
                "process": "separate",
                "pid": os.getpid(),
                "vulkan_imported": "vulkan" in sys.modules,
                "libvulkan_mapped": _libvulkan_mapped(),
            },
        }
    args.out.mkdir(parents=True, exist_ok=True)
    np.save(args.out / IMAGE, image)
    (args.out / RESULT).write_text(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
