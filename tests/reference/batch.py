"""The frames a batch must reproduce, made the plain way: each a `Renderer.render` of the
scene from the view's camera, saved by `Frame.save`, in this one process; and a
scene with a transparent sphere, whose back-to-front order depends on the camera."""

from __future__ import annotations

from pathlib import Path

from vkrender import turntable
from vkrender.batch import jobs
from vkrender.io import scene_sources
from vkrender.renderer import Renderer

TRANSPARENT_SCENE = """
[materials.glass]
albedo = [0.2, 0.4, 0.9]
opacity = 0.5
[materials.red]
albedo = [0.8, 0.1, 0.1]
[[objects]]
shape = "plane"
size = 6.0
[[objects]]
shape = "sphere"
material = "red"
translate = [0.0, 1.0, -1.0]
[[objects]]
shape = "sphere"
radius = 0.8
material = "glass"
translate = [0.4, 1.0, 0.6]
[[lights]]
type = "point"
position = [2.0, 4.0, 3.0]
intensity = 20.0
"""


def reference_bytes(
    source: str,
    view: jobs.View,
    size: tuple[int, int],
    folder: Path,
    renderer: Renderer | None = None,
) -> bytes:
    """The file `vkrender render` would write for this view: a `Renderer.render` of the
    scene (which prepares it anew: no camera moved on a prepared frame), saved by
    Frame.save; on ``renderer`` if given (of ``size``), else on a fresh one."""
    loaded = scene_sources.load(source)
    if view.orbit is not None:
        k, count = view.orbit
        camera = turntable.orbit_camera(
            turntable.scene_bounds(loaded.scene), k, count, size[0] / size[1]
        )
    else:
        camera = view.camera or loaded.camera
    if renderer is None:
        with Renderer(*size) as own:
            return reference_bytes(source, view, size, folder, own)
    frame = renderer.render(loaded.scene, camera)
    renderer.device.check_validation()
    path = folder / "reference.png"
    frame.save(path)
    return path.read_bytes()
