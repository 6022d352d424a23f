"""Batch job files: which frames `vkrender batch` renders, each under a stable name.

A job file is TOML, checked key by key like a scene file (`vkrender.io.toml_schema`)::

    name = "assets"              # default: the job file's name without .toml
    scenes = ["default", "models/helmet.glb", { path = "room.toml", name = "room" }]
    size = [320, 240]            # or a list of sizes: [[320, 240], [1280, 720]]
    technique = "forward"        # or ["forward", "deferred"]
    format = "png"               # png, jpg, exr, npy, or a list of them
    shading = "phong"            # and culling, output_format, tonemap, exposure, msaa
    aovs = ["z_depth", "instance_ids"]  # per-pixel outputs (the CLI's --aov), default none
    background = "transparent"   # or "scene" (default), as the CLI's --background
    camera_json = true           # also write each view's camera (the CLI's --camera-json)
    [views]
    orbit = 8                    # 8 views on the turntable orbit (`vkrender.turntable`)
    [[views.camera]]             # and / or explicit cameras
    name = "front"
    eye = [0.0, 1.5, 6.0]
    target = [0.0, 1.0, 0.0]

A scene is any SCENE the CLI takes (`vkrender.io.scene_sources`); a relative path is relative
to the job file. Without ``[views]`` each scene is seen from its own camera (view
``camera``). Every scene × view × size × technique is one `Shot`, rendered once, written in
each format as ``{job}/{scene}/{W}x{H}-{technique}/{view}.{format}`` under the output
folder: a name that depends only on the job file, never on the order of rendering, so a
rerun finds what an earlier run wrote. Each AOV is ``{view}.{aov}.npy`` beside them (inside
the ``.exr`` as named layers when the format is exr), the camera ``{view}.camera.json``;
the manifest lists and checksums every one. The technique and shading are the job's (default
forward, phong), not a scene file's own, so that a frame's name says how it was rendered.
A shot carries the `RenderOptions` it is prepared with and the `RendererSettings` of the
renderer that renders it (`vkrender.options`).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, TypeVar, get_args

from ..errors import SceneFileError
from ..io.files import LINEAR_TYPES, OUTPUT_TYPES
from ..io.toml_schema import Checker, Vec3, read_toml
from ..options import (
    AOV,
    Background,
    Culling,
    OutputFormat,
    RasterTechnique,
    ReadbackMode,
    RendererSettings,
    RenderOptions,
    SampleCount,
    Shading,
    Technique,
    Tonemap,
)
from ..scene.camera import Camera

FileFormat = Literal["png", "jpg", "exr", "npy"]
FORMATS: tuple[FileFormat, ...] = get_args(FileFormat)
"""The file formats a job can ask for: display images (png, jpg) or linear radiance."""
LINEAR_FORMATS = tuple(f for f in FORMATS if f".{f}" in LINEAR_TYPES)
assert all(f".{f}" in OUTPUT_TYPES for f in FORMATS), "a job format vkrender cannot write"
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
C = TypeVar("C", bound=str)


class JobFileError(SceneFileError):
    """A batch job file that cannot be used: missing, not TOML, a wrong key or value, or a
    scene that is not there. The message starts with the job file."""


# -- the schema: one dataclass per table -----------------------------------------------------


@dataclass
class SceneEntry:
    path: str
    name: str | None = None


@dataclass
class CameraEntry:
    eye: Vec3
    target: Vec3
    name: str | None = None
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_y_deg: float = 45.0
    near: float = 0.1
    far: float = 100.0
    ortho_height: float | None = None


@dataclass
class ViewsTable:
    orbit: int | None = None
    camera: list[CameraEntry] = field(default_factory=list)


@dataclass
class JobTable:
    scenes: list[str | SceneEntry]
    name: str | None = None
    views: ViewsTable | None = None
    size: list[int | list[int]] = field(default_factory=lambda: [320, 240])
    technique: RasterTechnique | list[RasterTechnique] = "forward"
    format: FileFormat | list[FileFormat] = "png"
    shading: Shading = "phong"
    culling: Culling = "tiled"
    output_format: OutputFormat = "rgba8"
    tonemap: Tonemap = "clamp"
    exposure: float = 0.0
    msaa: SampleCount = 1
    aovs: list[AOV] = field(default_factory=list)
    background: Background = "scene"
    camera_json: bool = False


# -- what a job expands to ------------------------------------------------------------------


Settings = RendererSettings
"""What one `Renderer` is made with: shots with equal settings share a renderer."""


@dataclass(frozen=True)
class SceneRef:
    """A scene of a job: ``source`` as `vkrender.io.scene_sources.load` takes it, ``name`` as
    its frames' folder."""

    source: str
    name: str


