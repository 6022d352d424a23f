"""Progressive path tracing with a progress bar: the command line's ``--technique path``.

`render` runs a prepared path frame a few samples at a time until it holds the samples
asked for, showing on stderr the samples done, samples a pixel per second and an estimate
of the noise left: the standard error of the image's mean radiance relative to it
(√(Σ variance) / Σ mean over the pixels), which halves when the samples quadruple.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

import numpy as np

from ..frame import Frame
from ..scene.camera import Camera
from ..scene.scene import Scene

if TYPE_CHECKING:
    from ..renderer import Renderer

CHUNK = 8
"""Most samples a pixel one run traces between updates of the bar."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--samples``, ``--bounces``, ``--seed`` and ``--quiet`` of ``vkrender render``."""
    parser.add_argument(
        "--samples", type=int, default=64, help="path: samples a pixel (default 64)"
    )
    parser.add_argument(
        "--bounces", type=int, default=8, help="path: bounces a path, 1 = direct light (default 8)"
    )
    parser.add_argument("--seed", type=int, default=0, help="path: random seed (default 0)")
    parser.add_argument("--quiet", action="store_true", help="path: no progress bar")


def check_args(args: argparse.Namespace) -> None:
    """ValueError for path options or an output the path technique cannot give, before the
    device opens."""
    from ..options import RenderOptions
    from ..techniques.path_tracing import check_output

    RenderOptions(
        technique="path",
        samples=args.samples,
        bounces=args.bounces,
        seed=args.seed,
        aovs=tuple(args.aov or ()),
    )
    check_output(args.format)
    if args.cubemap or args.debug_views:
        raise ValueError("--technique path renders frames: no --cubemap or --debug-views")
    if args.background == "transparent":
        raise ValueError("--technique path writes opaque pixels: no --background transparent")


def render_args(
    renderer: Renderer, scene: Scene, camera: Camera, args: argparse.Namespace
) -> Frame:
    """`render` with the command line's ``--samples``, ``--bounces``, ``--seed``, ``--quiet``."""
    return render(renderer, scene, camera, args.samples, args.bounces, args.seed, args.quiet)


def chunk_of(samples: int) -> int:
    """Samples a run: the largest divisor of ``samples`` up to CHUNK (every run alike)."""
    return max(d for d in range(1, CHUNK + 1) if samples % d == 0)


def remaining_noise(frame: Frame) -> float:
    """The relative standard error of the frame's mean radiance (0 for a black image)."""
    assert frame.linear is not None and frame.variance is not None
    total = float(np.sum(frame.linear[..., :3], dtype=np.float64))
    if total <= 0.0:
        return 0.0
    return float(np.sqrt(np.sum(frame.variance, dtype=np.float64))) / total


def render(
    renderer: Renderer,
    scene: Scene,
    camera: Camera,
    samples: int,
    bounces: int,
    seed: int,
    quiet: bool = False,
) -> Frame:
    """Path-trace ``samples`` samples a pixel in runs of `chunk_of` samples, with a tqdm
    bar on stderr unless ``quiet``."""
    from tqdm import tqdm

    chunk = chunk_of(samples) if isinstance(samples, int) and samples > 0 else samples
    with renderer.prepare(
        scene, camera, technique="path", samples=chunk, bounces=bounces, seed=seed
    ) as prepared:
        bar = tqdm(
            total=samples,
            unit="spp",
            desc="path tracing",
            file=sys.stderr,
            disable=quiet,
            dynamic_ncols=True,
        )
        with bar:
            while prepared.samples < samples:
                prepared.run()
                bar.update(chunk)
                if not quiet:
                    bar.set_postfix(noise=f"{remaining_noise(prepared.frame()):.2%}")
        return prepared.frame()
