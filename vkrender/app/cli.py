"""The ``vkrender`` command: render scenes to PNG, JPEG, EXR or NPY, orbit them in turntables,
play glTF animations (``animate``), describe the device, write the lecture's colour figures,
and run the gallery and the benchmark."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

import numpy as np

from ..io.files import LINEAR_TYPES
from ..io.scene_sources import BUILTIN_SCENES
from ..options import (
    AO_METHODS,
    AOVS,
    BACKGROUNDS,
    CUBE_METHODS,
    CULLING_MODES,
    OUTPUT_FORMATS,
    SHADING_MODES,
    TECHNIQUES,
)
from . import path_progress
from .animate import add_animate_command
from .cli_common import (
    allow_path_argument,
    ao_option,
    check_file,
    check_folder,
    check_writable,
    load_scene,
    make_renderer,
    msaa_argument,
    render_options,
    tone_arguments,
)
from .turntable_command import add_turntable_command
from .view_options import add_view_arguments, apply_view


def cmd_render(args: argparse.Namespace) -> int:
    check_writable(args.out)
    args, scene, camera = load_scene(args)
    scene, camera = apply_view(args, scene, camera)
    if args.debug_views and args.technique != "deferred":
        raise ValueError("--debug-views shows the G-buffer: add --technique deferred")
    if args.cubemap and args.msaa > 1:
        raise ValueError("--msaa anti-aliases frames; cube maps (--cubemap) are not multisampled")
    ao_option(args)  # its errors before the device opens
    if args.cubemap and (args.aov or args.camera_json or args.background != "scene"):
        raise ValueError("--aov, --camera-json and --background are for frames, not --cubemap")
    if args.technique == "path":  # checked before the device opens
        path_progress.check_args(args)
    if args.cubemap:
        if args.out.suffix.lower() in LINEAR_TYPES:
            raise ValueError(f"--cubemap writes a PNG cross; {str(args.out)!r} is not .png")
        return _render_cubemap(args, scene, camera)
    aovs = tuple(args.aov or ())
    if args.camera_json is not None:
        check_writable(args.camera_json, {".json": "JSON"})
    t0 = time.perf_counter()
    with make_renderer(args) as renderer:
        if args.technique == "path":
            frame = path_progress.render_args(renderer, scene, camera, args)
        else:
            frame = renderer.render(scene, camera, render_options(args))
        renderer.device.check_validation()
        from ..io.aov_files import save_camera_json, save_with_aovs

        path, *extra = save_with_aovs(frame, args.out, aovs, args.format, args.exr_type)
        if args.camera_json is not None:
            extra.append(save_camera_json(camera, args.width, args.height, args.camera_json))
        if extra:
            print("also wrote: " + ", ".join(str(p) for p in extra))
        if args.debug_views:
            depth = frame.depth
            if not frame.gbuffer or depth is None:
                raise ValueError("--debug-views shows the G-buffer: add --technique deferred")
            from ..gbuffer_views import write_debug_views

            views = write_debug_views(
                frame.gbuffer,
                camera.linearize_depth(np.where(depth < 1.0, depth, np.nan)),
                path.parent,
                path.stem,
            )
            print("debug views: " + ", ".join(str(v) for v in views))
        name = renderer.device.info.name
    elapsed = time.perf_counter() - t0
    print(
        f"wrote {path.resolve()} ({args.width}x{args.height}, {args.technique}, "
        f"{args.shading} shading, "
        f"{scene.triangle_count} triangles, {len(scene.lights)} lights) "
        f"in {elapsed:.2f} s on {name}"
    )
    return 0


def _render_cubemap(args: argparse.Namespace, scene, camera) -> int:
    """``render --cubemap``: the six faces seen from the camera's eye, as a labelled cross."""
    from ..io.images import cube_cross, save_png
    from ..renderer import Renderer

    if args.scene_path in (None, "default") and args.scene == "default" and not args.obj:
        from ..scene.scene import default_scene

        scene = default_scene(textures=False)[0]  # cube maps draw no texture maps yet
    t0 = time.perf_counter()
    size = args.cube_size
    with Renderer(size, size, output_format=args.format, device=args.device) as renderer:
        faces = renderer.render_cubemap(
            scene, camera.eye, size, method=args.cube_method, near=camera.near, far=camera.far
        )
        renderer.device.check_validation()
        path = save_png(cube_cross(faces), args.out)
        name = renderer.device.info.name
    print(
        f"wrote {path.resolve()} (cube map, 6 faces of {size}x{size} from "
        f"{tuple(float(v) for v in camera.eye)}, method {args.cube_method}) in "
        f"{time.perf_counter() - t0:.2f} s on {name}"
    )
    return 0


