"""What the ``vkrender`` commands share: a scene's [render] table under the flags (the
`RenderOptions` and `RendererSettings` a command renders with), the renderer they make,
the argument groups several commands take, and the checks of outputs before any work."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..io.files import output_type
from ..io.scene_sources import BUILTIN_SCENES
from ..options import (
    DEFERRED_OUTPUT_FORMATS,
    SAMPLE_COUNTS,
    TONEMAPS,
    RendererSettings,
    RenderOptions,
)

if TYPE_CHECKING:
    from ..renderer import Renderer


def load_scene(args: argparse.Namespace):
    """The scene and camera to render: SCENE (a file or a built-in name) or --scene /
    --obj; a scene file's [render] table fills in what the command line left out."""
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
        return (fill_defaults(args), *scene_sources.obj_scene(args.obj))
    loaded = scene_sources.load(
        source or args.scene,
        args.camera,
        args.allow_path or (),
        animation=getattr(args, "animation", None),
        time=getattr(args, "time", None),
    )
    for note in loaded.notes:
        print(f"vkrender: note: {Path(str(source)).name}: {note}", file=sys.stderr)
    return (fill_defaults(args, loaded.options, loaded.settings), loaded.scene, loaded.camera)


SETTING_ARGS = {
    "width": "width",
    "height": "height",
    "format": "output_format",
    "tonemap": "tonemap",
    "exposure": "exposure",
    "msaa": "msaa",
    "background": "background",
}


def fill_defaults(
    args: argparse.Namespace,
    options: RenderOptions | None = None,
    settings: RendererSettings | None = None,
) -> argparse.Namespace:
    """Fill the render options (--technique, --shading, --culling) and renderer settings
    (--width, --height, --format, --tonemap, --exposure, --msaa, --background) the command
    line left out (None) from a scene file's, else from the defaults."""
    options, settings = options or RenderOptions(), settings or RendererSettings()
    chosen = getattr(args, "technique", None) is not None
    for name in ("technique", "shading", "culling"):
        if getattr(args, name, 0) is None:
            setattr(args, name, getattr(options, name))
    for name, field in SETTING_ARGS.items():
        if getattr(args, name, 0) is None:
            setattr(args, name, getattr(settings, field))
    # The scene file asks for deferred frames, the command line for what only forward
    # renders: the command line wins, and says so.
    forward_only = "" if chosen or args.technique != "deferred" else _forward_only(args)
    if forward_only:
        note = f"note: {forward_only} renders forward (the scene asks for deferred)"
        print(note, file=sys.stderr)
        args.technique = "forward"
    if getattr(args, "ao", None) is None:
        # A scene file's AO applies to its deferred frames (a frame the command line makes
        # forward, or a cube map, has none; --ao none turns it off).
        deferred = args.technique == "deferred" and not getattr(args, "cubemap", False)
        args.ao = settings.ambient_occlusion if deferred else None
    return args


def _forward_only(args: argparse.Namespace) -> str:
    """The filled-in option of ``args`` only the forward technique renders ("" if none)."""
    if getattr(args, "msaa", 1) > 1:
        return f"--msaa {args.msaa}"
    fmt = getattr(args, "format", "rgba8")
    return "" if fmt in DEFERRED_OUTPUT_FORMATS else f"--format {fmt}"


def render_options(args: argparse.Namespace) -> RenderOptions:
    """The `RenderOptions` of the command's (filled-in) arguments."""
    return RenderOptions(
        technique=args.technique,
        shading=args.shading,
        culling=getattr(args, "culling", "tiled"),
        aovs=tuple(getattr(args, "aov", None) or ()),
    )


def renderer_settings(args: argparse.Namespace, **changes: Any) -> RendererSettings:
    """The `RendererSettings` of the command's (filled-in) arguments, with ``changes``
    (the output format of a command that has no --format)."""
    given = {f: getattr(args, a) for a, f in SETTING_ARGS.items() if hasattr(args, a)}
    return RendererSettings(**{**given, **changes})


def check_writable(path: Path, types: dict[str, str] | None = None) -> None:
    """Refuse, before rendering, an output the renderer could not write: a folder, an
    unknown extension (of ``types``, default every image type), or a place under a folder
    this user may not write to."""
    output_type(path) if types is None else output_type(path, types)
    folder = path.resolve().parent
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise PermissionError(f"cannot write {str(path)!r}: folder {str(folder)!r} is not writable")


