"""The batch benchmark (``make bench``, micro-benchmark ``batch``): one batch of small
frames rendered sequentially in one process against ``vkrender batch --workers N`` on Ray.

A small frame leaves lavapipe's rasteriser threads idle for much of its time (recording,
submitting, reading back and PNG-encoding run on one thread), so ``N`` one-CPU workers
beat one ``N``-thread process. Each side is a whole ``vkrender`` command in a process of
its own, as a user runs it, on the same orbit of each scene of `SCENES`:

- ``turntable``: ``vkrender turntable`` with ``LP_NUM_THREADS`` = the machine's CPUs, the
  straightforward sequential program (one renderer, the scene prepared once, a PNG a frame);
- ``sequential``: ``vkrender batch --workers 1`` (in-process, no Ray), same threads, which
  also writes each file atomically and its manifest line;
- ``workers-N``: ``vkrender batch --workers N --cpus-per-worker 1`` on a local Ray started
  for the command (each actor's lavapipe runs one thread).

Each row gives frames/s over the whole command (process start, Ray start, everything) and
over the rendering itself (from the first frame's start to the last file written: the
batch report's ``elapsed``; the turntable's own timing), the report's seconds per phase,
and for Ray the per-frame overhead: worker time a frame takes beyond its own phases. The
sides alternate over ``rounds`` so that the machine's drift weighs on all alike. Then
`driver_ceiling`: how many frames a second the driver takes in when workers render
nothing, at this size's PNG bytes and at 1080p's.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from ..batch.jobs import SceneRef

JOB = """name = "bench"
scenes = ["{scene}"]
size = [{width}, {height}]
[views]
orbit = {frames}
"""
_TURNTABLE_TIME = re.compile(r" in ([0-9.]+) s \(")


def _run(command: list[str], env: dict[str, str]) -> tuple[float, str]:
    """Run a ``vkrender`` command in a new process; its wall seconds and its stdout.
    Raises with its stderr if it fails."""
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "vkrender", *command], env=env, capture_output=True, text=True
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"vkrender {' '.join(command)} failed:\n{proc.stderr.strip()}")
    return wall, proc.stdout


def _digests(folder: Path) -> list[str]:
    """SHA-256 of the PNG files under ``folder`` in the order of their names."""
    return [hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.rglob("*.png"))]


SCENES = ("spheres-1080p", "default")
"""The benchmark's scenes: the standard workload (577,538 triangles, 32 lights; vertex work
dominates a small frame) and the default scene (textures, shadows, sky light: preparing it
costs more, once per worker)."""


def bench_batch(
    frames: int = 64,
    size: tuple[int, int] = (320, 240),
    workers: int = 2,
    rounds: int = 2,
    device: str | None = None,
    scenes: tuple[str, ...] = SCENES,
) -> list[dict]:
    """The three sides of the module docstring for each of ``scenes``, ``rounds`` times
    each, alternating; one row per scene and side with its medians and its speedup over
    ``sequential``; then `driver_ceiling` at the first scene's PNG size and at 1080p's."""
    cpus = os.cpu_count() or 1
    env = {k: v for k, v in os.environ.items() if k not in ("RAY_ADDRESS", "LP_NUM_THREADS")}
    if device is not None:
        env["VKRENDER_DEVICE"] = str(device)
    threads = {**env, "LP_NUM_THREADS": str(cpus)}
    width, height = size
    rows: list[dict] = []
    png_sizes: dict[str, list[int]] = {scene: [] for scene in scenes}
    with tempfile.TemporaryDirectory(prefix="vkrender-bench-batch-") as tmp:
        for scene in scenes:
            folder = Path(tmp) / scene
            folder.mkdir()
            job = folder / "bench.toml"
            job.write_text(JOB.format(scene=scene, width=width, height=height, frames=frames))
            batch = ["batch", str(job), "-o", "{out}", "--quiet", "--report", "{out}.json"]
            sides = {
                "turntable": ["turntable", scene, "-o", "{out}", "--frames", str(frames),
                              "--width", str(width), "--height", str(height)],
                "sequential": [*batch, "--workers", "1"],
                f"workers-{workers}": [*batch, "--workers", str(workers), "--cpus-per-worker", "1"],
            }  # fmt: skip
            samples: dict[str, list[dict]] = {side: [] for side in sides}
            digests: dict[str, list[str]] = {}
            for k in range(rounds):
                for side, command in sides.items():
                    out = folder / f"{side}-{k}"
                    wall, stdout = _run(
                        [part.format(out=out) for part in command],
                        env if side.startswith("workers") else threads,
                    )
                    if side == "turntable":
                        match = _TURNTABLE_TIME.search(stdout)
                        sample = {"elapsed": float(match.group(1)) if match else wall}
                    else:
                        sample = json.loads(Path(f"{out}.json").read_text())
                    samples[side].append({"wall": wall, **sample})
                    digests[side] = _digests(out)
                    png_sizes[scene] += [p.stat().st_size for p in out.rglob("*.png")]
            same = len({tuple(d) for d in digests.values()}) == 1
            scene_rows = [_row(scene, side, runs, frames, same) for side, runs in samples.items()]
            base = scene_rows[1]
            for row in scene_rows:
                row["speedup_vs_sequential"] = {
                    "rendering": round(row["frames_per_s"] / base["frames_per_s"], 3),
                    "command": round(row["command_frames_per_s"] / base["command_frames_per_s"], 3),
                }
                row.update(width=width, height=height, rounds=rounds, cpus=cpus)
            rows += scene_rows
    # What the driver alone carries: frames of this size, and of 1080p (bytes scaled by
    # the pixel count), from workers that render nothing.
    png = round(statistics.mean(png_sizes[scenes[0]]))
    sizes = [png, round(png * 1920 * 1080 / (width * height))]
    rows += [{**row, "cpus": cpus} for row in driver_ceiling(max(4 * frames, 256), sizes, workers)]
    return rows


def _row(scene: str, side: str, runs: list[dict], frames: int, same: bool) -> dict:
    """Medians over the runs of one side, with the batch report's phases per frame."""
    wall = statistics.median(r["wall"] for r in runs)
    elapsed = statistics.median(r["elapsed"] for r in runs)
    row: dict = {
        "workload": f"batch-{scene}",
        "variant": side,
        "frames": frames,
        "frames_per_s": round(frames / elapsed, 2),
        "command_frames_per_s": round(frames / wall, 2),
        "command_s": [round(r["wall"], 2) for r in runs],
        "rendering_s": [round(r["elapsed"], 2) for r in runs],
        "identical_frames": same,
    }
    if side == "turntable":
        row["lp_num_threads"] = os.cpu_count() or 1
        return row
    workers = runs[0]["workers"]
    row["workers"] = workers
    row["lp_num_threads"] = 1 if side.startswith("workers") else os.cpu_count() or 1
    row["setup_s"] = round(statistics.median(r["setup"] for r in runs), 2)
    phases = runs[0]["seconds"]
    per_frame = {
        phase: round(statistics.median(r["seconds"][phase] for r in runs) / frames * 1e3, 2)
        for phase in phases
    }
    row["ms_per_frame"] = per_frame
    # A worker's time a frame beyond its own phases: for Ray, its dispatch, the result's
    # transfer and waiting for work (the write is the driver's, in another process); in
    # process, the loop and the manifest (the write is the worker's own).
    slot_ms = elapsed * workers / frames * 1e3
    ray = side.startswith("workers")
    own_ms = sum(v for k, v in per_frame.items() if not (ray and k == "write"))
    row["overhead_ms_per_frame"] = round(slot_ms - own_ms, 2)
    return row