def cmd_batch(args: argparse.Namespace) -> int:
    """``batch JOBS -o DIR``: every frame of the job files, once, resumable."""
    from ..batch import BatchError, render_many
    from ..batch.manifest import Manifest

    check_folder(args.out)
    check_file(args.report, "--report")
    try:
        result = render_many(
            args.jobs,
            args.out,
            workers=args.workers,
            address=args.address,
            cpus_per_worker=args.cpus_per_worker,
            device=args.device,
            progress=not args.quiet,
            allowed=args.allow_path or (),
        )
    except BatchError as exc:
        print(f"vkrender: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        done = len(Manifest(args.out).entries)
        print(
            f"vkrender: interrupted; {args.out / 'manifest.jsonl'} keeps the {done} files "
            "written: run the same command again to render the rest",
            file=sys.stderr,
        )
        return 130
    for source, notes in result.notes.items():
        print(
            "\n".join(f"vkrender: note: {Path(source).name}: {n}" for n in notes), file=sys.stderr
        )
    if args.report is not None:
        import json

        from ..io.files import write_atomic

        text = json.dumps(result.as_dict(), indent=2) + "\n"
        write_atomic(args.report, lambda f: f.write(text.encode()))
    if not result.rendered:
        print(
            f"nothing to render: all {result.skipped} frames are in {args.out / 'manifest.jsonl'}"
        )
        return 0
    print(
        f"rendered {result.rendered} frames to {args.out.resolve()} in {result.elapsed:.2f} s"
        f" ({result.frames_per_second:.2f} frames/s) on {result.workers} worker(s), "
        f"{result.setup:.2f} s to start; {result.skipped} already done"
        + (f"; {result.restarted} worker(s) restarted" if result.restarted else "")
    )
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    import json

    from ..gpu.device import Device
    from . import device_report

    with Device(args.device) as dev:
        report = device_report.report(dev)
    print(json.dumps(report, indent=2) if args.json else device_report.text(report))
    return 0


def cmd_gallery(args: argparse.Namespace) -> int:
    from .gallery import write_gallery

    t0 = time.perf_counter()
    paths = write_gallery(args.out, size=args.size, device=args.device, sheets=args.sheet)
    print(f"wrote {', '.join(str(p.resolve()) for p in paths)} in {time.perf_counter() - t0:.2f} s")
    return 0


def cmd_figure(args: argparse.Namespace) -> int:
    from ..figures import save_figure

    t0 = time.perf_counter()
    out = args.out or Path("out") / f"figure_{args.name}.png"
    path = save_figure(args.name, out, args.width, args.height, device=args.device)
    print(f"wrote {path.resolve()} in {time.perf_counter() - t0:.2f} s")
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (``vkrender: error: ...``, exit status 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"vkrender: error: {message} (see {self.prog} --help)\n")


def cmd_bench(args: argparse.Namespace) -> int:
    """``vkrender bench ...``: the benchmark's own command line, ``--device`` passed on."""
    from ..benchmarks.bench import main as bench_main

    device = [] if args.device is None else ["--device", str(args.device)]
    return bench_main([*device, *args.rest])


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="vkrender", description=__doc__)
    device_help = "Vulkan device index or name substring (default: lavapipe)"
    parser.add_argument("--device", default=None, help=device_help)
    # Every subcommand takes --device too (after its name); SUPPRESS keeps the global one.
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--device", default=argparse.SUPPRESS, help=device_help)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    add = sub.add_parser

    def sub_parser(name: str, **kwargs: object) -> argparse.ArgumentParser:
        return add(name, parents=[common], **kwargs)  # type: ignore[arg-type, list-item]

    _render_command(sub_parser)
    add_turntable_command(sub_parser)
    add_animate_command(sub_parser)
    _batch_command(sub_parser)
    _bench_command(sub_parser)
    _info_command(sub_parser)
    _gallery_command(sub_parser)
    _figure_command(sub_parser)
    return parser


