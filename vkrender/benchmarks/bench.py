"""The benchmark: ``vkrender bench`` / ``make bench`` / ``python -m
vkrender.benchmarks.bench``.

The standard workload's variants (SPEC §9) against the moderngl peer, then the
micro-benchmarks (`vkrender.benchmarks.micro`); every result one JSON line, then a table.
The options are in `vkrender.benchmarks.arguments` (its docstring says what each row
measures).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..frame import Frame
from ..io.images import save_png
from ..prepared import PreparedFrame
from ..renderer import Renderer
from ..scene.camera import Camera
from ..scene.scene import Scene
from ..scene.workloads import spheres_1080p
from .aov_bench import bench_aovs
from .arguments import build_parser
from .batch_benchmark import bench_batch
from .first_frame import bench_first_frame
from .media import bench_fog, bench_mirror, bench_water
from .micro import (
    bench_ao,
    bench_brdf,
    bench_cubemap,
    bench_culling,
    bench_ibl,
    bench_msaa,
    bench_occlusion,
    bench_readback_copy,
    bench_render_again,
    bench_shadows,
    bench_texture_upload,
    bench_textured,
    lit_tiles,
)
from .path_bench import bench_path, path_line
from .peers.process import PeerProcessError, combine, run_peer
from .peers.pyramid import GLPyramidError
from .pyramid_bench import bench_depth_pyramid
from .timing import cpu_name, image_difference, time_prepared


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
        result, last = time_prepared(prepared, bool(rb), frames, warmup)
        features = prepared.buffers.features
        result["specialised"] = {
            "baked_lights": int(features.get("BAKED_LIGHTS", 0)),
            "shared_material": bool(features.get("SHARED_MATERIAL", 0)),
        }
        result.update(lit_tiles(prepared))
        return result, last
    finally:
        prepared.close()


def run(args: argparse.Namespace) -> list[dict]:
    """Every row ``args`` asks for, each printed as a JSON line as soon as it is measured."""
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
            "float_filtering": r.device.float_filtering,
        }
        for variant in args.variants:
            _variant_rows(r, args, scene, camera, variant, base, frames_out, emit)
        _renderer_micro_rows(r, args, scene, camera, base, emit)
    _device_micro_rows(args, base, emit)
    if args.save:
        for name, frame in frames_out.items():
            save_png(frame.color, Path(args.save) / f"spheres-1080p.{name}.png")
    return rows


def _variant_rows(
    r: Renderer,
    args: argparse.Namespace,
    scene: Scene,
    camera: Camera,
    variant: str,
    base: dict,
    frames_out: dict[str, Frame],
    emit: Callable[[dict], None],
) -> None:
    """One variant of the standard workload, and the peer's rows beside it."""
    technique, _, rb = variant.partition("+")
    # One peer process runs half the peer's frames before ours and another the other
    # half after, so a drift of the machine's speed during the run (10-15 % within a
    # minute) weighs on both alike.
    before = args.frames // 2
    peer_runs: list[tuple[dict, np.ndarray]] = []
    if args.peer and before:
        peer_runs.append(_run_peer(args, variant, before))
    res, last = bench_variant(r, scene, camera, variant, args.frames, args.warmup, args.bake_lights)
    if args.peer:
        peer_runs.append(_run_peer(args, variant, args.frames - before))
    if technique not in frames_out:
        frames_out[technique] = last or r.render(
            scene, camera, technique=technique, bake_lights=args.bake_lights
        )
    ours = {**base, "variant": variant, **res}
    if not args.peer:
        emit(ours)
        return
    theirs = peer_result(variant, args, peer_runs, frames_out[technique].color)
    ours["vs_peer"] = {
        "median": round(ours["ms_median"] / theirs["ms_median"], 3),
        "min": round(ours["ms_min"] / theirs["ms_min"], 3),
        "peer": args.peer,
        "process": theirs["peer"]["process"],
    }
    emit(ours)
    emit({**base, **theirs})


