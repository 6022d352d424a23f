"""The ``vkrender`` command: render scenes to PNG, and run the gallery and the benchmark."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .errors import VkRenderError

BUILTIN_SCENES = ("default", "spheres-1080p")


def _load_scene(args: argparse.Namespace):
    from .scene.scene import default_scene
    from .scene.workloads import spheres_1080p

    if args.obj:
        from .scene.geometry import load_obj
        from .scene.materials import Material
        from .scene.transforms import scale, translate

        scene, camera = default_scene()
        mesh = load_obj(args.obj)
        lo, hi = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
        size = float((hi - lo).max()) or 1.0
        fit = scale(2.0 / size) @ translate(-(lo + hi) / 2)
        scene.instances = scene.instances[:1]
        scene.add(
            mesh,
            Material(albedo=(0.7, 0.7, 0.72), name=mesh.name),
            translate((0.0, 1.0, 0.0)) @ fit,
        )
        return scene, camera
    return spheres_1080p() if args.scene == "spheres-1080p" else default_scene()


def cmd_render(args: argparse.Namespace) -> int:
    from .renderer import Renderer

    scene, camera = _load_scene(args)
    if args.cubemap:
        return _render_cubemap(args, scene, camera)
    t0 = time.perf_counter()
    with Renderer(
        args.width, args.height, output_format=args.format, device=args.device
    ) as renderer:
        frame = renderer.render(
            scene, camera, shading=args.shading, technique=args.technique, culling=args.culling
        )
        renderer.device.check_validation()
        path = frame.save_png(args.out)
        if args.debug_views:
            depth = frame.depth
            if not frame.gbuffer or depth is None:
                raise ValueError("--debug-views shows the G-buffer: add --technique deferred")
            from .gbuffer_views import write_debug_views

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
    from .frame import cube_cross, save_png
    from .renderer import Renderer

    if args.scene == "default" and not args.obj:
        from .scene.scene import default_scene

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


def cmd_info(args: argparse.Namespace) -> int:
    from .gpu.device import Device

    with Device(args.device) as dev:
        i = dev.info
        print(
            f"device: {i.name} ({i.device_type})\ndriver: {i.driver_name} {i.driver_info}\n"
            f"api: {i.api_version}\nfeatures: " + ", ".join(k for k, v in dev.features.items() if v)
        )
    return 0


def cmd_gallery(args: argparse.Namespace) -> int:
    from .gallery import write_gallery

    t0 = time.perf_counter()
    paths = write_gallery(args.out, size=args.size, device=args.device)
    print(f"wrote {', '.join(str(p.resolve()) for p in paths)} in {time.perf_counter() - t0:.2f} s")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vkrender", description=__doc__)
    parser.add_argument(
        "--device", default=None, help="Vulkan device index or name substring (default: lavapipe)"
    )
    sub = parser.add_subparsers(dest="command", required=True)

    r = sub.add_parser("render", help="render a scene to PNG")
    r.add_argument("--scene", choices=BUILTIN_SCENES, default="default")
    r.add_argument("--obj", type=Path, default=None, help="render this OBJ mesh instead")
    r.add_argument("--out", type=Path, default=Path("out/render.png"))
    r.add_argument("--width", type=int, default=1280)
    r.add_argument("--height", type=int, default=720)
    r.add_argument("--shading", choices=("flat", "gouraud", "phong"), default="phong")
    r.add_argument(
        "--format",
        default="rgba8",
        choices=("rgba8", "rgba8_srgb", "rgba16", "rgb565", "rgba16f", "rgba32f"),
    )
    r.add_argument("--technique", choices=("forward", "deferred"), default="forward")
    r.add_argument(
        "--culling",
        choices=("tiled", "none"),
        default="tiled",
        help="deferred light culling (default: tiled)",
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
        choices=("vertex", "geometry", "multiview", "six_passes"),
        default="vertex",
        help="how the faces are layered (default: vertex)",
    )
    r.set_defaults(func=cmd_render)

    b = sub.add_parser(
        "bench", help="run the benchmark (see: vkrender bench --help)", add_help=False
    )
    b.set_defaults(func=lambda a: 0)  # main() hands "bench ..." to vkrender.bench

    i = sub.add_parser("info", help="print the Vulkan device vkrender would use")
    i.set_defaults(func=cmd_info)

    g = sub.add_parser("gallery", help="write PNG sheets of the BRDF models and F0 presets")
    g.add_argument("--out", type=Path, default=Path("out/gallery"), help="output folder")
    g.add_argument("--size", type=int, default=160, help="pixels per sphere (default: 160)")
    g.set_defaults(func=cmd_gallery)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["bench"]:
        from .bench import main as bench_main

        return bench_main(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (VkRenderError, ValueError, FileNotFoundError) as exc:
        print(f"vkrender: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
