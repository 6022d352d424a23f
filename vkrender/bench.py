"""The benchmark: ``python -m vkrender.bench`` / ``make bench`` / ``vkrender bench``.

Runs the standard workload ``spheres-1080p`` (SPEC §9) in the variants forward, deferred,
forward+readback, deferred+readback, then micro-benchmarks (tiled vs brute-force deferred
lighting with 256 and 1024 ranged lights at ``--culling-size``; readback against a plain
numpy copy; BRDF evaluator throughput on 2^20 samples). Each result is a
warm-up, then ``--frames`` timed frames of a command buffer recorded once, reported as one
JSON line; a table follows. ``--peer moderngl`` renders the same workload with moderngl on
llvmpipe (OpenGL) in a separate process that never loads Vulkan (`vkrender.peers.process`)
and prints vkrender/peer ratios and how much the images differ; for each variant one peer
process runs half of its frames just before ours and another the other half just after.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .frame import Frame, save_png
from .passes.deferred import DeferredPass
from .peers.process import PeerProcessError, combine, run_peer
from .renderer import PreparedFrame, Renderer
from .scene.camera import Camera
from .scene.scene import Scene
from .scene.workloads import SPHERES_1080P_SIZE, spheres_1080p

VARIANTS = ("forward", "deferred", "forward+readback", "deferred+readback")


def _stats(samples_ms: list[float]) -> dict[str, float]:
    return {
        "ms_median": round(statistics.median(samples_ms), 3),
        "ms_min": round(min(samples_ms), 3),
        "ms_max": round(max(samples_ms), 3),
    }


def time_frames(
    step: Callable[[], object],
    frames: int,
    warmup: int,
    gpu: Callable[[], dict[str, float]] | None = None,
) -> dict[str, Any]:
    """Wall time, Python-thread CPU time and per-pass GPU time of ``frames`` calls."""
    for _ in range(warmup):
        step()
    wall: list[float] = []
    cpu: list[float] = []
    passes: dict[str, list[float]] = {}
    for _ in range(frames):
        c0, t0 = time.thread_time(), time.perf_counter()
        step()
        wall.append((time.perf_counter() - t0) * 1e3)
        cpu.append((time.thread_time() - c0) * 1e3)
        for name, ms in (gpu() if gpu else {}).items():
            passes.setdefault(name, []).append(ms)
    out: dict[str, Any] = dict(_stats(wall))
    out["frames"] = frames
    out["gpu_ms"] = {k: round(statistics.median(v), 3) for k, v in passes.items()}
    out["python_cpu_ms"] = round(statistics.median(cpu), 3)
    return out


def bench_variant(
    renderer: Renderer,
    scene: Scene,
    camera: Camera,
    variant: str,
    frames: int,
    warmup: int,
    bake_lights: bool = True,
) -> tuple[dict, Frame | None]:
    technique, _, rb = variant.partition("+")
    prepared: PreparedFrame = renderer.prepare(
        scene,
        camera,
        technique=technique,
        readback="color" if rb else False,
        bake_lights=bake_lights,
    )
    try:
        last = None
        if rb:
            prepared.run()
            last = prepared.frame()

            def step() -> None:
                prepared.run()
                prepared.frame(into=last)
        else:
            step = prepared.run
        result = time_frames(step, frames, warmup, prepared.gpu_ms)
        if last is None:
            prepared.commands.wait()
        features = prepared.buffers.features
        result["specialised"] = {
            "baked_lights": int(features.get("BAKED_LIGHTS", 0)),
            "shared_material": bool(features.get("SHARED_MATERIAL", 0)),
        }
        pass_ = prepared.pass_
        if isinstance(pass_, DeferredPass):
            result["lit_tiles"] = round(pass_.lit_tiles() / pass_.tile_count, 3)
        return result, last
    finally:
        prepared.close()


def bench_readback_copy(renderer: Renderer, scene: Scene, camera: Camera, frames: int) -> dict:
    """Host side of readback: copying the mapped RGBA8 frame out vs a numpy-to-numpy copy.

    The two copies alternate, one of each a frame, so both see the same machine state (timed
    one after the other, a sub-millisecond copy drifted by up to a third between them)."""
    prepared = renderer.prepare(scene, camera, readback="color")
    try:
        prepared.run()
        readback = prepared.readback
        assert readback is not None  # prepared with readback="color"
        mapped = readback.view("color")
        dst = np.empty_like(mapped)
        src = mapped.copy()
        t_map, t_np = [], []
        for i in range(frames + 2):  # two warm-up rounds
            t0 = time.perf_counter()
            np.copyto(dst, mapped)
            t1 = time.perf_counter()
            np.copyto(dst, src)
            t2 = time.perf_counter()
            if i >= 2:
                t_map.append((t1 - t0) * 1e3)
                t_np.append((t2 - t1) * 1e3)
    finally:
        prepared.close()
    ms_map, ms_np = statistics.median(t_map), statistics.median(t_np)
    return {
        "mapped_copy_ms": round(ms_map, 3),
        "numpy_copy_ms": round(ms_np, 3),
        "ratio": round(ms_map / max(ms_np, 1e-9), 3),
        "bytes": int(dst.nbytes),
        "frames": frames,
    }


def bench_culling(
    width: int, height: int, frames: int, warmup: int, device: str | None
) -> list[dict]:
    """Deferred lighting with many ranged lights: tiled culling vs brute force."""
    from .scene.workloads import many_lights

    rows = []
    with Renderer(width, height, device=device) as r:
        for count in (256, 1024):
            scene, camera = many_lights(count)
            for culling in ("tiled", "none"):
                p = r.prepare(scene, camera, technique="deferred", culling=culling, readback=False)
                try:
                    res = time_frames(p.run, frames, warmup, p.gpu_ms)
                finally:
                    p.close()
                rows.append(
                    {
                        "workload": f"many-lights-{count}",
                        "variant": f"deferred-{culling}",
                        "width": width,
                        "height": height,
                        "triangles": scene.triangle_count,
                        "lights": count,
                        **res,
                    }
                )
    return rows


def bench_brdf(count: int, frames: int, warmup: int) -> list[dict]:
    """Throughput of the BRDF evaluator (vkrender.brdf, its default device) on ``count``
    random configurations: packing, upload, the compute kernel and the copy back, as a user
    calls it; the warm-up pays for the pipeline."""
    from . import brdf

    rng = np.random.default_rng(1)

    def unit(k: int) -> np.ndarray:
        v = rng.normal(size=(k, 3))
        v[:, 2] = np.abs(v[:, 2])
        return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(np.float32)

    n = np.tile(np.array([0, 0, 1], dtype=np.float32), (count, 1))
    l, v = unit(count), unit(count)
    rows = []
    for model, params in (
        ("blinn_phong_normalized", {"kd": 0.5, "f0": 0.04, "shininess": 64.0}),
        ("ggx", {"kd": 0.5, "f0": 0.04, "roughness": 0.5}),
    ):

        def call(model: str = model, params: dict[str, Any] = params) -> None:
            brdf.evaluate(model, n, l, v, **params)

        res = time_frames(call, frames, max(warmup, 1))
        rows.append(
            {
                "workload": "brdf-evaluate",
                "variant": model,
                "samples": count,
                "msamples_per_s": round(count / res["ms_median"] / 1e3, 2),
                **res,
            }
        )
    return rows


def image_difference(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    d = np.abs(a[..., :3].astype(int) - b[..., :3].astype(int))
    return {
        "mean_abs_lsb": round(float(d.mean()), 4),
        "max_abs_lsb": int(d.max()),
        "pixels_over_2lsb": round(float((d.max(axis=-1) > 2).mean()), 5),
    }


def run(args: argparse.Namespace) -> list[dict]:
    width, height = args.size
    scene, camera = spheres_1080p()
    rows: list[dict] = []
    frames_out: dict[str, Frame] = {}

    def emit(row: dict) -> None:
        rows.append(row)
        print(json.dumps(row), flush=True)

    with Renderer(width, height, device=args.device) as r:
        info = r.device.info
        base = {
            "workload": "spheres-1080p",
            "width": width,
            "height": height,
            "triangles": scene.triangle_count,
            "lights": len(scene.lights),
            "device": info.name,
            "driver": f"{info.driver_name} {info.driver_info}",
            # Process-wide: the peer, in a process of its own, runs without it.
            "host_heap_kept": r.device.host_heap_kept,
        }
        for variant in args.variants:
            technique, _, rb = variant.partition("+")
            # One peer process runs half the peer's frames before ours and another the other
            # half after, so a drift of the machine's speed during the run (10-15 % within a
            # minute) weighs on both alike.
            before = args.frames // 2
            peer_runs: list[tuple[dict, np.ndarray]] = []
            if args.peer and before:
                peer_runs.append(_run_peer(args, variant, before))
            res, last = bench_variant(
                r, scene, camera, variant, args.frames, args.warmup, args.bake_lights
            )
            if args.peer:
                peer_runs.append(_run_peer(args, variant, args.frames - before))
            if technique not in frames_out:
                frames_out[technique] = last or r.render(
                    scene, camera, technique=technique, bake_lights=args.bake_lights
                )
            ours = {**base, "variant": variant, **res}
            if not args.peer:
                emit(ours)
                continue
            theirs = peer_result(variant, args, peer_runs, frames_out[technique].color)
            ours["vs_peer"] = {
                "median": round(ours["ms_median"] / theirs["ms_median"], 3),
                "min": round(ours["ms_min"] / theirs["ms_min"], 3),
                "peer": args.peer,
                "process": theirs["peer"]["process"],
            }
            emit(ours)
            emit({**base, **theirs})
        if "readback-copy" in args.micro:
            emit(
                {
                    **base,
                    "workload": "readback-rgba8",
                    "variant": "host-copy",
                    **bench_readback_copy(r, scene, camera, args.frames),
                }
            )
    if "culling" in args.micro:
        cw, ch = args.culling_size
        for row in bench_culling(cw, ch, args.frames, args.warmup, args.device):
            emit(
                {
                    **row,
                    "device": base["device"],
                    "driver": base["driver"],
                    "host_heap_kept": base["host_heap_kept"],
                }
            )
    if "brdf" in args.micro:
        for row in bench_brdf(1 << 20, args.frames, args.warmup):
            emit(
                {
                    **row,
                    "width": 0,
                    "height": 0,
                    "triangles": 0,
                    "lights": 0,
                    "device": base["device"],
                    "driver": base["driver"],
                    "host_heap_kept": base["host_heap_kept"],
                }
            )
    if args.save:
        for name, frame in frames_out.items():
            save_png(frame.color, Path(args.save) / f"spheres-1080p.{name}.png")
    return rows


def _run_peer(args: argparse.Namespace, variant: str, frames: int) -> tuple[dict, np.ndarray]:
    """``args.warmup`` untimed and ``frames`` timed frames of the peer, in a new process."""
    technique, _, rb = variant.partition("+")
    width, height = args.size
    return run_peer(
        technique, width, height, frames, args.warmup, readback=bool(rb), peer=args.peer
    )


def peer_result(
    variant: str, args: argparse.Namespace, runs: list[tuple[dict, np.ndarray]], ours: np.ndarray
) -> dict:
    """The peer's timed frames of one variant over its runs, and how far its last image is
    from ours."""
    technique = variant.partition("+")[0]
    res = combine([result for result, _ in runs])
    image = runs[-1][1]
    if args.save:
        save_png(image, Path(args.save) / f"spheres-1080p.{technique}.{args.peer}.png")
    return {
        **res,
        "variant": variant,
        "renderer": args.peer,
        "image_vs_vkrender": image_difference(image, ours),
    }


def table(rows: list[dict]) -> str:
    """The results as a fixed-width table, with vkrender/peer ratios where both ran."""
    lines = [
        f"{'workload':<20} {'variant':<20} {'renderer':<9} {'median ms':>10} "
        f"{'min':>9} {'max':>9} {'py cpu ms':>9} {'vs peer':>8}  gpu ms per pass"
    ]
    for r in rows:
        if "ms_median" not in r:
            lines.append(
                f"{r['workload']:<20} {r['variant']:<20} mapped copy "
                f"{r['mapped_copy_ms']:.2f} ms vs numpy copy {r['numpy_copy_ms']:.2f} "
                f"ms (ratio {r['ratio']:.2f}, {r['bytes']} bytes)"
            )
            continue
        who = r.get("renderer", "vkrender")
        ratio = f"{r['vs_peer']['median']:.2f}" if "vs_peer" in r else ""
        passes = ", ".join(f"{k} {v:.1f}" for k, v in r.get("gpu_ms", r.get("pass_ms", {})).items())
        lines.append(
            f"{r['workload']:<20} {r['variant']:<20} {who:<9} {r['ms_median']:>10.1f} "
            f"{r['ms_min']:>9.1f} {r['ms_max']:>9.1f} {r.get('python_cpu_ms', 0):>9.3f} "
            f"{ratio:>8}  {passes}"
        )
    peers = {(r["vs_peer"]["peer"], r["vs_peer"]["process"]) for r in rows if "vs_peer" in r}
    for peer, process in sorted(peers):
        lines.append(
            f"vs peer: vkrender median / {peer} median, the {peer} peer run in a "
            f"{process} process (half its frames just before ours, half just after)"
        )
    return "\n".join(lines)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 1920x1080, got {text!r}") from None
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}")
    return w, h


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="vkrender bench",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--size",
        type=_size,
        default=SPHERES_1080P_SIZE,
        help="render size WxH (default 1920x1080, the workload's size)",
    )
    p.add_argument("--frames", type=int, default=20, help="timed frames per result (>= 1)")
    p.add_argument("--warmup", type=int, default=2)
    p.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS))
    p.add_argument(
        "--micro",
        nargs="*",
        choices=("readback-copy", "culling", "brdf"),
        default=["readback-copy", "culling", "brdf"],
        help="micro-benchmarks to run (none: --micro with no names)",
    )
    p.add_argument(
        "--culling-size",
        type=_size,
        default=(960, 540),
        help="size of the light-culling micro-benchmark (default 960x540: brute "
        "force with 1024 lights takes ~8 s a frame at 1080p)",
    )
    p.add_argument(
        "--peer",
        choices=("moderngl",),
        default=None,
        help="also render with this peer, in a separate process, and print ratios",
    )
    p.add_argument("--save", type=Path, default=None, help="write each variant's last frame")
    p.add_argument("--json", type=Path, default=None, help="write the JSON lines to a file")
    p.add_argument(
        "--no-bake-lights",
        dest="bake_lights",
        action="store_false",
        help="read the lights from the light buffer instead of compiling them "
        "into the pipelines (to measure what baking buys)",
    )
    p.add_argument("--device", default=None)
    p.add_argument(
        "--stress",
        type=float,
        default=None,
        metavar="MINUTES",
        help="instead of the benchmark: random scenes, sizes and techniques for MINUTES, "
        "reporting frames, errors and RSS at the start and the end (vkrender.stress)",
    )
    p.add_argument("--seed", type=int, default=16, help="the stress run's random seed")
    p.add_argument(
        "--stress-warmup",
        type=float,
        default=60.0,
        metavar="SECONDS",
        help="random work before the stress run's RSS at the start is taken (default 60)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.stress is not None:
        return stress_main(args)
    if args.frames < 1:
        print("vkrender bench: error: --frames must be >= 1", file=sys.stderr)
        return 2
    try:
        rows = run(args)
    except PeerProcessError as exc:
        print(f"vkrender bench: error: {exc}", file=sys.stderr)
        return 1
    print()
    print(table(rows))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return 0


def stress_main(args: argparse.Namespace) -> int:
    """``--stress MINUTES``: one JSON line (also to ``--json``); exit 1 on any error."""
    from .stress import run_stress

    if not args.stress > 0:
        print("vkrender bench: error: --stress needs a positive number of minutes", file=sys.stderr)
        return 2
    report = run_stress(
        args.stress, args.device, args.seed, log=print, warmup_s=args.stress_warmup
    ).as_dict()
    line = json.dumps(report)
    print(line)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(line + "\n")
    return 1 if report["errors"] or report["warmup"]["errors"] else 0


if __name__ == "__main__":
    sys.exit(main())