def tone_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--tonemap",
        choices=TONEMAPS,
        default=None,
        help="tone curve before the sRGB encode (default: the scene file's, else clamp; "
        "see vkrender.tonemap)",
    )
    p.add_argument(
        "--exposure",
        type=float,
        default=None,
        metavar="EV",
        help="exposure in stops: radiance × 2^EV before the tone curve (default: the "
        "scene file's, else 0)",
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
    p.add_argument(
        "--msaa",
        type=int,
        choices=SAMPLE_COUNTS,
        default=None,
        metavar="N",
        help="multisample anti-aliasing, N samples per pixel (forward; default: the scene "
        "file's, else 1: none; `vkrender info` lists the counts the device offers)",
    )


def make_renderer(args: argparse.Namespace) -> Renderer:
    """The Renderer of the command's settings (`renderer_settings`) on its --device, with
    its AO (`ao_option`); a technique --msaa cannot apply to is refused before the device
    opens."""
    from ..renderer import Renderer
    from ..techniques.msaa import check_technique

    ambient_occlusion = ao_option(args)
    settings = renderer_settings(args)
    check_technique(args.technique, settings.msaa)
    return Renderer(
        settings.width,
        settings.height,
        output_format=settings.output_format,
        device=args.device,
        tonemap=settings.tonemap,
        exposure=settings.exposure,
        msaa=settings.msaa,
        ambient_occlusion=ambient_occlusion,
        background=settings.background,
    )


def ao_option(args: argparse.Namespace) -> Any:
    """The AO of --ao / --ao-radius (or of the scene file's [render] table; None without
    either, or with --ao none), checked before the device opens."""
    if getattr(args, "ao", None) in (None, "none"):
        return None
    from ..ao import AO
    from ..errors import OptionError

    if getattr(args, "cubemap", False):
        raise OptionError("--ao darkens frames; cube maps (--cubemap) are rendered without it")
    if args.technique != "deferred":
        raise OptionError(
            f"AO needs normals: use technique='deferred' (add --technique deferred; "
            f"{args.technique!r} writes no normal target)"
        )
    return AO(method=args.ao, radius=getattr(args, "ao_radius", AO.radius))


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


def check_file(path: Path | None, option: str) -> None:
    """Refuse, before any work, an ``option`` file that names a folder or lies under a
    folder this user may not write to."""
    if path is None:
        return
    if path.is_dir():
        raise ValueError(f"{option} {str(path)!r} is a folder; name a file")
    check_folder(path.parent)


def mp4_encoder(mp4: Path | None) -> str | None:
    """The ffmpeg program --mp4 needs (None without --mp4), found before rendering."""
    if mp4 is None:
        return None
    from .. import turntable

    program = turntable.ffmpeg_program()
    if program is None:
        raise ValueError(
            "--mp4 needs the ffmpeg program, and none was found on PATH: install it "
            "(Debian: apt-get install ffmpeg, or pip install 'vkrender[video]') or leave out "
            "--mp4 (--gif needs nothing more)"
        )
    return program


def encode_mp4(ffmpeg: str, frames: list[Path], fps: float, out: Path) -> None:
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


def frame_progress(items: Any, desc: str, total: int | None = None) -> Any:
    """A progress bar on stderr over ``items`` (frames done, elapsed, ETA, frames/s)."""
    from tqdm import tqdm

    return tqdm(
        items,
        total=total,
        desc=desc,
        unit=" frames",
        file=sys.stderr,
        bar_format="{desc}: {percentage:3.0f}%|{bar:20}| {n_fmt}/{total_fmt} "
        "[{elapsed} elapsed, ETA {remaining}, {rate_fmt}]",
    )


def write_gif(path: Path, frames: list[Any], fps: float) -> None:
    """``frames`` (RGB uint8) as a looping GIF at ``fps``, through the one write path."""
    from PIL import Image as PILImage

    from ..io.files import write_atomic

    images = [PILImage.fromarray(f, "RGB") for f in frames]
    duration = max(1, round(1000.0 / fps))
    write_atomic(
        path,
        lambda f: images[0].save(
            f, format="GIF", save_all=True, append_images=images[1:], duration=duration, loop=0
        ),
    )


def frame_names(folder: Path, count: int) -> list[Path]:
    """``frame_0000.png`` … in ``folder``: four digits, more where ``count`` needs them."""
    digits = max(4, len(str(count - 1)))
    return [folder / f"frame_{k:0{digits}d}.png" for k in range(count)]


def write_movies(
    args: argparse.Namespace, names: list[Path], gif: list[Any], ffmpeg: str | None
) -> list[str]:
    """The GIF (of ``gif``'s RGB frames) and the MP4 (of the PNG files ``names``) that
    ``--gif`` / ``--mp4`` ask for; the resolved paths written, the frames' folder first."""
    written = [str(args.out.resolve())]
    if args.gif is not None:
        write_gif(args.gif, gif, args.fps)
        written.append(str(args.gif.resolve()))
    if ffmpeg is not None:
        encode_mp4(ffmpeg, names, args.fps, args.mp4)
        written.append(str(args.mp4.resolve()))
    return written
