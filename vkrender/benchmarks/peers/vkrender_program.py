"""vkrender's program of the real-scene benchmark (`vkrender.benchmarks.peers.real_scene_loop`).

What a user writes with the public API: `vkrender.io.gltf.load` (no shadows, as the peers
draw none), a `Renderer` at the image size with ``msaa`` samples and a transparent
background (alpha marks the silhouette; the validation layer as ``VKRENDER_VALIDATION``
says, off unless set, its messages in the result), the scene prepared once with
``readback="color"``, then per frame `PreparedFrame.set_camera`, ``run()`` and
``frame(into)`` (the display image copied into the same numpy array each time).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .real_scene_loop import run


class VkrenderProgram:
    def __init__(self) -> None:
        from ...io import gltf
        from ...renderer import Renderer
        from ...scene.camera import Camera

        self.camera_type, self.gltf, self.renderer_type = Camera, gltf, Renderer
        self.out: Any = None

    def load(self, path: Path, width: int, height: int, samples: int, camera: dict) -> None:
        t0 = time.perf_counter()
        scene = self.gltf.load(path, shadows=False).scene
        t1 = time.perf_counter()
        self.renderer = self.renderer_type(width, height, msaa=samples, background="transparent")
        t2 = time.perf_counter()
        self.prepared = self.renderer.prepare(scene, self._camera(camera), readback="color")
        t3 = time.perf_counter()
        self.parts = {"gltf_load": t1 - t0, "renderer": t2 - t1, "prepare": t3 - t2}
        self.moved = False

    def _camera(self, camera: dict[str, Any]) -> Any:
        return self.camera_type(
            eye=camera["eye"],
            target=camera["target"],
            up=camera.get("up", (0.0, 1.0, 0.0)),
            fov_y_deg=camera["fov_y_deg"],
            near=camera["near"],
            far=camera["far"],
        )

    def render(self, camera: dict[str, Any]) -> np.ndarray:
        if self.moved:
            self.prepared.set_camera(self._camera(camera))
        self.moved = True
        self.prepared.run()
        self.out = self.prepared.frame(self.out)
        return np.asarray(self.out.color)

    def describe(self) -> dict[str, Any]:
        from ...package_data import package_version

        return {
            "library": "vkrender",
            "version": package_version(),
            "device": self.renderer.device.info.name,
            "validation": self.renderer.device.validation,
            "validation_messages": list(self.renderer.device.log.messages),
        }


def main(argv: list[str] | None = None) -> int:
    return run(argv, "vkrender.benchmarks.peers.vkrender_program", VkrenderProgram)


if __name__ == "__main__":
    sys.exit(main())
