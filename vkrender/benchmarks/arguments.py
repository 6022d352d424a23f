"""The benchmark: ``python -m vkrender.benchmarks.bench`` / ``make bench`` / ``vkrender
bench``.

Runs the standard workload ``spheres-1080p`` (SPEC §9) in the variants forward, deferred,
forward+readback, deferred+readback, then micro-benchmarks (tiled vs brute-force deferred
lighting with 256 and 1024 ranged lights at ``--culling-size``; readback against a plain
numpy copy; BRDF evaluator throughput on 2^20 samples; the depth pyramid built both ways at
``--hiz-sizes`` against a GPU copy of the same depth; ``occluded-city`` with and without
occlusion culling at ``--occlusion-size``; the cube-map methods on ``cube-room``; upload +
mips of a 4096² RGBA8 texture against a numpy copy, and ``spheres-1080p-textured`` against
the untextured workload; forward with each MSAA count the device offers against one sample a
pixel; deferred with each screen-space AO method against none; each AOV alone and all four
against the colour-only frame, forward and deferred (`vkrender.benchmarks.aov_bench`);
``spheres-1080p`` and a sun under an exponential height fog against the same frames without
fog (`vkrender.benchmarks.media`), and with a planar mirror and with water against neither;
``--batch-frames`` frames of ``--batch-size`` rendered sequentially against ``vkrender
batch`` on two one-CPU Ray workers, each a whole command in its own process,
`vkrender.benchmarks.batch_benchmark`). Each result is a warm-up, then ``--frames`` timed
frames of a command buffer recorded once, reported as one JSON line; a table follows.
``--peer moderngl`` renders the same workload with moderngl on llvmpipe (OpenGL) in a
separate process that never loads Vulkan (`vkrender.benchmarks.peers.process`) and prints
vkrender/peer ratios and how much the images differ; for each variant one peer process runs
half of its frames just before ours and another the other half just after.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..options import RASTER_TECHNIQUES
from ..scene.workloads import SPHERES_1080P_SIZE
from .batch_benchmark import SCENES as BATCH_SCENES

VARIANTS = (*RASTER_TECHNIQUES, *(f"{t}+readback" for t in RASTER_TECHNIQUES))
MICRO = (
    "readback-copy",
    "culling",
    "cubemap",
    "brdf",
    "hiz",
    "occlusion",
    "textures",
    "shadows",
    "ibl",
    "fog",
    "mirror",
    "water",
    "msaa",
    "ao",
    "batch",
    "path",
    "aovs",
)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 1920x1080, got {text!r}") from None
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}")
    return w, h


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m vkrender.benchmarks.bench``."""
    p = argparse.ArgumentParser(
        prog="vkrender bench",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_arguments(p)
    p.add_argument("--device", default=None)
    return p


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The benchmark's options, on ``p`` (this module's parser, or ``vkrender bench``'s,
    which takes ``--device`` as every subcommand does)."""
    _workload_arguments(p)
    _micro_arguments(p)
    _stress_arguments(p)


def _workload_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--size",
        type=_size,
        default=SPHERES_1080P_SIZE,
        help="render size WxH (default 1920x1080, the workload's size)",
    )
    p.add_argument("--frames", type=int, default=20, help="timed frames per result (>= 1)")
    p.add_argument("--warmup", type=int, default=2)
    p.add_argument(
        "--variants",
        nargs="*",
        choices=VARIANTS,
        default=list(VARIANTS),
        help="variants of the standard workload to run (none: --variants with no names)",
    )
    p.add_argument(
        "--micro",
        nargs="*",
        choices=MICRO,
        default=list(MICRO),
        help="micro-benchmarks to run (none: --micro with no names)",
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


def _micro_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--path-size",
        type=_size,
        default=(640, 360),
        help="path micro-benchmark size, WxH (default 640x360)",
    )
    p.add_argument(
        "--culling-size",
        type=_size,
        default=(960, 540),
        help="size of the light-culling micro-benchmark (default 960x540: brute "
        "force with 1024 lights takes ~8 s a frame at 1080p)",
    )
    p.add_argument(
        "--hiz-sizes",
        type=_size,
        nargs="+",
        default=[(1920, 1080), (4096, 4096)],
        help="depth sizes of the depth-pyramid micro-benchmark",
    )
    p.add_argument(
        "--occlusion-size",
        type=_size,
        default=(1280, 720),
        help="size of the occlusion-culling micro-benchmark (occluded-city)",
    )
    p.add_argument(
        "--batch-size",
        type=_size,
        default=(320, 240),
        help="frame size of the batch micro-benchmark (default 320x240)",
    )
    p.add_argument(
        "--batch-frames",
        type=int,
        default=64,
        help="frames of the batch micro-benchmark: one orbit of the default scene (default 64)",
    )
    p.add_argument(
        "--batch-scenes",
        nargs="+",
        default=list(BATCH_SCENES),
        metavar="SCENE",
        help="scenes of the batch micro-benchmark (default: spheres-1080p default)",
    )
    p.add_argument(
        "--batch-rounds",
        type=int,
        default=2,
        help="runs of each side of the batch micro-benchmark, alternating (default 2)",
    )


def _stress_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--stress",
        type=float,
        default=None,
        metavar="MINUTES",
        help="instead of the benchmark: random scenes, sizes and techniques for MINUTES, "
        "reporting frames, errors and RSS at the start and the end (vkrender.benchmarks.stress)",
    )
    p.add_argument("--seed", type=int, default=16, help="the stress run's random seed")
    p.add_argument(
        "--stress-warmup",
        type=float,
        default=60.0,
        metavar="SECONDS",
        help="random work before the stress run's RSS at the start is taken (default 60)",
    )
    p.add_argument(
        "--stress-warmup-renderers",
        type=int,
        default=40,
        metavar="N",
        help="and at least this many renderers of it (default 40)",
    )