def _renderer_micro_rows(
    r: Renderer,
    args: argparse.Namespace,
    scene: Scene,
    camera: Camera,
    base: dict,
    emit: Callable[[dict], None],
) -> None:
    """The micro-benchmarks that run on the workload's renderer."""
    if "textures" in args.micro:
        upload = bench_texture_upload(r, max(3, args.frames // 4))
        emit({**base, "workload": "texture-4096-rgba8", "variant": "upload+mips", **upload})
        for row in bench_textured(r, args.frames, args.warmup):
            emit({**base, "workload": "spheres-1080p-textured", **row})
    if "msaa" in args.micro:
        for row in bench_msaa(r, args.frames, args.warmup, args.device):
            emit({**base, "workload": "spheres-1080p-msaa", **row})
    if "ao" in args.micro:
        for row in bench_ao(r, args.frames, args.warmup, args.device):
            emit({**base, "workload": "spheres-1080p-ao", **row})
    if "shadows" in args.micro:
        for row in bench_shadows(r, args.frames, args.warmup):
            emit({**base, "workload": "spheres-1080p-shadows", **row})
    if "ibl" in args.micro:
        for row in bench_ibl(r, args.frames, args.warmup):
            emit({**base, "workload": "spheres-1080p-ibl", **row})
    if "fog" in args.micro:
        for row in bench_fog(r, args.frames, args.warmup):
            emit({**base, "workload": "spheres-1080p-fog", **row})
    if "mirror" in args.micro:
        for row in bench_mirror(r, args.frames, args.warmup):
            emit({**base, "workload": "spheres-1080p-mirror", **row})
    if "water" in args.micro:
        for row in bench_water(r, args.frames, args.warmup):
            emit({**base, "workload": "spheres-1080p-water", **row})
    if "readback-copy" in args.micro:
        copy = bench_readback_copy(r, scene, camera, args.frames)
        emit({**base, "workload": "readback-rgba8", "variant": "host-copy", **copy})


def _device_micro_rows(args: argparse.Namespace, base: dict, emit: Callable[[dict], None]) -> None:
    """The micro-benchmarks that make their own renderers or devices."""
    extra = {k: base[k] for k in ("device", "driver", "host_heap_kept", "float_filtering")}
    if "culling" in args.micro:
        cw, ch = args.culling_size
        for row in bench_culling(cw, ch, args.frames, args.warmup, args.device):
            emit({**row, **extra})
    if "hiz" in args.micro:
        sizes, peer = args.hiz_sizes, args.peer
        for row in bench_depth_pyramid(sizes, args.frames, args.warmup, args.device, peer):
            emit({**row, **extra})
    if "occlusion" in args.micro:
        ow, oh = args.occlusion_size
        for row in bench_occlusion(ow, oh, args.frames, args.warmup, args.device):
            emit({**row, **extra})
    if "cubemap" in args.micro:
        for row in bench_cubemap(512, args.frames, args.warmup, args.device):
            emit({**row, **extra})
    if "aovs" in args.micro:
        aw, ah = args.size
        for row in bench_aovs(aw, ah, args.frames, args.warmup, args.device):
            emit({**row, "cpu": cpu_name(), **extra})
    if "textures" in args.micro:
        emit({**bench_render_again(args.frames, args.warmup, args.device), **extra})
    if "first-frame" in args.micro:
        runs, side = args.first_frame_runs, args.first_frame_side
        for row in bench_first_frame(runs=runs, device=args.device, side=side):
            emit({**row, "cpu": cpu_name(), **extra})
    if "brdf" in args.micro:
        empty = {"width": 0, "height": 0, "triangles": 0, "lights": 0}
        for row in bench_brdf(1 << 20, args.frames, args.warmup):
            emit({**row, **empty, **extra})
    if "path" in args.micro:
        for row in bench_path(max(1, args.frames // 4), args.device, args.path_size):
            emit({**row, **extra})
    if "batch" in args.micro:
        for row in bench_batch(
            args.batch_frames,
            args.batch_size,
            rounds=args.batch_rounds,
            device=args.device,
            scenes=tuple(args.batch_scenes),
        ):
            emit({**row, "cpu": cpu_name(), **extra})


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


# A row's ratio column: vkrender / peer, or (the last of these it has) one of its own.
_RATIO_MARKS = (
    ("vs_six_passes", "*"),  # the method / six passes
    ("vs_untextured", "u"),  # textured / untextured
    ("vs_unshadowed", "s"),  # with shadows / without
    ("vs_no_environment", "e"),  # with the sky / without
    ("vs_no_fog", "f"),  # with fog / without
    ("vs_no_mirror", "m"),  # with the mirror / without
    ("vs_no_water", "w"),  # with water / without
    ("vs_colour", "v"),  # with the AOVs / colour only
    ("vs_gl", "g"),  # the depth pyramid / the lecture's GL passes
    ("vs_no_ao", "a"),  # with AO / without
    ("vs_run_frame", "r"),  # render() again / run() + frame()
)
# What a mark means, printed under the table when a row has one (in this order).
_FOOTNOTES = (
    ("vs_six_passes", "*: cube-room, the method's median over six_passes' (one pass per face)"),
    ("vs_unshadowed", "NNs: spheres-1080p with 4 shadow-casting lights / without (same technique)"),
    ("vs_no_environment", "NNe: spheres-1080p lit by the sky (IBL) / without an environment"),
    ("vs_no_fog", "NNf: spheres-1080p and a sun under height fog / without fog"),
    ("vs_no_mirror", "NNm: spheres-1080p with a planar mirror wall / without (forward)"),
    ("vs_no_water", "NNw: spheres-1080p with water over its ground / without (forward)"),
    ("vs_no_ao", "NNa: spheres-1080p deferred with screen-space AO / without"),
    ("vs_colour", "NNv: spheres-1080p with the AOVs / the colour-only frame (same technique)"),
    ("vs_gl", "NNg: depth pyramid / the lecture's GL passes (own process; vs_numpy in the JSON)"),
    ("vs_run_frame", "NNr: a second render() of the unchanged scene / prepared.run() + frame()"),
    ("vs_untextured", "NNu: spheres-1080p-textured median / spheres-1080p median (same technique)"),
)


def _other_row(r: dict) -> str | None:
    """The line of a row that is no timed frame (a refusal, an upload, a batch run, a
    mapped copy); None for a timed one."""
    head = f"{r['workload']:<20} {r['variant']:<20}"
    if "refused" in r:
        return f"{head} refused: {r['refused']}"
    if "upload_mips_ms" in r:
        return (
            f"{head} {r['upload_mips_ms']:.1f} ms vs "
            f"numpy copy {r['numpy_copy_ms']:.2f} ms (ratio {r['ratio']:.2f}, "
            f"{r['bytes']} bytes, {r['levels']} levels; GPU "
            + ", ".join(f"{k} {v:.1f}" for k, v in r["gpu_ms"].items())
            + f", host {r['host_ms']:.1f})"
        )
    if "first_frame_ms" in r:
        phases = ("load", "renderer", "maps", "pipelines", "upload_wait", "draw")
        return (
            f"{head} first frame {r['first_frame_ms']:.0f} ms ("
            + ", ".join(f"{p} {r[p + '_ms']:.0f}" for p in phases)
            + f"; import {r['import_ms']:.0f}, process cpu {r['cpu_ms']:.0f})"
        )
    if "write_ms_per_frame" in r:
        return (
            f"{head} {r['frames_per_s']:.0f} frames/s of "
            f"{r['frame_bytes']} bytes through Ray and written ({r['write_ms_per_frame']:.2f}"
            " ms a write)"
        )
    if "frames_per_s" in r:
        speedup = r["speedup_vs_sequential"]
        overhead = (
            f"; overhead {r['overhead_ms_per_frame']:.1f} ms a frame"
            if "overhead_ms_per_frame" in r
            else ""
        )
        return (
            f"{head} {r['frames_per_s']:.1f} frames/s "
            f"rendering ({speedup['rendering']:.2f}x sequential), "
            f"{r['command_frames_per_s']:.1f} over the command ({speedup['command']:.2f}x)"
            + overhead
        )
    if "build_ms_median" in r or "rays_per_s" in r:
        return path_line(r)
    if "ms_median" not in r:
        return (
            f"{head} mapped copy "
            f"{r['mapped_copy_ms']:.2f} ms vs numpy copy {r['numpy_copy_ms']:.2f} "
            f"ms (ratio {r['ratio']:.2f}, {r['bytes']} bytes)"
        )
    return None


def _timed_row(r: dict) -> str:
    """The line of a row of timed frames: median, range, Python CPU, ratio, GPU passes."""
    who = r.get("renderer", "vkrender")
    ratio = f"{r['vs_peer']['median']:.2f}" if "vs_peer" in r else ""
    for key, mark in _RATIO_MARKS:
        if key in r:
            ratio = f"{r[key]:.2f}{mark}"
    passes = ", ".join(f"{k} {v:.1f}" for k, v in r.get("gpu_ms", r.get("pass_ms", {})).items())
    return (
        f"{r['workload']:<20} {r['variant']:<20} {who:<9} {r['ms_median']:>10.1f} "
        f"{r['ms_min']:>9.1f} {r['ms_max']:>9.1f} {r.get('python_cpu_ms', 0):>9.3f} "
        f"{ratio:>8}  {passes}"
    )


def table(rows: list[dict]) -> str:
    """The results as a fixed-width table, with vkrender/peer ratios where both ran."""
    lines = [
        f"{'workload':<20} {'variant':<20} {'renderer':<9} {'median ms':>10} "
        f"{'min':>9} {'max':>9} {'py cpu ms':>9} {'vs peer':>8}  gpu ms per pass"
    ]
    for r in rows:
        other = _other_row(r)
        lines.append(other if other is not None else _timed_row(r))
    lines += [note for key, note in _FOOTNOTES if any(key in r for r in rows)]
    peers = {(r["vs_peer"]["peer"], r["vs_peer"]["process"]) for r in rows if "vs_peer" in r}
    for peer, process in sorted(peers):
        lines.append(
            f"vs peer: vkrender median / {peer} median, the {peer} peer run in a "
            f"{process} process (half its frames just before ours, half just after)"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if "--real-scenes" in argv:  # its own options (`vkrender.benchmarks.real_scenes`)
        from .real_scenes import main as real_scenes_main

        argv.remove("--real-scenes")
        return real_scenes_main(argv)
    args = build_parser().parse_args(argv)
    if args.stress is not None:
        return stress_main(args)
    if args.scaling:
        return scaling_main(args)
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
        args.stress,
        args.device,
        args.seed,
        log=print,
        warmup_s=args.stress_warmup,
        warmup_renderers=args.stress_warmup_renderers,
    ).as_dict()
    line = json.dumps(report)
    print(line)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(line + "\n")
    return 1 if report["errors"] or report["warmup"]["errors"] else 0


def scaling_main(args: argparse.Namespace) -> int:
    """``--scaling``: the sweep's and the pyramid's rows as JSON lines (also to ``--json``),
    then the fitted costs as a markdown table."""
    from .scaling import pyramid_rows, run_sweep, sweep_points
    from .scaling_plot import fit_table

    if args.scaling_frames < 1:
        print("vkrender bench: error: --scaling-frames must be >= 1", file=sys.stderr)
        return 2
    try:
        points = sweep_points(args.scaling_tessellations, args.scaling_sizes, args.scaling_lights)
    except ValueError as exc:
        print(f"vkrender bench: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text("")

    def emit(row: dict) -> None:
        line = json.dumps(row)
        print(line, flush=True)
        if args.json:
            with args.json.open("a") as f:
                f.write(line + "\n")

    frames, warmup = args.scaling_frames, args.scaling_warmup
    try:
        rows = run_sweep(
            points, args.scaling_variants, frames, warmup, args.device, args.peer, emit
        )
        pyramid = pyramid_rows(args.scaling_pyramid_sizes, frames, warmup, args.device, args.peer)
    except (PeerProcessError, GLPyramidError) as exc:
        print(f"vkrender bench: error: {exc}", file=sys.stderr)
        return 1
    for row in pyramid:
        emit(row)
    print()
    print(fit_table(rows + pyramid))
    return 0


if __name__ == "__main__":
    sys.exit(main())
