"""``vkrender turntable``: PNG frames of a camera orbiting the scene, and a GIF or an MP4
of them."""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from .cli_common import check_folder, check_movie, load_scene, make_renderer


def cmd_turntable(args: argparse.Namespace) -> int:
    """``turntable SCENE -o DIR --frames N``: PNG frames of an orbit camera, as they come."""
    from tqdm import tqdm

    from .. import turntable
    from ..io.files import write_atomic
    from ..io.images import display_rgba8, save_image

    if args.frames < 1:
        raise ValueError(f"--frames: expected at least 1, got {args.frames}")
    if not math.isfinite(args.fps) or args.fps <= 0:
        raise ValueError(f"--fps: expected a positive finite number, got {args.fps}")
    check_folder(args.out)
    check_movie(args.gif, ".gif", "--gif")
    check_movie(args.mp4, ".mp4", "--mp4")
    ffmpeg = turntable.ffmpeg_program() if args.mp4 is not None else None
    if args.mp4 is not None and ffmpeg is None:
        raise ValueError(
            "--mp4 needs the ffmpeg program, and none was found on PATH: install it "
            "(Debian: apt-get install ffmpeg, or pip install 'vkrender[video]') or leave out "
            "--mp4 (--gif needs nothing more)"
        )
    args.scene_flag, args.obj, args.camera = None, None, None
    args, scene, _ = load_scene(args)
    bounds = turntable.scene_bounds(scene)
    digits = max(4, len(str(args.frames - 1)))
    names = [args.out / f"frame_{k:0{digits}d}.png" for k in range(args.frames)]
    gif = []
    t0 = time.perf_counter()
    with make_renderer(args) as renderer:
        frames = turntable.render(
            renderer, scene, bounds, args.frames, args.shading, args.technique
        )
        progress = tqdm(
            frames,
            total=args.frames,
            desc="turntable",
            unit=" frames",
            file=sys.stderr,
            bar_format="{desc}: {percentage:3.0f}%|{bar:20}| {n_fmt}/{total_fmt} "
            "[{elapsed} elapsed, ETA {remaining}, {rate_fmt}]",
        )
        with progress:
            for name, color in zip(names, progress, strict=True):
                rgba = display_rgba8(color, "rgba8")
                save_image(rgba, name)
                if args.gif is not None:
                    gif.append(rgba[:, :, :3].copy())
        renderer.device.check_validation()
        device_name = renderer.device.info.name
    elapsed = time.perf_counter() - t0
    written = [str(args.out.resolve())]
    if args.gif is not None:
        from PIL import Image as PILImage

        images = [PILImage.fromarray(f, "RGB") for f in gif]
        duration = max(1, round(1000.0 / args.fps))
        write_atomic(
            args.gif,
            lambda f: images[0].save(
                f, format="GIF", save_all=True, append_images=images[1:], duration=duration,
                loop=0,
            ),
        )  # fmt: skip
        written.append(str(args.gif.resolve()))
    if args.mp4 is not None:
        assert ffmpeg is not None
        _encode_mp4(ffmpeg, names, args.fps, args.mp4)
        written.append(str(args.mp4.resolve()))
    print(
        f"wrote {args.frames} frames to {', '.join(written)} ({args.width}x{args.height}, "
        f"{args.technique}, {args.shading} shading, {scene.triangle_count} triangles) in "
        f"{elapsed:.2f} s ({args.frames / elapsed:.2f} frames/s) on {device_name}"
    )
    return 0


def _encode_mp4(ffmpeg: str, frames: list[Path], fps: float, out: Path) -> None:
    """H.264 (yuv420p, even sizes padded) of the PNG files ``frames`` (this run's, in
    order: never a pattern, which would take in an older, longer run's frames too) by the
    ffmpeg program, fed to it through a pipe, written beside ``out`` and renamed over it."""
    import signal
    import subprocess
    import tempfile

    from ..io.files import write_atomic_named

    def encode(name: str) -> None:
        with tempfile.TemporaryFile() as errors:
            proc = subprocess.Popen(
                [ffmpeg, "-loglevel", "error", "-y", "-f", "image2pipe", "-c:v", "png",
                 "-framerate", str(fps), "-i", "pipe:0",
                 "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt",
                 "yuv420p", "-f", "mp4", name],
                stdin=subprocess.PIPE,
                stdout=subprocess.DEVNULL,
                stderr=errors,
            )  # fmt: skip
            assert proc.stdin is not None
            try:
                for frame in frames:
                    proc.stdin.write(frame.read_bytes())
                proc.stdin.close()
            except BrokenPipeError:
                pass  # ffmpeg stopped early: its status and message say why
            code = proc.wait()
            errors.seek(0)
            message = errors.read().decode(errors="replace").strip()
        if code < 0:  # a signal: SIGXFSZ past a file-size limit, say
            message = f"killed by {signal.Signals(-code).name} ({signal.strsignal(-code)})"
        if code != 0:
            raise RuntimeError(f"ffmpeg failed to write {str(out)!r}: {message}")

    write_atomic_named(out, encode)
