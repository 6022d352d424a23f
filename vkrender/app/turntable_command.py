"""``vkrender turntable``: PNG frames of a camera orbiting the scene, and a GIF or an MP4
of them."""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from pathlib import Path

from ..io.scene_sources import BUILTIN_SCENES
from ..options import RASTER_TECHNIQUES, SHADING_MODES
from .cli_common import (
    allow_path_argument,
    check_folder,
    check_movie,
    frame_names,
    frame_progress,
    load_scene,
    make_renderer,
    mp4_encoder,
    msaa_argument,
    tone_arguments,
    write_movies,
)


def cmd_turntable(args: argparse.Namespace) -> int:
    """``turntable SCENE -o DIR --frames N``: PNG frames of an orbit camera, as they come."""
    from .. import turntable
    from ..io.images import display_rgba8, save_image

    if args.frames < 1:
        raise ValueError(f"--frames: expected at least 1, got {args.frames}")
    if not math.isfinite(args.fps) or args.fps <= 0:
        raise ValueError(f"--fps: expected a positive finite number, got {args.fps}")
    check_folder(args.out)
    check_movie(args.gif, ".gif", "--gif")
    check_movie(args.mp4, ".mp4", "--mp4")
    ffmpeg = mp4_encoder(args.mp4)
    args.scene_flag, args.obj, args.camera = None, None, None
    args, scene, _ = load_scene(args)
    bounds = turntable.scene_bounds(scene)
    names = frame_names(args.out, args.frames)
    gif = []
    t0 = time.perf_counter()
    with make_renderer(args) as renderer:
        frames = turntable.render(
            renderer, scene, bounds, args.frames, args.shading, args.technique
        )
        progress = frame_progress(frames, "turntable", total=args.frames)
        with progress:
            for name, color in zip(names, progress, strict=True):
                rgba = display_rgba8(color, "rgba8")
                save_image(rgba, name)
                if args.gif is not None:
                    gif.append(rgba[:, :, :3].copy())
        renderer.device.check_validation()
        device_name = renderer.device.info.name
    elapsed = time.perf_counter() - t0
    written = write_movies(args, names, gif, ffmpeg)
    print(
        f"wrote {args.frames} frames to {', '.join(written)} ({args.width}x{args.height}, "
        f"{args.technique}, {args.shading} shading, {scene.triangle_count} triangles) in "
        f"{elapsed:.2f} s ({args.frames / elapsed:.2f} frames/s) on {device_name}"
    )
    return 0


def add_turntable_command(sub_parser: Callable[..., argparse.ArgumentParser]) -> None:
    """``vkrender turntable``'s options."""
    t = sub_parser(
        "turntable",
        help="render PNG frames of a camera orbiting the scene (and a GIF or MP4 of them)",
    )
    t.add_argument(
        "scene_path",
        metavar="SCENE",
        help="a .gltf, .glb, .obj or .toml file, or a built-in scene: " + ", ".join(BUILTIN_SCENES),
    )
    t.add_argument(
        "-o", "--out", type=Path, required=True, metavar="DIR",
        help="folder for frame_0000.png, frame_0001.png, ... (created)",
    )  # fmt: skip
    t.add_argument("--frames", type=int, default=36, metavar="N", help="frames (default 36)")
    t.add_argument("--width", type=int, default=640)
    t.add_argument("--height", type=int, default=360)
    t.add_argument(
        "--technique",
        choices=RASTER_TECHNIQUES,
        default=None,
        help="default: the scene file's, else forward",
    )
    t.add_argument(
        "--shading",
        choices=SHADING_MODES,
        default=None,
        help="default: the scene file's, else phong",
    )
    tone_arguments(t)
    msaa_argument(t)
    allow_path_argument(t)
    t.add_argument("--gif", type=Path, default=None, help="also write the frames as this GIF")
    t.add_argument(
        "--mp4", type=Path, default=None,
        help="also write them as this H.264 MP4 (needs ffmpeg: on PATH, or pip install "
        "'vkrender[video]')",
    )  # fmt: skip
    t.add_argument("--fps", type=float, default=24.0, help="GIF / MP4 frame rate (default 24)")
    t.set_defaults(func=cmd_turntable)
