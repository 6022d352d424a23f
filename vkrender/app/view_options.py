"""The command line's view options, shared by ``render`` and ``animate``: where the camera
is (``--eye/--target/--up/--fov``, ``--frame-all``: the auto-framing rig even when the file
has cameras), what lights and shows behind the scene (``--env FILE|studio|none``,
``--background-color COLOR|sky``) and which pose of an animated glTF (``--animation``,
``--time``)."""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from ..io.environment_files import read_environment_image
from ..scene.camera import Camera
from ..scene.environment import Environment
from ..scene.scene import Scene, world_bounds

STUDIO = "studio"


def studio_environment() -> Environment:
    """vkrender's neutral studio: a grey gradient, bright overhead and dark below, with a
    wide soft key light high in front (a 12° disc), so metals have something to reflect;
    shown as the background."""
    return Environment.sky(
        zenith=(0.85, 0.85, 0.85),
        horizon=(0.5, 0.5, 0.5),
        ground=(0.16, 0.16, 0.16),
        sun=(6.0, 6.0, 6.0),
        sun_direction=(0.35, 0.8, 0.5),
        sun_radius_deg=12.0,
        size=64,
    )


def vec3(text: str) -> tuple[float, float, float]:
    """``X,Y,Z`` as three floats (argparse's type)."""
    parts = text.split(",")
    try:
        x, y, z = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z (three numbers), got {text!r}") from None
    if not all(np.isfinite((x, y, z))):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return (x, y, z)


def color(text: str) -> tuple[float, float, float] | str:
    """``sky``, ``#RRGGBB`` (sRGB, decoded) or linear ``R,G,B`` (argparse's type)."""
    if text == "sky":
        return text
    if text.startswith("#") and len(text) == 7:
        from ..color import srgb_to_linear

        try:
            rgb = np.array([int(text[i : i + 2], 16) for i in (1, 3, 5)]) / 255.0
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a colour: {text!r}") from None
        r, g, b = (float(c) for c in srgb_to_linear(rgb))
        return (r, g, b)
    return vec3(text)


def add_view_arguments(p: argparse.ArgumentParser) -> None:
    """The view options (see the module docstring)."""
    p.add_argument("--eye", type=vec3, default=None, metavar="X,Y,Z", help="camera position")
    p.add_argument("--target", type=vec3, default=None, metavar="X,Y,Z", help="look-at point")
    p.add_argument("--up", type=vec3, default=None, metavar="X,Y,Z", help="camera up")
    p.add_argument("--fov", type=float, default=None, metavar="DEG", help="vertical field of view")
    p.add_argument(
        "--frame-all",
        action="store_true",
        help="the auto-framing camera rig around the scene's bounds, even when the file has "
        "cameras (then --eye/--target/--up/--fov adjust it)",
    )
    p.add_argument(
        "--env",
        default=None,
        metavar="FILE|studio|none",
        help="image-based lighting: an equirect .hdr, .exr or .npy, vkrender's neutral "
        "studio, or none (default: the scene's own)",
    )
    p.add_argument(
        "--background-color",
        type=color,
        default=None,
        metavar="COLOR|sky",
        help="#RRGGBB (sRGB) or linear R,G,B, or sky: show the environment (default: the "
        "scene's; --background transparent makes it alpha 0)",
    )
    p.add_argument("--animation", type=int, default=None, metavar="N", help="glTF animation N")
    p.add_argument("--time", type=float, default=None, metavar="T", help="pose at T seconds (glTF)")


def apply_view(args: argparse.Namespace, scene: Scene, camera: Camera) -> tuple[Scene, Camera]:
    """``scene`` and ``camera`` with the view options applied (the scene changed in place)."""
    from ..io.gltf import default_camera

    env = args.env
    if env == STUDIO:
        scene.environment = studio_environment()
    elif env == "none":
        scene.environment = None
    elif env is not None:
        scene.environment = Environment.equirect(read_environment_image(env))
    if args.background_color == "sky":
        scene.environment = replace(scene.environment or studio_environment(), background=True)
    elif args.background_color is not None:
        scene.background = args.background_color
        if scene.environment is not None:
            scene.environment = replace(scene.environment, background=False)
    if args.frame_all:
        camera = default_camera(world_bounds(scene))
    moved = {
        k: v
        for k, v in (("eye", args.eye), ("target", args.target), ("up", args.up),
                     ("fov_y_deg", args.fov))
        if v is not None
    }  # fmt: skip
    if moved:
        camera = replace(camera, **moved)
    return scene, camera
