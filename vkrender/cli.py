"""The ``vkrender`` command: render scenes to PNG, and run the gallery and the benchmark."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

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
        scene.add(mesh, Material(albedo=(0.7, 0.7, 0.72), name=mesh.name),
                  translate((0.0, 1.0, 0.0)) @ fit)
        return scene, camera
    return spheres_1080p() if args.scene == "spheres-1080p" else default_scene()


def cmd_render(args: argparse.Namespace) -> int:
    from .renderer import Renderer

    scene, camera = _load_scene(args)
    t0 = time.perf_counter()
    with Renderer(args.width, args.height, output_format=args.format,
                  device=args.device) as renderer:
        frame = renderer.render(scene, camera, shading=args.shading)
        renderer.device.check_validation()
        path = frame.save_png(args.out)
        name = renderer.device.info.name
    elapsed = time.perf_counter() - t0
    print(f"wrote {path.resolve()} ({args.width}x{args.height}, {args.shading} shading, "
          f"{scene.triangle_count} triangles, {len(scene.lights)} lights) "
          f"in {elapsed:.2f} s on {name}")
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    from .gpu.device import Device

    with Device(args.device) as dev:
        i = dev.info
        print(f"device: {i.name} ({i.device_type})\ndriver: {i.driver_name} {i.driver_info}\n"
              f"api: {i.api_version}\nfeatures: "
              + ", ".join(k for k, v in dev.features.items() if v))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vkrender", description=__doc__)
    parser.add_argument("--device", default=None,
                        help="Vulkan device index or name substring (default: lavapipe)")
    sub = parser.add_subparsers(dest="command", required=True)

    r = sub.add_parser("render", help="render a scene to PNG")
    r.add_argument("--scene", choices=BUILTIN_SCENES, default="default")
    r.add_argument("--obj", type=Path, default=None, help="render this OBJ mesh instead")
    r.add_argument("--out", type=Path, default=Path("out/render.png"))
    r.add_argument("--width", type=int, default=1280)
    r.add_argument("--height", type=int, default=720)
    r.add_argument("--shading", choices=("flat", "gouraud", "phong"), default="phong")
    r.add_argument("--format", default="rgba8",
                   choices=("rgba8", "rgba8_srgb", "rgba16", "rgb565", "rgba16f", "rgba32f"))
    r.set_defaults(func=cmd_render)

    i = sub.add_parser("info", help="print the Vulkan device vkrender would use")
    i.set_defaults(func=cmd_info)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (VkRenderError, ValueError, FileNotFoundError) as exc:
        print(f"vkrender: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
