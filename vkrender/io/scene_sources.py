"""What a SCENE argument names: a built-in scene or a scene file, loaded into a Scene.

One place for the rule shared by ``vkrender render``, ``turntable`` and ``batch``: SCENE is
``default`` (the shipped `scenes/default.toml`), ``spheres-1080p`` (the benchmark
workload), ``water`` (a pool, `vkrender.scene.pool`), or a ``.gltf``, ``.glb``, ``.obj``
or ``.toml`` file. `check` says whether a source is usable without loading it (so a batch
can refuse a missing scene before any worker starts); `load` returns the scene, its camera
and the render options and renderer settings a scene file asks for.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import SceneFileError
from ..options import RendererSettings, RenderOptions, Shading, Technique
from ..package_data import PACKAGE_DIR
from ..scene.camera import Camera
from ..scene.scene import Scene

BUILTIN_SCENES = ("default", "spheres-1080p", "water")
SCENE_SUFFIXES = (".gltf", ".glb", ".obj", ".toml")
CAMERA_SUFFIXES = (".gltf", ".glb", ".toml")
"""Scene files that can hold cameras (picked by index)."""
DEFAULT_SCENE_FILE = PACKAGE_DIR / "scenes" / "default.toml"


@dataclass
class Loaded:
    """A loaded SCENE: the scene, its camera, and the `RenderOptions` and
    `RendererSettings` its file asks for (None: not a scene file, which says nothing);
    ``notes``: what a glTF loader left out."""

    scene: Scene
    camera: Camera
    options: RenderOptions | None = None
    settings: RendererSettings | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def technique(self) -> Technique | None:
        return None if self.options is None else self.options.technique

    @property
    def shading(self) -> Shading | None:
        return None if self.options is None else self.options.shading


def check(source: str, camera: int | None = None) -> None:
    """Raise ValueError (naming ``source``) unless it is a built-in name or an existing
    file of a scene type; ``camera`` (a camera index) needs a file that holds cameras."""
    if source in BUILTIN_SCENES:
        if camera is not None:
            raise ValueError(
                f"a camera index picks a glTF camera; built-in scene {source!r} has none"
            )
        return
    suffix = Path(source).suffix.lower()
    if suffix not in SCENE_SUFFIXES:
        raise ValueError(
            f"scene {source!r} is neither a .gltf, .glb, .obj or .toml file nor a "
            f"built-in scene ({', '.join(BUILTIN_SCENES)})"
        )
    if camera is not None and suffix not in CAMERA_SUFFIXES:
        raise ValueError(
            f"a camera index picks a glTF camera; scene {source!r} is not .gltf/.glb/.toml"
        )
    path = Path(source)
    if not path.is_file():
        raise SceneFileError(source, "not a file" if path.exists() else "file not found")


def load(
    source: str,
    camera: int | None = None,
    allowed: Sequence[str | os.PathLike[str]] = (),
    animation: int | None = None,
    time: float | None = None,
) -> Loaded:
    """Load SCENE ``source`` (see the module docstring); ``camera``: the index of a camera
    the glTF or scene file holds (default: its first, or the default rig). A scene file
    reads only files in its own folder tree and the folders ``allowed``. ``animation`` /
    ``time``: the pose of an animated glTF (`vkrender.io.gltf.load`)."""
    check(source, camera)
    suffix = Path(source).suffix.lower()
    if (animation is not None or time is not None) and suffix not in (".gltf", ".glb"):
        raise ValueError(f"--animation / --time pose a glTF file; scene {source!r} is not one")
    if source == "spheres-1080p":
        from ..scene.workloads import spheres_1080p

        return Loaded(*spheres_1080p())
    if source == "water":
        from ..scene.pool import pool_scene

        return Loaded(*pool_scene(), options=RenderOptions(technique="forward"))
    if source == "default":
        source = str(DEFAULT_SCENE_FILE)  # default_scene(), as a file
    suffix = Path(source).suffix.lower()
    if suffix in (".gltf", ".glb"):
        from . import gltf

        loaded = gltf.load(source, allowed=allowed, animation=animation, time=time)
        return Loaded(loaded.scene, loaded.camera(camera), notes=list(loaded.notes))
    if suffix == ".toml":
        from . import scene_file

        sf = scene_file.load(source, gltf_camera=camera, allowed=allowed)
        return Loaded(sf.scene, sf.camera, sf.options, sf.settings, notes=list(sf.notes))
    return Loaded(*obj_scene(Path(source)))


def obj_scene(path: Path) -> tuple[Scene, Camera]:
    """An OBJ mesh on the default scene's floor, under its lights and camera: scaled so its
    largest extent is 2 and centred 1 above the floor."""
    from ..scene.geometry import load_obj
    from ..scene.materials import Material
    from ..scene.scene import default_scene
    from ..scene.transforms import scale, translate

    scene, camera = default_scene()
    mesh = load_obj(path)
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
