"""A turntable: the scene seen from a camera orbiting its bounds, one prepared frame for all.

The orbit is the glTF default rig's framing (`vkrender.io.gltf.default_camera`) turned about
the vertical axis through the centre of the bounds: a 45° perspective camera looking at
the centre c of the bounds from the direction (sin θ, 0.5, cos θ) (an elevation of
atan(0.5) ≈ 26.6° above the horizontal), at the distance d = 1.1 r / sin(φ/2) where r is the
bounding sphere's radius (half the bounds' diagonal) and φ the narrower of the vertical
field of view and the horizontal one of the image's aspect, so the whole bounding sphere
stays in view with 10% to spare. Frame k of N is at θ = 2πk/N, starting on +Z (frame 0 of a
landscape image is the default rig's view) and turning counter-clockwise seen from above;
near = max(d − 1.5 r, d/1000), far = d + 2 r.

`render(renderer, scene, bounds, frames, ...)` prepares the scene once (uploads, pipeline
compiles, recorded commands) and moves only the camera per frame
(`PreparedFrame.set_camera`), yielding each frame's display image as it is read back. The
lights stay where the scene puts them. Transparent instances keep the back-to-front order
of frame 0's camera (the renderer sorts them when the frame is prepared).
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray

from .io.gltf import DEFAULT_FOV_DEG, DEFAULT_VIEW_DIRECTION
from .options import Shading, Technique
from .scene.camera import Camera
from .scene.scene import Scene, world_bounds

Bounds = tuple[NDArray[np.float64], NDArray[np.float64]]


def ffmpeg_program() -> str | None:
    """The ffmpeg program for ``--mp4``: the one on PATH, else the build that the optional
    ``imageio-ffmpeg`` package ships (``pip install 'vkrender[video]'``), else None."""
    found = shutil.which("ffmpeg")
    if found is not None:
        return found
    try:
        import imageio_ffmpeg  # type: ignore[import-untyped]
    except ImportError:
        return None
    try:
        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except RuntimeError:
        return None


def scene_bounds(scene: Scene) -> Bounds:
    """The world-space axis-aligned bounds of every instance's vertices (as posed)."""
    if not scene.instances:
        raise ValueError("the scene has no instances to orbit")
    return world_bounds(scene)


def orbit_camera(bounds: Bounds, k: int, frames: int, aspect: float = 16 / 9) -> Camera:
    """The camera of frame ``k`` of ``frames`` on the orbit around ``bounds`` (see the module
    docstring), for an image of width / height ``aspect``."""
    if frames < 1:
        raise ValueError(f"a turntable needs at least 1 frame, got {frames}")
    lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
    centre = 0.5 * (lo + hi)
    radius = max(0.5 * float(np.linalg.norm(hi - lo)), 1e-3)
    half_fov = math.radians(DEFAULT_FOV_DEG) / 2.0
    half_fov = min(half_fov, math.atan(math.tan(half_fov) * aspect))
    distance = 1.1 * radius / math.sin(half_fov)
    theta = 2.0 * math.pi * k / frames
    _, up, out = DEFAULT_VIEW_DIRECTION
    direction = np.array([out * math.sin(theta), up, out * math.cos(theta)])
    direction /= np.linalg.norm(direction)
    return Camera(
        eye=centre + distance * direction,
        target=centre,
        fov_y_deg=DEFAULT_FOV_DEG,
        near=max(distance - 1.5 * radius, distance * 1e-3),
        far=distance + 2.0 * radius,
    )


def render(
    renderer,
    scene: Scene,
    bounds: Bounds,
    frames: int,
    shading: Shading = "phong",
    technique: Technique = "forward",
) -> Iterator[np.ndarray]:
    """Each frame's display image (the renderer's output format), in orbit order: the scene
    prepared once, the camera moved per frame. A generator: frames come as they render."""
    aspect = renderer.width / renderer.height
    cameras = (orbit_camera(bounds, k, frames, aspect) for k in range(frames))
    first = next(cameras)
    with renderer.prepare(
        scene, first, shading=shading, technique=technique, readback="color"
    ) as prepared:
        frame = None
        for k in range(frames):
            if k:
                prepared.set_camera(next(cameras))
            prepared.run()
            frame = prepared.frame(frame)
            yield frame.color
