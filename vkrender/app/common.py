"""What the ``vkrender`` commands share: the options of the renderer they open (size,
device, tone curve, exposure, MSAA), a scene file's allowed folders, and the checks and
encoders of their outputs (folders, GIF / MP4 movies), and the scene a SCENE argument names."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..io.scene_sources import BUILTIN_SCENES

if TYPE_CHECKING:
    from ..renderer import Renderer


def defaults(
    args: argparse.Namespace, technique: str = "forward", shading: str = "phong"
) -> argparse.Namespace:
    """Fill --technique / --shading the command line left out."""
    args.technique = args.technique or technique
    args.shading = args.shading or shading
    return args


def tone_arguments(p: argparse.ArgumentParser) -> None:
    from ..tonemap import TONEMAPS

    p.add_argument(
        "--tonemap",
        choices=tuple(TONEMAPS),
        default="clamp",
        help="tone curve before the sRGB encode (default: clamp; see vkrender.tonemap)",
    )
    p.add_argument(
        "--exposure",
        type=float,
        default=0.0,
        metavar="EV",
        help="exposure in stops: radiance × 2^EV before the tone curve (default 0)",
    )


def allow_path_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--allow-path",
        action="append",
        type=Path,
        default=None,
        metavar="DIR",
        help="a folder the scene file may also read from (repeatable); by default a scene "
        "file reads only files in its own folder tree",
    )


def msaa_argument(p: argparse.ArgumentParser) -> None:
    from ..techniques.msaa import SAMPLE_COUNTS

    p.add_argument(
        "--msaa",
        type=int,
        choices=SAMPLE_COUNTS,
        default=1,
        metavar="N",
        help="multisample anti-aliasing, N samples per pixel (forward; default 1: none; "
        "`vkrender info` lists the counts the device offers)",
    )


def renderer(args: argparse.Namespace, **options: Any) -> Renderer:
    """The Renderer the command's size, device, tone, exposure and --msaa options ask for
    (``options``: others, such as the output format); a technique --msaa cannot apply to
    is refused before the device opens."""
    from ..renderer import Renderer
    from ..techniques.msaa import check_technique

    check_technique(args.technique, args.msaa)
    return Renderer(
        args.width,
        args.height,
        device=args.device,
        tonemap=args.tonemap,
        exposure=args.exposure,
        msaa=args.msaa,
        **options,
    )


def check_folder(folder: Path) -> None:
    """Refuse, before rendering, an output folder that is a file or lies under a folder
    this user may not write to."""
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"output folder {str(folder)!r} is a file; name a folder")
    above = folder.resolve()
    while not above.exists():
        above = above.parent
    if not above.is_dir() or not os.access(above, os.W_OK | os.X_OK):
        raise PermissionError(
            f"cannot write {str(folder)!r}: folder {str(above)!r} is not writable"
        )


def check_movie(path: Path | None, suffix: str, option: str) -> None:
    if path is None:
        return
    if path.suffix.lower() != suffix or path.is_dir():
        raise ValueError(f"{option} {str(path)!r}: expected a {suffix} file")
    check_folder(path.parent)


def encode_mp4(ffmpeg: str, pattern: Path, fps: float, out: Path) -> None:
    """H.264 (yuv420p, even sizes padded) of the numbered PNGs by the ffmpeg program,
    written beside ``out`` and renamed over it."""
    import subprocess

    from ..io.files import write_atomic_named

    def encode(name: str) -> None:
        proc = subprocess.run(
            [ffmpeg, "-loglevel", "error", "-y", "-framerate", str(fps), "-i", str(pattern),
             "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p",
             "-f", "mp4", name],
            capture_output=True,
            text=True,
        )  # fmt: skip
        if proc.returncode != 0:
            raise RuntimeError(f"ffmpeg failed to write {str(out)!r}: {proc.stderr.strip()}")

    write_atomic_named(out, encode)


def load_scene(args: argparse.Namespace):
    """The scene and camera to render: SCENE (a file or a built-in name) or --scene /
    --obj; a scene file's technique and shading fill in what the command line left out."""
    from ..io import scene_sources

    source = args.scene_path
    args.scene = args.scene_flag or (source if source in BUILTIN_SCENES else "default")
    if source is not None:
        if args.obj or args.scene_flag:
            raise ValueError("give SCENE or --scene / --obj, not both")
        if Path(source).suffix.lower() == ".obj":
            args.obj = Path(source)
    elif args.camera is not None:
        raise ValueError("--camera picks a glTF camera: give a .gltf, .glb or .toml SCENE")
    if args.obj:
        scene_sources.check(str(args.obj), args.camera)
        return (defaults(args), *scene_sources.obj_scene(args.obj))
    loaded = scene_sources.load(
        source or args.scene,
        args.camera,
        args.allow_path or (),
        animation=getattr(args, "animation", None),
        time=getattr(args, "time", None),
    )
    for note in loaded.notes:
        print(f"vkrender: note: {Path(str(source)).name}: {note}", file=sys.stderr)
    return (
        defaults(args, loaded.technique or "forward", loaded.shading or "phong"),
        loaded.scene,
        loaded.camera,
    )
