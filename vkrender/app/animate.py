"""``vkrender animate FILE -o DIR --fps F``: PNG frames of a glTF animation, posed at each
frame's time and drawn by one prepared frame (a pose re-records nothing: the instances'
matrices and the deformed meshes' weights and joints are rewritten before each run), with
a progress bar like ``turntable``'s, and optionally a GIF or an MP4 of them."""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..options import RASTER_TECHNIQUES, SHADING_MODES
from .cli_common import (
    allow_path_argument,
    check_folder,
    check_movie,
    fill_defaults,
    frame_names,
    frame_progress,
    make_renderer,
    mp4_encoder,
    msaa_argument,
    tone_arguments,
    write_movies,
)
from .view_options import add_view_arguments, apply_view


def frame_times(duration: float, fps: float, frames: int | None = None) -> np.ndarray:
    """The time in seconds of each frame: k / ``fps`` from 0, through ``duration`` (its
    last keyframe) unless ``frames`` says how many."""
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"--fps: expected a positive number, got {fps}")
    if frames is None:
        frames = int(math.floor(duration * fps + 1e-9)) + 1
    if frames < 1:
        raise ValueError(f"--frames: expected at least 1, got {frames}")
    return np.arange(frames, dtype=np.float64) / fps


def cmd_animate(args: argparse.Namespace) -> int:
    """Load the glTF, pose it at every frame's time, write ``frame_NNNN.png``."""
    from ..io import gltf
    from ..io.images import display_rgba8, save_image

    check_folder(args.out)
    check_movie(args.gif, ".gif", "--gif")
    check_movie(args.mp4, ".mp4", "--mp4")
    ffmpeg = mp4_encoder(args.mp4)
    if Path(args.file).suffix.lower() not in (".gltf", ".glb"):
        raise ValueError(f"animate poses a glTF file; {args.file!r} is not .gltf or .glb")
    if args.time is not None:
        raise ValueError(
            "--time poses one frame (vkrender render FILE --time T); animate renders from 0 "
            "through the animation's last keyframe (--fps, --frames)"
        )
    animation = 0 if args.animation is None else args.animation
    loaded = gltf.load(args.file, allowed=args.allow_path or (), animation=animation, time=0.0)
    for note in loaded.notes:
        print(f"vkrender: note: {Path(args.file).name}: {note}", file=sys.stderr)
    assert loaded.animation is not None  # load() checked the index against the file
    times = frame_times(loaded.animations[loaded.animation].duration, args.fps, args.frames)
    fill_defaults(args)  # a glTF names no render options: the defaults
    scene, camera = apply_view(args, loaded.scene, loaded.camera(None))
    names = frame_names(args.out, len(times))
    args.out.mkdir(parents=True, exist_ok=True)
    gif = []
    t0 = time.perf_counter()
    with make_renderer(args) as r:
        options = {"technique": args.technique, "shading": args.shading, "readback": "color"}
        with r.prepare(scene, camera, **options) as prepared:
            progress = frame_progress(list(zip(names, times, strict=True)), "animate")
            with progress:
                for name, t in progress:
                    loaded.pose(float(t))
                    prepared.run()
                    rgba = display_rgba8(prepared.frame().color, "rgba8")
                    save_image(rgba, name)
                    if args.gif is not None:
                        gif.append(rgba[:, :, :3].copy())
        r.device.check_validation()
        device_name = r.device.info.name
    elapsed = time.perf_counter() - t0
    written = write_movies(args, names, gif, ffmpeg)
    print(
        f"wrote {len(times)} frames of animation {loaded.animation} (0 to {times[-1]:.3f} s at "
        f"{args.fps:g} frames/s) to {', '.join(written)} ({args.width}x{args.height}, "
        f"{args.technique}) in {elapsed:.2f} s on {device_name}"
    )
    return 0


def add_animate_command(sub_parser: Callable[..., argparse.ArgumentParser]) -> None:
    """``vkrender animate``'s options."""
    a = sub_parser(
        "animate",
        help="render PNG frames of a glTF animation (and a GIF or MP4 of them)",
    )
    a.add_argument("file", metavar="FILE", help="a .gltf or .glb file with animations")
    a.add_argument(
        "-o", "--out", type=Path, required=True, metavar="DIR",
        help="folder for frame_0000.png, frame_0001.png, ... (created)",
    )  # fmt: skip
    a.add_argument("--fps", type=float, default=24.0, help="frames a second (default 24)")
    a.add_argument(
        "--frames", type=int, default=None, metavar="N",
        help="how many frames (default: from 0 through the animation's last keyframe)",
    )  # fmt: skip
    a.add_argument("--width", type=int, default=640)
    a.add_argument("--height", type=int, default=360)
    a.add_argument("--technique", choices=RASTER_TECHNIQUES, default=None)
    a.add_argument("--shading", choices=SHADING_MODES, default=None)
    tone_arguments(a)
    msaa_argument(a)
    allow_path_argument(a)
    add_view_arguments(a)  # with --animation N (default 0)
    a.add_argument("--gif", type=Path, default=None, help="also write the frames as this GIF")
    a.add_argument(
        "--mp4", type=Path, default=None,
        help="also write them as this H.264 MP4 (needs ffmpeg: on PATH, or pip install "
        "'vkrender[video]')",
    )  # fmt: skip
    a.set_defaults(func=cmd_animate)