@dataclass(frozen=True)
class View:
    """Where a shot is seen from: view ``orbit[0]`` of an ``orbit[1]``-view orbit around
    the scene's bounds, an explicit ``camera``, or (neither) the scene's own camera."""

    name: str
    orbit: tuple[int, int] | None = None
    camera: Camera | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Shot:
    """One frame to render and the files it is written to (relative to the output folder,
    one per format)."""

    job: str
    scene: SceneRef
    view: View
    settings: RendererSettings
    options: RenderOptions
    files: tuple[str, ...]

    @property
    def technique(self) -> Technique:
        return self.options.technique

    @property
    def shading(self) -> Shading:
        return self.options.shading

    @property
    def readback(self) -> ReadbackMode:
        return self.options.readback

    @property
    def aovs(self) -> tuple[AOV, ...]:
        return self.options.aovs


def readback_of(files: tuple[str, ...]) -> ReadbackMode:
    """The readback frames written as ``files`` need: the linear image too when a format
    stores it, else only the display colour."""
    linear = any(f.rsplit(".", 1)[1] in LINEAR_FORMATS for f in files)
    return True if linear else "color"


@dataclass
class Job:
    """A parsed job file: its name, where it lives, and its shots in a stable order."""

    name: str
    path: Path
    shots: list[Shot]


def load(path: str | os.PathLike[str]) -> Job:
    """Read and check the job file ``path`` (every scene must exist); raises
    `JobFileError` naming the file, the key and the problem."""
    path = Path(path)

    def fail(problem: str) -> JobFileError:
        return JobFileError(path, problem)

    spec: JobTable = Checker(fail).table(JobTable, read_toml(path, fail), "")
    return _expand(spec, path, fail)


def _expand(spec: JobTable, path: Path, fail) -> Job:
    from ..io import scene_sources

    name = spec.name if spec.name is not None else path.stem
    _check_name(name, "name", fail)
    if not spec.scenes:
        raise fail("scenes: empty; list at least one scene")
    scenes: list[SceneRef] = []
    for i, entry in enumerate(spec.scenes):
        source, given = (entry, None) if isinstance(entry, str) else (entry.path, entry.name)
        if source not in scene_sources.BUILTIN_SCENES and not Path(source).is_absolute():
            source = str(path.parent / source)
        where = f"scenes[{i}] {(entry if isinstance(entry, str) else entry.path)!r}"
        try:
            scene_sources.check(source)
        except SceneFileError as exc:
            raise fail(f"{where}: {exc.problem}") from None
        except ValueError as exc:
            raise fail(f"{where}: {exc}") from None
        scene_name = given if given is not None else Path(source).stem
        _check_name(scene_name, f"scenes[{i}].name", fail)
        clash = next((s for s in scenes if s.name == scene_name), None)
        if clash is not None:
            raise fail(
                f"{where}: its frames' folder {scene_name!r} is also {clash.source!r}'s; "
                f"give one of them a name ({{ path = ..., name = ... }})"
            )
        scenes.append(SceneRef(source, scene_name))
    views = _views(spec.views, fail)
    sizes = _sizes(spec.size, fail)
    techniques = _choices(spec.technique, "technique", fail)
    formats = _choices(spec.format, "format", fail)
    settings = [_settings(spec, w, h, fail) for w, h in sizes]
    aovs = _aovs(spec, fail)
    _check_rendering(spec, techniques, fail)
    shots = []
    for scene in scenes:
        for s in settings:
            for technique in techniques:
                folder = f"{name}/{scene.name}/{s.width}x{s.height}-{technique}"
                for view in views:
                    files = _files(f"{folder}/{view.name}", formats, aovs, spec.camera_json)
                    options = RenderOptions(
                        technique=technique,
                        shading=spec.shading,
                        culling=spec.culling,
                        readback=readback_of(files),
                        aovs=aovs,
                    )
                    shots.append(Shot(name, scene, view, s, options, files))
    return Job(name, path, shots)


