"""`render_many`: a batch from job files to files on disk, resumable, each frame once.

The driver reads every job file and checks every scene before any worker starts, skips
the shots whose files the manifest already holds unchanged, hands the rest to a pool
(`vkrender.batch.pools`) and writes what comes back: each file to a temporary name beside
its target, renamed into place (`vkrender.io.files.write_atomic`), then its manifest line
(`vkrender.batch.manifest`). A crash or Ctrl-C at any point leaves complete files and a
manifest naming only complete files, so the same command run again renders just what is
missing. A scene that fails to load or render is reported at the end, after every other
shot has been written.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..io.files import write_atomic
from ..io.scene_sources import Loaded
from . import jobs as jobs_module
from .jobs import Job, SceneRef, Shot
from .manifest import Manifest
from .pools import BatchError, InProcessPool, Outcome, RayPool

PHASES = ("scene", "open", "prepare", "render", "readback", "encode", "write")
"""Where a batch's time goes, per shot (`BatchResult.seconds`): the scene's transfer to a
worker, opening a renderer (a device and its pipelines, once a worker and size), preparing
the scene, rendering, reading back, encoding, and the driver's write."""


@dataclass
class BatchResult:
    """What a batch did: shots ``rendered`` now, ``skipped`` (already done), ``failed``
    (shot → reason), ``workers`` (and worker processes ``restarted`` after dying), wall
    ``elapsed`` seconds from the first worker ready to the last file written (``setup``:
    reading jobs and starting the pool), and the seconds summed over rendered shots per
    phase (`PHASES`) plus the driver's scene loading; ``notes``: per scene, what its loader
    approximated or left out (a glTF's notes, also through a scene file)."""

    rendered: int = 0
    skipped: int = 0
    failed: dict[str, str] = field(default_factory=dict)
    workers: int = 0
    restarted: int = 0
    setup: float = 0.0
    elapsed: float = 0.0
    seconds: dict[str, float] = field(default_factory=lambda: dict.fromkeys(PHASES, 0.0))
    load_seconds: float = 0.0
    notes: dict[str, list[str]] = field(default_factory=dict)  # scene → what its loader left out

    @property
    def frames_per_second(self) -> float:
        return self.rendered / self.elapsed if self.elapsed > 0 else 0.0

    def as_dict(self) -> dict:
        """The result as JSON-ready data (``vkrender batch --report``): every field and
        ``frames_per_second``."""
        return {**dataclasses.asdict(self), "frames_per_second": self.frames_per_second}


def _load_scene(result: BatchResult, allowed: tuple[str, ...] = ()):
    from ..io import scene_sources

    def load(ref: SceneRef) -> Loaded:
        t0 = time.perf_counter()
        try:
            loaded = scene_sources.load(ref.source, allowed=allowed)
            if loaded.notes:
                result.notes[ref.source] = list(loaded.notes)
            return loaded
        finally:
            result.load_seconds += time.perf_counter() - t0

    return load


def _groups(shots: list[Shot]) -> list[tuple[SceneRef, list[Shot]]]:
    groups: dict[SceneRef, list[Shot]] = {}
    for shot in shots:
        groups.setdefault(shot.scene, []).append(shot)
    return list(groups.items())


