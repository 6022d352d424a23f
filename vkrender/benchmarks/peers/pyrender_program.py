"""pyrender's program of the real-scene benchmark (`vkrender.benchmarks.peers.real_scene_loop`).

Run with the peers' venv (``make bench-peers``): pyrender 0.1.45 draws with OpenGL through
EGL (``PYOPENGL_PLATFORM=egl``), here Mesa's llvmpipe on the same CPU. The straightforward
program: ``trimesh.load`` the glTF file, ``pyrender.Scene.from_trimesh_scene`` with a
transparent background and the benchmark's ambient level, the two directional lights and a
`PerspectiveCamera` node whose pose is set each frame, an `OffscreenRenderer` and
``render(scene, flags=RGBA)`` (colour and depth into numpy, as pyrender always reads both).

Two things a user of pyrender on today's numpy has to do: numpy 2 removed ``np.infty``,
which pyrender 0.1.45 still uses, so it is aliased to ``np.inf`` before the import; and
pyrender's main framebuffer is hard-wired to 4× MSAA, so ``--samples 1`` makes its
multisampled renderbuffers single-sampled (sample count 0) by wrapping the one GL call
that allocates them. ``--samples 4`` is pyrender as it ships. Light intensities are π times
vkrender's L_i (pyrender's Lambert term divides by π); its ambient adds ambient × base
colour, as vkrender's does.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .real_scene_loop import AMBIENT, FILL_LIGHT, KEY_LIGHT, light_pose, look_at, run


class PyrenderProgram:
    def __init__(self) -> None:
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
        if not hasattr(np, "infty"):
            np.infty = np.inf  # type: ignore[attr-defined]
        import pyrender
        import trimesh

        self.pyrender, self.trimesh = pyrender, trimesh

    def load(self, path: Path, width: int, height: int, samples: int, camera: dict) -> None:
        pr = self.pyrender
        if samples == 1:
            allocate = pr.renderer.glRenderbufferStorageMultisample

            def single(target: int, _samples: int, *rest: Any) -> None:
                allocate(target, 0, *rest)

            pr.renderer.glRenderbufferStorageMultisample = single
        elif samples != 4:
            raise SystemExit(f"pyrender renders with 1 or 4 samples, not {samples}")
        t0 = time.perf_counter()
        mesh = self.trimesh.load(str(path))
        t1 = time.perf_counter()
        self.scene = pr.Scene.from_trimesh_scene(
            mesh, bg_color=[0.0, 0.0, 0.0, 0.0], ambient_light=[AMBIENT] * 3
        )
        for direction, radiance in (KEY_LIGHT, FILL_LIGHT):
            light = pr.DirectionalLight(color=np.ones(3), intensity=math.pi * radiance)
            self.scene.add(light, pose=light_pose(direction))
        cam = pr.PerspectiveCamera(
            yfov=math.radians(camera["fov_y_deg"]),
            znear=camera["near"],
            zfar=camera["far"],
            aspectRatio=width / height,
        )
        self.camera_node = self.scene.add(cam, pose=look_at(camera))
        t2 = time.perf_counter()
        self.renderer = pr.OffscreenRenderer(width, height)
        t3 = time.perf_counter()
        self.parts = {"gltf_load": t1 - t0, "scene": t2 - t1, "renderer": t3 - t2}

    def render(self, camera: dict[str, Any]) -> np.ndarray:
        self.scene.set_pose(self.camera_node, look_at(camera))
        color, _depth = self.renderer.render(self.scene, flags=self.pyrender.RenderFlags.RGBA)
        return color

    def describe(self) -> dict[str, Any]:
        import OpenGL
        from OpenGL import GL

        renderer = GL.glGetString(GL.GL_RENDERER).decode()
        return {
            "library": "pyrender",
            "version": f"pyrender {self.pyrender.__version__}, PyOpenGL {OpenGL.__version__}",
            "device": f"{renderer} (OpenGL {GL.glGetString(GL.GL_VERSION).decode()}, EGL)",
        }


def main(argv: list[str] | None = None) -> int:
    return run(argv, "vkrender.benchmarks.peers.pyrender_program", PyrenderProgram)


if __name__ == "__main__":
    sys.exit(main())