def _files(
    stem: str, formats: list[FileFormat], aovs: tuple[AOV, ...], camera: bool
) -> tuple[str, ...]:
    """A shot's files: one per format, then each AOV's ``.npy`` (unless an exr holds them
    all) and the camera's ``.json``."""
    files = [f"{stem}.{fmt}" for fmt in formats]
    if aovs and formats != ["exr"]:
        files += [f"{stem}.{a}.npy" for a in aovs]
    if camera:
        files.append(f"{stem}.camera.json")
    return tuple(files)


def _aovs(spec: JobTable, fail) -> tuple[AOV, ...]:
    """The job's AOVs (names checked by the schema) in their canonical order."""
    from ..options import AOVS

    if "alpha" in spec.aovs and spec.background != "transparent":
        raise fail('aovs: "alpha" is the coverage over background = "transparent"')
    return tuple(a for a in AOVS if a in spec.aovs)


def _check_name(name: str, where: str, fail) -> None:
    if not _NAME.fullmatch(name):
        raise fail(
            f"{where}: {name!r} is not a usable folder name; use letters, digits, '.', '_' "
            "and '-', starting with a letter or digit"
        )


def _views(spec: ViewsTable | None, fail) -> list[View]:
    if spec is None:
        return [View("camera")]
    views: list[View] = []
    if spec.orbit is not None:
        if spec.orbit < 1:
            raise fail(f"views.orbit: expected at least 1 view, got {spec.orbit}")
        digits = max(3, len(str(spec.orbit - 1)))
        views += [View(f"view_{k:0{digits}d}", orbit=(k, spec.orbit)) for k in range(spec.orbit)]
    for i, c in enumerate(spec.camera):
        where = f"views.camera[{i}]"
        view_name = c.name if c.name is not None else f"camera_{i:03d}"
        _check_name(view_name, f"{where}.name", fail)
        if any(v.name == view_name for v in views):
            raise fail(f"{where}.name: {view_name!r} names another view too")
        try:
            camera = Camera(c.eye, c.target, c.up, c.fov_y_deg, c.near, c.far, c.ortho_height)
        except ValueError as exc:
            raise fail(f"{where}: {exc}") from None
        views.append(View(view_name, camera=camera))
    if not views:
        raise fail("views: give orbit = V or [[views.camera]] tables, or leave out [views]")
    return views


def _sizes(value: list[int | list[int]], fail) -> list[tuple[int, int]]:
    pairs: list[object] = [value] if all(isinstance(v, int) for v in value) else list(value)
    sizes: list[tuple[int, int]] = []
    for pair in pairs:
        if not (
            isinstance(pair, list)
            and len(pair) == 2
            and all(isinstance(v, int) and 0 < v <= 16384 for v in pair)
        ):
            raise fail(
                f"size: expected [width, height] or a list of them, each in 1..16384, got {value!r}"
            )
        width, height = pair
        sizes.append((int(width), int(height)))
    return list(dict.fromkeys(sizes))


def _choices(value: C | list[C], key: str, fail) -> list[C]:
    """One choice or a list of them (checked by the schema's Literal), without repeats."""
    chosen = value if isinstance(value, list) else [value]
    if not chosen:
        raise fail(f"{key}: empty list")
    return list(dict.fromkeys(chosen))


def _settings(spec: JobTable, width: int, height: int, fail) -> RendererSettings:
    try:
        return RendererSettings(
            width,
            height,
            spec.output_format,
            spec.tonemap,
            spec.exposure,
            spec.msaa,
            spec.background,
        )
    except ValueError as exc:
        raise fail(str(exc)) from None


def _check_rendering(spec: JobTable, techniques: list[RasterTechnique], fail) -> None:
    from ..techniques.msaa import check_technique

    for technique in techniques:
        if technique == "deferred" and spec.shading != "phong":
            raise fail(
                f"shading = {spec.shading!r} exists only with technique 'forward' (deferred "
                "shading lights every pixel)"
            )
        try:
            check_technique(technique, spec.msaa)
        except ValueError as exc:
            raise fail(f"msaa: {exc}") from None


def load_all(paths: list[str | os.PathLike[str]] | list[Job]) -> list[Job]:
    """Every job file read and checked, and their names distinct (their frames' folders
    would collide), before anything renders."""
    jobs = [p if isinstance(p, Job) else load(p) for p in paths]
    seen: dict[str, Path] = {}
    for job in jobs:
        if job.name in seen:
            raise JobFileError(
                job.path,
                f"job name {job.name!r} is also {str(seen[job.name])!r}'s; set name = ... in one",
            )
        seen[job.name] = job.path
    return jobs