# Long on purpose: one declaration per option of `vkrender render`, in --help's order.
def _render_command(sub_parser: Callable[..., argparse.ArgumentParser]) -> None:
    """``vkrender render``'s options."""
    r = sub_parser("render", help="render a scene to PNG, JPEG, EXR or NPY (by --out's extension)")
    r.add_argument(
        "scene_path",
        nargs="?",
        default=None,
        metavar="SCENE",
        help="a .gltf, .glb, .obj or .toml file, or a built-in scene: "
        + ", ".join(BUILTIN_SCENES)
        + " (default: default)",
    )
    r.add_argument(
        "--scene",
        dest="scene_flag",
        choices=BUILTIN_SCENES,
        default=None,
        help="a built-in scene (as SCENE)",
    )
    r.add_argument("--obj", type=Path, default=None, help="render this OBJ mesh instead")
    r.add_argument(
        "-o",
        "--out",
        type=Path,
        default=Path("out/render.png"),
        help=".png or .jpg/.jpeg (the display image; JPEG without alpha), .exr or .npy "
        "(the linear RGBA radiance before clamping: EXR half or float, NPY float32)",
    )
    r.add_argument(
        "--exr-type",
        choices=("half", "float"),
        default="half",
        help="pixel type of an .exr output (default: half)",
    )
    r.add_argument("--width", type=int, default=None, help="default: the scene file's, else 1280")
    r.add_argument("--height", type=int, default=None, help="default: the scene file's, else 720")
    r.add_argument(
        "--camera",
        type=int,
        default=None,
        metavar="N",
        help="glTF camera N (default: camera 0, or a rig framing the scene); for a .toml "
        "scene, camera N of its first glTF object",
    )
    r.add_argument(
        "--shading",
        choices=SHADING_MODES,
        default=None,
        help="default: the scene file's, else phong",
    )
    r.add_argument(
        "--format",
        default=None,
        choices=OUTPUT_FORMATS,
        help="default: the scene file's, else rgba8",
    )
    r.add_argument(
        "--technique",
        choices=TECHNIQUES,
        default=None,
        help="default: the scene file's, else forward; path: Monte Carlo path tracing",
    )
    path_progress.add_arguments(r)
    r.add_argument(
        "--culling",
        choices=CULLING_MODES,
        default=None,
        help="deferred light culling (default: the scene file's, else tiled)",
    )
    tone_arguments(r)
    msaa_argument(r)
    allow_path_argument(r)
    r.add_argument(
        "--ao",
        choices=(*AO_METHODS, "none"),
        default=None,
        help="screen-space ambient occlusion of the indirect light (deferred frames; "
        "default: the scene file's, else none)",
    )
    r.add_argument(
        "--ao-radius",
        type=float,
        default=0.5,
        metavar="R",
        help="world units within which geometry occludes (default 0.5)",
    )
    add_view_arguments(r)
    r.add_argument(
        "--aov",
        action="append",
        choices=AOVS,
        default=None,
        help="also write this per-pixel output (repeatable): OUT.<aov>.npy beside the "
        "image, or layers of the same file when --out is .exr",
    )
    r.add_argument(
        "--background",
        choices=BACKGROUNDS,
        default=None,
        help="transparent: alpha 0 where no surface (straight alpha; default: the scene "
        "file's, else scene)",
    )
    r.add_argument(
        "--camera-json",
        type=Path,
        default=None,
        metavar="PATH",
        help="also write the camera: K, pose (camera-to-world, OpenCV and OpenGL axes), "
        "size, near and far",
    )
    r.add_argument(
        "--debug-views",
        action="store_true",
        help="also write each G-buffer attachment as PNG (deferred)",
    )
    r.add_argument(
        "--cubemap",
        action="store_true",
        help="render the six cube-map faces seen from the camera's eye, as a labelled cross",
    )
    r.add_argument("--cube-size", type=int, default=256, help="cube face size (default 256)")
    r.add_argument(
        "--cube-method",
        choices=CUBE_METHODS,
        default="vertex",
        help="how the faces are layered (default: vertex)",
    )
    r.set_defaults(func=cmd_render)


def _batch_command(sub_parser: Callable[..., argparse.ArgumentParser]) -> None:
    """``vkrender batch``'s options."""
    j = sub_parser(
        "batch",
        help="render every scene x view x size of TOML job files, on Ray workers or in-process",
    )
    j.add_argument(
        "jobs", nargs="+", type=Path, metavar="JOBS",
        help="job files (TOML; see vkrender.batch.jobs for their keys)",
    )  # fmt: skip
    j.add_argument(
        "-o", "--out", type=Path, required=True, metavar="DIR",
        help="output folder: JOB/SCENE/WxH-TECHNIQUE/VIEW.FORMAT and manifest.jsonl",
    )  # fmt: skip
    j.add_argument(
        "--workers", type=int, default=None, metavar="N",
        help="renderers at once (default: one per CPU of the Ray cluster or this machine); "
        "1 without --address renders in this process, without Ray",
    )  # fmt: skip
    j.add_argument(
        "--address", default=None, metavar="HOST:PORT", type=_cluster_address,
        help="a running Ray cluster's head (default: RAY_ADDRESS, else a local Ray started "
        "for the command)",
    )  # fmt: skip
    j.add_argument(
        "--cpus-per-worker", type=int, default=1, metavar="C",
        help="Ray CPUs (and lavapipe threads) per worker (default 1)",
    )  # fmt: skip
    j.add_argument("--quiet", action="store_true", help="no progress bar")
    allow_path_argument(j)
    j.add_argument(
        "--report", type=Path, default=None, metavar="FILE",
        help="also write what the batch did as JSON: frames, workers, seconds per phase",
    )  # fmt: skip
    j.set_defaults(func=cmd_batch)