class _EchoActor:
    """A worker that renders nothing: every shot comes back as ``VKRENDER_BENCH_BYTES``
    fixed bytes, so a batch of it measures what the driver and Ray alone can carry."""

    def __init__(self, env: dict[str, str], device: str | int | None) -> None:
        from ..batch.worker import Encoded

        data = os.urandom(int(env["VKRENDER_BENCH_BYTES"]))  # incompressible, as a PNG
        self.encoded = Encoded, data, hashlib.sha256(data).hexdigest()

    def pid(self) -> int:
        return os.getpid()

    def render(self, scene_key: str, scene: list, shots: list) -> list:
        from ..batch.worker import Rendered

        kind, data, digest = self.encoded
        return [
            Rendered(shot, [kind(file, data, digest) for file in shot.files], {}, os.getpid())
            for shot in shots
        ]


def driver_ceiling(frames: int, sizes: list[int], workers: int = 2) -> list[dict]:
    """Frames/s that the driver takes in from ``workers`` Ray workers that render nothing
    and return frames of each of ``sizes`` bytes: each result through the object store,
    its file written atomically (fsync) and its manifest line, as in a real batch. This is
    the ceiling one driver puts on a cluster of any size (SCALING.md). One local Ray for
    all sizes."""
    import ray

    from ..batch.driver import BatchResult, write_outcome
    from ..batch.jobs import load
    from ..batch.manifest import Manifest
    from ..batch.pools import RayPool, start_local_ray

    rows = []
    watch = start_local_ray(workers)
    try:
        for frame_bytes in sizes:
            os.environ["VKRENDER_BENCH_BYTES"] = str(frame_bytes)
            with tempfile.TemporaryDirectory(prefix="vkrender-bench-driver-") as tmp:
                folder = Path(tmp)
                job_path = folder / "bench.toml"
                job_path.write_text(
                    JOB.format(scene="default", width=320, height=240, frames=frames)
                )
                shots = load(job_path).shots
                result = BatchResult()
                pool = RayPool(_no_scene, workers, None, 1, actor=_EchoActor)
                try:
                    with Manifest(folder / "out") as manifest:
                        t0 = time.perf_counter()
                        for outcome in pool.run([(shots[0].scene, shots)]):
                            write_outcome(outcome, folder / "out", manifest, result)
                        elapsed = time.perf_counter() - t0
                finally:
                    pool.close()
            rows.append(
                {
                    "workload": "batch-driver",
                    "variant": f"echo-workers-{workers}",
                    "frames": result.rendered,
                    "frame_bytes": frame_bytes,
                    "frames_per_s": round(result.rendered / elapsed, 1),
                    "ms_per_frame": round(elapsed / result.rendered * 1e3, 3),
                    "write_ms_per_frame": round(result.seconds["write"] / result.rendered * 1e3, 3),
                }
            )
    finally:
        os.environ.pop("VKRENDER_BENCH_BYTES", None)
        ray.shutdown()
        if watch is not None:
            watch.stop()
    return rows


def _no_scene(ref: SceneRef) -> Any:
    """The echo workers' scene: none."""
    return None
