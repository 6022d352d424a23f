"""pygfx's program of the real-scene benchmark (`vkrender.benchmarks.peers.real_scene_loop`).

Run with the peers' venv (``make bench-peers``): pygfx renders through wgpu, here on Vulkan
and Mesa's lavapipe, the same CPU driver as vkrender. The straightforward offscreen program:
a `rendercanvas.offscreen.RenderCanvas` at the image size, a `WgpuRenderer` on it,
``gfx.load_gltf`` into a scene with the benchmark's two directional lights and ambient
light, a `PerspectiveCamera` moved with ``look_at`` each frame and ``canvas.draw()`` as
numpy. pygfx's defaults render at twice the size in each direction (SSAA) and then apply
its DDAA filter; one sample a pixel (``--samples 1``) is ``pixel_scale=1, ppaa="none"``,
and ``--samples 4`` its default 2 × 2 supersampling (DDAA off). Light intensities are π
times vkrender's L_i, since pygfx's Lambert term divides by π and vkrender's does not;
pygfx's ``fov`` spans the mean of the view's width and height, so the benchmark's vertical
field of view is converted.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from .real_scene_loop import AMBIENT, FILL_LIGHT, KEY_LIGHT, run


class PygfxProgram:
    def __init__(self) -> None:
        os.environ.setdefault("XDG_RUNTIME_DIR", tempfile.mkdtemp(prefix="xdg-"))
        import pygfx
        from rendercanvas.offscreen import RenderCanvas

        self.gfx, self.canvas_type = pygfx, RenderCanvas

    def load(self, path: Path, width: int, height: int, samples: int, camera: dict) -> None:
        gfx = self.gfx
        t0 = time.perf_counter()
        self.canvas = self.canvas_type(size=(width, height), pixel_ratio=1)
        scale = {1: 1, 4: 2}[samples]
        self.renderer = gfx.WgpuRenderer(self.canvas, pixel_scale=scale, ppaa="none")
        t1 = time.perf_counter()
        self.scene = gfx.Scene()
        self.scene.add(gfx.load_gltf(str(path), quiet=True, remote_ok=False).scene)
        self.parts = {"renderer": t1 - t0, "gltf_load": time.perf_counter() - t1}
        for direction, radiance in (KEY_LIGHT, FILL_LIGHT):
            light = gfx.DirectionalLight("#ffffff", intensity=math.pi * radiance)
            light.local.position = tuple(-10.0 * np.asarray(direction))
            self.scene.add(light)
        self.scene.add(gfx.AmbientLight("#ffffff", intensity=math.pi * AMBIENT))
        aspect = width / height
        half = math.tan(math.radians(camera["fov_y_deg"]) / 2) * (1 + aspect) / 2
        self.camera = gfx.PerspectiveCamera(
            math.degrees(2 * math.atan(half)), aspect, depth_range=(camera["near"], camera["far"])
        )
        self.canvas.request_draw(lambda: self.renderer.render(self.scene, self.camera))

    def render(self, camera: dict[str, Any]) -> np.ndarray:
        self.camera.local.position = tuple(camera["eye"])
        self.camera.look_at(tuple(camera["target"]))
        return np.asarray(self.canvas.draw())

    def describe(self) -> dict[str, Any]:
        import wgpu

        info = self.renderer.device.adapter.info
        return {
            "library": "pygfx",
            "version": f"pygfx {self.gfx.__version__}, wgpu {wgpu.__version__}",
            "device": f"{info['device']} ({info['backend_type']})",
        }


def main(argv: list[str] | None = None) -> int:
    return run(argv, "vkrender.benchmarks.peers.pygfx_program", PygfxProgram)


if __name__ == "__main__":
    sys.exit(main())