def _bench_command(sub_parser: Callable[..., argparse.ArgumentParser]) -> None:
    """``vkrender bench``'s options."""
    # The benchmark parses its own options (vkrender.benchmarks.arguments), imported only
    # when it runs: the rest of the command line never loads the benchmarks.
    b = sub_parser("bench", help="run the benchmark (see: vkrender bench --help)", add_help=False)
    b.set_defaults(func=cmd_bench, bench_args=True)


def _info_command(sub_parser: Callable[..., argparse.ArgumentParser]) -> None:
    """``vkrender info``'s options."""
    i = sub_parser(
        "info",
        help="print the Vulkan device vkrender would use: driver, limits, formats, features",
    )
    i.add_argument("--json", action="store_true", help="print it as one JSON object")
    i.set_defaults(func=cmd_info)


def _gallery_command(sub_parser: Callable[..., argparse.ArgumentParser]) -> None:
    """``vkrender gallery``'s options."""
    g = sub_parser(
        "gallery",
        help="write PNG sheets of the BRDF models, the F0 presets, the glTF assets and the "
        "colour figures",
    )
    g.add_argument("--out", type=Path, default=Path("out/gallery"), help="output folder")
    g.add_argument("--size", type=int, default=160, help="pixels per sphere (default: 160)")
    g.add_argument(
        "--sheet",
        action="append",
        choices=("brdf_models", "f0_presets", "assets", "colour", "path_tracing", "media"),
        default=None,
        help="write only this sheet (repeatable; default: all six)",
    )
    g.set_defaults(func=cmd_gallery)


def _cluster_address(text: str) -> str:
    """``--address``: HOST:PORT (or ray://HOST:PORT) with a port in 1..65535, checked as
    the command line is read."""
    from ..batch.pools import BatchError, parse_address

    try:
        parse_address(text)
    except BatchError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix(f"--address {text!r}: ")) from None
    return text


def _figure_command(sub_parser: Callable[..., argparse.ArgumentParser]) -> None:
    """``vkrender figure``'s options."""
    f = sub_parser(
        "figure",
        help="write one of the lecture's colour slides as PNG: the visible spectrum, the CIE "
        "1931 chromaticity diagram, the eye's response beside sRGB",
    )
    f.add_argument("name", choices=("spectrum", "chromaticity", "response"), metavar="NAME",
                   help="spectrum, chromaticity or response")  # fmt: skip
    f.add_argument("-o", "--out", type=Path, default=None,
                   help="output PNG (default: out/figure_NAME.png)")  # fmt: skip
    f.add_argument("--width", type=int, default=None, help="pixels (default: the figure's own)")
    f.add_argument("--height", type=int, default=None, help="pixels (default: the figure's own)")
    f.set_defaults(func=cmd_figure)


def _one_line(exc: BaseException) -> str:
    """The error as one line: an OSError names the file, a long message is joined."""
    if isinstance(exc, OSError) and exc.strerror and exc.filename is not None:
        return f"cannot write or read {str(exc.filename)!r}: {exc.strerror}"
    text = " | ".join(line.strip() for line in str(exc).splitlines() if line.strip())
    return text or type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    """Run the command; any error is one line on stderr and exit status 2 (130 on ^C)."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        parser = build_parser()
        args, rest = parser.parse_known_args(argv)
        if rest and not getattr(args, "bench_args", False):
            parser.error(f"unrecognized arguments: {' '.join(rest)}")
        args.rest = rest
        return int(args.func(args))
    except SystemExit as exc:  # argparse's --help (0) and usage errors (2)
        return exc.code if isinstance(exc.code, int) else 2
    except KeyboardInterrupt:
        print("vkrender: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # the command line's contract: one line, no traceback
        print(f"vkrender: error: {_one_line(exc)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