def render_many(
    jobs: Sequence[str | os.PathLike[str] | Job],
    out_dir: str | os.PathLike[str],
    workers: int | None = None,
    address: str | None = None,
    cpus_per_worker: int = 1,
    device: str | int | None = None,
    progress: bool = True,
    allowed: Sequence[str | os.PathLike[str]] = (),
) -> BatchResult:
    """Render every shot of ``jobs`` (job file paths or `Job`) into ``out_dir``.

    ``workers``: renderers working at once; 1 (with no ``address`` and no ``RAY_ADDRESS``)
    renders in this process without Ray; otherwise Ray actors of ``cpus_per_worker``
    CPUs each, as many as fit when None. ``address``: a running Ray cluster
    (``HOST:PORT``); without one a local Ray is started for the batch and stopped after
    it. ``progress``: a progress bar on stderr. ``allowed``: folders the scene files may
    read besides their own (`vkrender.io.resources`; the CLI's ``--allow-path``). Raises
    `JobFileError` for a bad job file or scene (before any worker starts), `BatchError`
    when Ray is missing or the cluster unreachable, or when shots failed (after all others
    are written).
    """
    t_start = time.perf_counter()
    if workers is not None and workers < 1:
        raise ValueError(f"workers: expected at least 1, got {workers}")
    if cpus_per_worker < 1:
        raise ValueError(f"cpus_per_worker: expected at least 1, got {cpus_per_worker}")
    loaded_jobs = jobs_module.load_all(list(jobs))  # type: ignore[arg-type]
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"output folder {str(out)!r} is a file; name a folder")
    result = BatchResult()
    shots = [shot for job in loaded_jobs for shot in job.shots]
    with Manifest(out) as manifest:
        pending = [s for s in shots if not all(manifest.done(f) for f in s.files)]
        result.skipped = len(shots) - len(pending)
        if not pending:
            result.setup = time.perf_counter() - t_start
            return result
        load = _load_scene(result, tuple(os.fspath(a) for a in allowed))
        use_ray = not (workers == 1 and address is None and not os.environ.get("RAY_ADDRESS"))
        pool = RayPool(load, workers, address, cpus_per_worker, device) if use_ray else None
        try:
            run = pool if pool is not None else InProcessPool(load, device)
            result.workers = run.workers
            result.setup = time.perf_counter() - t_start
            t0 = time.perf_counter()
            bar = _progress(len(shots), result.skipped, progress)
            try:
                bar.set_postfix_str(f"workers {run.status()}")
                for outcome in run.run(_groups(pending)):
                    write_outcome(outcome, out, manifest, result)
                    bar.update(len(outcome.shots))
                    bar.set_postfix_str(f"workers {run.status()}")
            finally:
                bar.close()
                if pool is None:
                    run.close()
            result.elapsed = time.perf_counter() - t0
            result.restarted = run.restarts
        finally:
            if pool is not None:
                pool.close()
    if result.failed:
        lines = [f"  {file}: {why}" for file, why in list(result.failed.items())[:10]]
        more = len(result.failed) - len(lines)
        raise BatchError(
            f"{len(result.failed)} of {len(pending)} frames failed ({result.rendered} "
            f"rendered, {result.skipped} already done); rerun to retry them:\n"
            + "\n".join(lines)
            + (f"\n  ... and {more} more" if more > 0 else "")
        )
    return result


def write_outcome(outcome: Outcome, out: Path, manifest: Manifest, result: BatchResult) -> None:
    """Write an outcome's files atomically and record them, or note why it failed."""
    if outcome.rendered is None:
        for shot in outcome.shots:
            result.failed[shot.files[0]] = outcome.error or "failed"
        return
    for rendered in outcome.rendered:
        t0 = time.perf_counter()
        for encoded in rendered.files:
            write_atomic(out / encoded.file, encoded.write)
        manifest.record(
            [
                {
                    "file": e.file,
                    "sha256": e.sha256,
                    "bytes": len(e.data),
                    "job": rendered.shot.job,
                    "scene": rendered.shot.scene.name,
                    "view": rendered.shot.view.name,
                    "worker": rendered.worker,
                }
                for e in rendered.files
            ]
        )
        rendered.seconds["write"] = time.perf_counter() - t0
        for phase in PHASES:
            result.seconds[phase] += rendered.seconds.get(phase, 0.0)
        result.rendered += 1


def _progress(total: int, done: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=done,
        desc="batch",
        unit=" frames",
        file=sys.stderr,
        disable=not enabled,
        bar_format="{desc}: {percentage:3.0f}%|{bar:20}| {n_fmt}/{total_fmt} "
        "[{elapsed} elapsed, ETA {remaining}, {rate_fmt}{postfix}]",
    )
