"""The loop every program of the real-scene benchmark runs, in a process of its own.

``python -m vkrender.benchmarks.peers.<program> --model FILE --size WxH --cameras FILE
--frames N --warmup K --samples S --out DIR`` (the programs: `vkrender_program`,
`pygfx_program`, `pyrender_program`). A program is what a user of that library would write
for a turntable or a data set: import the library, load the glTF file once, then per frame
move the camera, render and read the image back into numpy. This module times it the same
way for all of them and needs only numpy, so it runs in the peers' own venv:

* ``import_s``: importing the library (from this process's ``main``);
* ``first_frame_s``: from the start of the load to the first image in numpy (camera 0),
  with ``load_s``, the part until the program can render (file, images, scene graph,
  renderer, and whatever the library uploads or compiles before its first draw), and
  ``parts_s``, the steps of the load as the program times them (``program.parts``, names
  to seconds) and ``first_render``, the first frame after the load;
* ``ms_median`` / ``ms_min`` / ``ms_max``: ``warmup`` frames, then ``frames`` timed frames,
  each a camera move, a render and a read-back, the cameras going round the orbit.

It writes ``result.json`` (those numbers and what the program says about itself) and
``first.npy``, the first image, (H, W, 4) uint8 RGBA, row 0 = top, alpha 0 where the
background shows.

The cameras file is a JSON list of ``{"eye", "target", "up", "fov_y_deg", "near", "far"}``
(right-handed, y up), the same for every program; `look_at` turns one into the
camera-to-world matrix that OpenGL-style libraries place cameras with.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np

RESULT, FIRST_IMAGE = "result.json", "first.npy"
# The default rig of `vkrender.io.gltf` (files without lights): direction of travel, L_i.
KEY_LIGHT = ((0.4, -0.8, -0.45), 0.8)
FILL_LIGHT = ((-0.5, -0.3, 0.8), 0.25)
AMBIENT = 0.03


class Program(Protocol):
    """One library's program: ``load`` builds its scene and renderer, ``render`` draws a
    camera's view and returns it in numpy, ``describe`` names the library and device."""

    def load(self, path: Path, width: int, height: int, samples: int, camera: dict) -> None: ...

    def render(self, camera: dict[str, Any]) -> np.ndarray: ...

    def describe(self) -> dict[str, Any]: ...


def look_at(camera: dict[str, Any]) -> np.ndarray:
    """The camera-to-world matrix (4, 4) of ``camera``: columns right, up, back (+Z points
    away from the view, as OpenGL's cameras look down −Z) and the eye."""
    eye, target = np.asarray(camera["eye"], float), np.asarray(camera["target"], float)
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross(np.asarray(camera.get("up", (0, 1, 0)), float), back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, up, back, eye
    return m


def light_pose(direction: tuple[float, float, float]) -> np.ndarray:
    """A light-to-world matrix whose −Z axis travels along ``direction``."""
    d = np.asarray(direction, float)
    d /= np.linalg.norm(d)
    eye = -d
    up = (0, 0, 1) if abs(d[1]) > 0.99 else (0, 1, 0)
    return look_at({"eye": eye, "target": eye + d, "up": up})


def parse(argv: list[str] | None, prog: str) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog=f"python -m {prog}", description=__doc__)
    p.add_argument("--model", type=Path, required=True, help="the glTF file")
    p.add_argument("--size", required=True, help="WxH")
    p.add_argument("--cameras", type=Path, required=True, help="JSON list of cameras")
    p.add_argument("--frames", type=int, default=20)
    p.add_argument("--warmup", type=int, default=3)
    p.add_argument("--samples", type=int, default=1, help="samples a pixel (MSAA)")
    p.add_argument("--out", type=Path, required=True, help=f"folder for {RESULT}")
    args = p.parse_args(argv)
    w, _, h = args.size.lower().partition("x")
    args.width, args.height = int(w), int(h)
    if args.frames < 1:
        p.error("--frames must be >= 1")
    return args


def run(argv: list[str] | None, prog: str, make: Callable[[], Program]) -> int:
    """Parse ``argv``, import the library (``make``), time the load, the first frame and the
    steady frames, and write the results (see the module docstring)."""
    args = parse(argv, prog)
    cameras = json.loads(args.cameras.read_text())
    t0 = time.perf_counter()
    program = make()
    t1 = time.perf_counter()
    program.load(args.model, args.width, args.height, args.samples, cameras[0])
    t2 = time.perf_counter()
    first = np.array(program.render(cameras[0]), copy=True)
    t3 = time.perf_counter()
    for k in range(args.warmup):
        program.render(cameras[(1 + k) % len(cameras)])
    wall = []
    for k in range(args.frames):
        camera = cameras[(1 + args.warmup + k) % len(cameras)]
        start = time.perf_counter()
        image = program.render(camera)
        wall.append(1e3 * (time.perf_counter() - start))
    if image.shape != (args.height, args.width, 4) or image.dtype != np.uint8:
        raise SystemExit(f"{prog}: got an image {image.shape} {image.dtype}, want RGBA8")
    result = {
        **program.describe(),
        "model": args.model.stem,
        "width": args.width,
        "height": args.height,
        "samples": args.samples,
        "import_s": round(t1 - t0, 4),
        "load_s": round(t2 - t1, 4),
        "first_frame_s": round(t3 - t1, 4),
        "parts_s": {
            **{k: round(v, 4) for k, v in getattr(program, "parts", {}).items()},
            "first_render": round(t3 - t2, 4),
        },
        "frames": args.frames,
        "ms_median": round(statistics.median(wall), 3),
        "ms_min": round(min(wall), 3),
        "ms_max": round(max(wall), 3),
        "pid": os.getpid(),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    np.save(args.out / FIRST_IMAGE, first)
    (args.out / RESULT).write_text(json.dumps(result))
    return 0
