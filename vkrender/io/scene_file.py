"""vkrender's own scene file: TOML, checked against dataclasses before anything is built.

`load(path)` returns a `SceneFile` (the `Scene`, its `Camera`, and the ``technique`` and
``shading`` it asks for). Every key is known: a typo, a wrong type, a value out of range or
a name that refers to nothing raises `SceneFileError` naming the file, the key path
(``objects[2].material``) and what was expected. The format, every key optional unless
marked:

.. code-block:: toml

    ambient = [0.03, 0.03, 0.03]         # linear RGB; the lecture's ambient level
    background = [0.0, 0.0, 0.0]
    technique = "forward"                # or "deferred"
    shading = "phong"                    # or "gouraud", "flat"

    [environment]                        # image-based lighting and the sky (vkrender.Environment)
    type = "sky"                         # required: sky, constant, equirect
    zenith = [0.08, 0.16, 0.40]          # sky: also horizon, ground, sun, sun_direction,
                                         #   sun_radius_deg (each defaults to Environment.sky's)
    radiance = 1.0                       # constant: a number or an RGB triple
    file = "studio.npy"                  # equirect: a float image (H × W × 3 or 4), .npy
    size = 128                           # cube face size, a power of two in 8..1024
    background = true                    # false: keep the flat background colour

    [camera]                             # default: the included glTF's, else framing the scene
    eye = [0.0, 3.5, 9.0]                # required in a [camera] table
    target = [0.0, 0.6, 0.0]             # required
    up = [0.0, 1.0, 0.0]
    fov_y_deg = 45.0
    near = 0.1
    far = 100.0
    ortho_height = 4.0                   # set: orthographic (see vkrender.Camera)
    gltf_camera = 0                      # instead of eye/target: camera n of the first glTF

    [textures.NAME]                      # exactly one source of: file, checker, hue_bands,
    file = "wood.png"                    #   brick_normals; a path is relative to this file
    checker = { size = 256, cells = 16, a = [0.55, 0.55, 0.52], b = [0.22, 0.23, 0.25] }
    hue_bands = { size = 256 }
    brick_normals = { size = 256, rows = 8, columns = 4 }
    srgb = true                          # default: true for file/checker/hue_bands

    [materials.NAME]
    preset = "gold"                      # F0 from the lecture's table (Material.preset)
    albedo = [0.8, 0.8, 0.8]             # (model metallic_roughness: the base colour)
    f0 = 0.04                            # a number or an RGB triple
    shininess = 64.0
    model = "blinn_phong_normalized"     # any BRDF model name (docs/brdf.md)
    roughness = 0.5
    metallic = 0.0
    anisotropy = 0.0
    opacity = 1.0
    alpha_cutoff = 0.5                   # alpha test: albedo-map alpha below it is cut out
    albedo_texture = "NAME"              # also normal_texture, roughness_metallic_texture,
                                         #   emissive_texture, occlusion_texture: names in
                                         #   [textures] (occlusion: R, linear, srgb = false)
    occlusion_strength = 1.0             # indirect light × 1 + strength (R - 1)
    sampler = { anisotropy = 8.0 }       # mag, min, mipmap, wrap_u, wrap_v, anisotropy, lod_bias

    [[objects]]
    shape = "sphere"                     # required: sphere, plane, cube, obj, gltf
    radius = 1.0                         # sphere (also segments = 64, rings = 32)
    size = 16.0                          # plane and cube
    path = "model.obj"                   # obj and gltf, relative to this file
    material = "NAME"                    # a name in [materials] (not for gltf)
    translate = [0.0, 1.0, 0.0]          # the object's transform: translate × rotate × scale,
    rotate_deg = [0.0, 90.0, 0.0]        #   rotate_deg turning about X, then Y, then Z
    scale = 1.0                          # a number or [sx, sy, sz]

    [[lights]]
    type = "point"                       # required: point, spot, directional
    position = [0.0, 4.0, 0.0]           # point and spot
    direction = [0.0, -1.0, 0.0]         # spot and directional
    color = [1.0, 1.0, 1.0]
    intensity = 1.0                      # L_i = color × intensity (SPEC §3)
    range = 10.0                         # point and spot
    shadows = false                      # point
    inner_deg = 20.0                     # spot
    outer_deg = 30.0                     # spot

A ``gltf`` object adds the file's instances and its lights, and lends its cameras, all under
the object's transform (a camera's eye and target moved, its up turned, near / far scaled
by the transform's mean scale); without [camera] its first camera is used. A broken glTF
is named after the key path (``objects[2].path: model.glb: truncated .glb ...``). Without
any light the scene has none (only ambient); without a camera and without a glTF camera,
the glTF default rig's camera frames the scene's bounds (`vkrender.io.gltf.default_camera`).
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Sequence
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SceneFileError
from ..scene.camera import Camera
from ..scene.environment import Environment
from ..scene.geometry import Mesh, cube, load_obj, plane, uv_sphere
from ..scene.lights import DirectionalLight, Light, PointLight, SpotLight
from ..scene.materials import DIELECTRIC_F0, TEXTURE_SLOTS, Material
from ..scene.scene import Scene
from ..scene.texture import Sampler, Texture, TextureFileError
from ..scene.transforms import rotate_x, rotate_y, rotate_z, scale, transform_points, translate
from .resources import ResourcePolicy, read_npy, read_regular

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - the project's Python 3.10 installs tomli (pyproject.toml)
    import tomli as tomllib

MAX_TOML_BYTES = 16 << 20  # a scene file is text: 16 MiB is far beyond any hand-written one

TECHNIQUES = ("forward", "deferred")
SHADINGS = ("phong", "gouraud", "flat")
SHAPES = ("sphere", "plane", "cube", "obj", "gltf")
LIGHT_TYPES = ("point", "spot", "directional")
TEXTURE_SOURCES = ("file", "checker", "hue_bands", "brick_normals")

Vec3 = tuple[float, float, float]


# -- the schema: one dataclass per table, its fields' types are what the file must hold ----


@dataclass
class CameraTable:
    eye: Vec3 | None = None
    target: Vec3 | None = None
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_y_deg: float = 45.0
    near: float = 0.1
    far: float = 100.0
    ortho_height: float | None = None
    gltf_camera: int | None = None


@dataclass
class CheckerTable:
    size: int = 256
    cells: int = 8
    a: Vec3 = (0.80, 0.78, 0.72)
    b: Vec3 = (0.10, 0.12, 0.16)


@dataclass
class HueBandsTable:
    size: int = 256
    bands: int = 6
    saturation: float = 0.6


@dataclass
class BrickNormalsTable:
    size: int = 256
    rows: int = 8
    columns: int = 4
    mortar: float = 0.1
    depth: float = 0.004


@dataclass
class TextureTable:
    file: str | None = None
    checker: CheckerTable | None = None
    hue_bands: HueBandsTable | None = None
    brick_normals: BrickNormalsTable | None = None
    srgb: bool | None = None
    mipmaps: bool = True


@dataclass
class SamplerTable:
    mag: str = "linear"
    min: str = "linear"
    mipmap: str = "linear"
    wrap_u: str = "repeat"
    wrap_v: str = ""
    anisotropy: float = 1.0
    lod_bias: float = 0.0


@dataclass
class MaterialTable:
    preset: str | None = None
    albedo: Vec3 | None = None
    f0: float | Vec3 | None = None
    shininess: float = 64.0
    model: str | None = None
    roughness: float = 0.5
    metallic: float = 0.0
    anisotropy: float = 0.0
    opacity: float = 1.0
    alpha_cutoff: float | None = None
    albedo_texture: str | None = None
    normal_texture: str | None = None
    roughness_metallic_texture: str | None = None
    emissive_texture: str | None = None
    occlusion_texture: str | None = None
    occlusion_strength: float = 1.0
    sampler: SamplerTable | None = None


@dataclass
class ObjectTable:
    shape: str
    radius: float = 1.0
    segments: int = 64
    rings: int = 32
    size: float | None = None
    path: str | None = None
    material: str | None = None
    translate: Vec3 = (0.0, 0.0, 0.0)
    rotate_deg: Vec3 = (0.0, 0.0, 0.0)
    scale: float | Vec3 = 1.0


@dataclass
class LightTable:
    type: str
    position: Vec3 | None = None
    direction: Vec3 | None = None
    color: Vec3 = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    range: float | None = None
    shadows: bool = False
    inner_deg: float = 20.0
    outer_deg: float = 30.0


@dataclass
class EnvironmentTable:
    type: str
    size: int | None = None
    background: bool = True
    radiance: float | Vec3 | None = None
    zenith: Vec3 | None = None
    horizon: Vec3 | None = None
    ground: Vec3 | None = None
    sun: Vec3 | None = None
    sun_direction: Vec3 | None = None
    sun_radius_deg: float | None = None
    file: str | None = None


@dataclass
class SceneTable:
    ambient: Vec3 = (0.03, 0.03, 0.03)
    background: Vec3 = (0.0, 0.0, 0.0)
    technique: str = "forward"
    shading: str = "phong"
    camera: CameraTable | None = None
    environment: EnvironmentTable | None = None
    textures: dict[str, TextureTable] = field(default_factory=dict)
    materials: dict[str, MaterialTable] = field(default_factory=dict)
    objects: list[ObjectTable] = field(default_factory=list)
    lights: list[LightTable] = field(default_factory=list)


@dataclass
class SceneFile:
    """A loaded scene file: what to render, from where, and how."""

    path: Path
    scene: Scene
    camera: Camera
    technique: str = "forward"
    shading: str = "phong"
    notes: list[str] = field(default_factory=list)  # what included glTF files left out


def load(
    path: str | os.PathLike[str],
    gltf_camera: int | None = None,
    allowed: Sequence[str | os.PathLike[str]] = (),
) -> SceneFile:
    """Read, check and build the scene file ``path``; raises `SceneFileError`.
    ``gltf_camera`` n: view the scene from camera n of its first glTF object instead of
    the file's [camera] (as ``[camera] gltf_camera = n`` would; `vkrender render --camera`).
    The file reads only files in its own folder tree and the folders ``allowed``
    (`vkrender.io.resources`), and so do the glTF files it includes."""
    return _Builder(Path(path), gltf_camera=gltf_camera, allowed=allowed).build()


def loads(
    text: str,
    path: str | os.PathLike[str] = "<string>",
    gltf_camera: int | None = None,
    allowed: Sequence[str | os.PathLike[str]] = (),
) -> SceneFile:
    """`load` of TOML ``text``; ``path`` names it in errors and anchors relative paths."""
    return _Builder(Path(path), text, gltf_camera, allowed).build()


# -- checking a parsed TOML document against the schema -----------------------------------

_TYPE_NAMES = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}


def _describe(tp: Any) -> str:
    """What a value of schema type ``tp`` looks like, for an error."""
    if tp == Vec3:
        return "an array of 3 numbers"
    args = getattr(tp, "__args__", None)
    origin = getattr(tp, "__origin__", None)
    if origin is dict:
        return "a table of named tables"
    if origin is list and args:
        element = args[0]
        if isinstance(element, type) and hasattr(element, "__dataclass_fields__"):
            return "an array of tables ([[...]])"
        return f"an array, each element {_describe(element)}"
    if args and type(None) in args:
        return " or ".join(_describe(a) for a in args if a is not type(None))
    if args:
        return " or ".join(_describe(a) for a in args)
    if isinstance(tp, type) and hasattr(tp, "__dataclass_fields__"):
        return "a table"
    return _TYPE_NAMES.get(tp, str(tp))


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class Checker:
    """Turns TOML values into schema dataclasses; every failure names the key path.
    ``fail(problem)`` makes the error to raise (one naming the file). Scene files and batch
    job files (`vkrender.batch.jobs`) are read with it."""

    def __init__(self, fail: Any) -> None:
        self.fail = fail

    def value(self, tp: Any, value: Any, where: str) -> Any:
        if tp == Vec3:
            if (
                isinstance(value, list)
                and len(value) == 3
                and all(_is_number(v) and math.isfinite(v) for v in value)
            ):
                return tuple(float(v) for v in value)
            raise self.fail(f"{where}: expected an array of 3 finite numbers, got {value!r}")
        origin = getattr(tp, "__origin__", None)
        args: tuple[Any, ...] = getattr(tp, "__args__", ())
        if origin is dict:
            if not isinstance(value, dict):
                raise self.fail(f"{where}: expected a table of named tables, got {value!r}")
            return {k: self.value(args[1], v, f"{where}.{k}") for k, v in value.items()}
        if origin is list:
            if not isinstance(value, list):
                raise self.fail(f"{where}: expected {_describe(tp)}, got {value!r}")
            return [self.value(args[0], v, f"{where}[{i}]") for i, v in enumerate(value)]
        if args:  # a union (X | None, float | Vec3)
            options = [a for a in args if a is not type(None)]
            if len(options) == 1:  # X | None: X's own error, which says more
                return self.value(options[0], value, where)
            for option in options:
                try:
                    return self.value(option, value, where)
                except SceneFileError:
                    continue
            raise self.fail(f"{where}: expected {_describe(tp)}, got {value!r}")
        if isinstance(tp, type) and hasattr(tp, "__dataclass_fields__"):
            return self.table(tp, value, where)
        if tp is float:
            if _is_number(value) and math.isfinite(value):
                return float(value)
        elif tp is int:
            if isinstance(value, int) and not isinstance(value, bool):
                return value
        elif isinstance(value, tp):
            return value
        raise self.fail(f"{where}: expected {_describe(tp)}, got {value!r}")

    def table(self, cls: Any, value: Any, where: str) -> Any:
        if not isinstance(value, dict):
            raise self.fail(f"{where}: expected a table, got {value!r}")
        known = {f.name: f for f in fields(cls)}
        for key in value:
            if key not in known:
                raise self.fail(
                    f"{_join(where, key)}: unknown key; expected one of {', '.join(known)}"
                )
        hints = _hints(cls)
        out = {}
        for name, f in known.items():
            if name in value:
                out[name] = self.value(hints[name], value[name], _join(where, name))
            elif f.default is MISSING and f.default_factory is MISSING:
                raise self.fail(f"{_join(where, name)}: missing; expected {_describe(hints[name])}")
        return cls(**out)


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _hints(cls: Any) -> dict[str, Any]:
    import typing

    module = vars(sys.modules[cls.__module__])  # a schema may live in another module
    return typing.get_type_hints(cls, globalns={**module, "Vec3": Vec3})


# -- building the scene ---------------------------------------------------------------------


class _Builder:
    def __init__(
        self,
        path: Path,
        text: str | None = None,
        gltf_camera: int | None = None,
        allowed: Sequence[str | os.PathLike[str]] = (),
    ) -> None:
        self.path = path
        self.policy = ResourcePolicy.for_file(path, allowed)
        self.text = text
        self.gltf_camera = gltf_camera
        self.meshes: dict[tuple[Any, ...], Mesh] = {}

    def fail(self, problem: str) -> SceneFileError:
        return SceneFileError(self.path, problem)

    def _document(self) -> dict[str, Any]:
        text = self.text
        if text is None:
            if not self.path.exists():
                raise self.fail("file not found")
            data = read_regular(self.path, self.path, "the file", self.path.name, MAX_TOML_BYTES)
            try:
                text = data.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise self.fail(f"cannot be read as UTF-8 text: {exc}") from None
        try:
            return tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise self.fail(f"not valid TOML: {exc}") from None
        except RecursionError:  # arrays or inline tables nested thousands deep
            raise self.fail(
                "not valid TOML: nested deeper than the parser's recursion limit"
            ) from None
        except ValueError as exc:  # an integer of more digits than Python converts
            raise self.fail(f"not valid TOML: {exc}") from None

    def build(self) -> SceneFile:
        spec = Checker(self.fail).table(SceneTable, self._document(), "")
        for what, value, choices in (
            ("technique", spec.technique, TECHNIQUES),
            ("shading", spec.shading, SHADINGS),
        ):
            if value not in choices:
                raise self.fail(f"{what}: expected one of {', '.join(choices)}, got {value!r}")
        try:
            scene = Scene(ambient=spec.ambient, background=spec.background)
        except ValueError as exc:
            raise self.fail(f"ambient / background: {exc}") from None
        if spec.environment is not None:
            scene.environment = self.environment(spec.environment, "environment")
        textures = {name: self.texture(t, f"textures.{name}") for name, t in spec.textures.items()}
        materials = {
            name: self.material(m, f"materials.{name}", textures)
            for name, m in spec.materials.items()
        }
        gltf_scenes = []
        gltf_objects: list[ObjectTable] = []
        for k, obj in enumerate(spec.objects):
            where = f"objects[{k}]"
            loaded = self.add_object(scene, obj, where, materials)
            if loaded is not None:
                gltf_scenes.append((self.transform(obj), loaded))
                gltf_objects.append(obj)
        for k, light in enumerate(spec.lights):
            scene.add_light(self.light(light, f"lights[{k}]"))
        lit_by_default = [(t, g) for t, g in gltf_scenes if g.default_lights]
        if not scene.lights and lit_by_default:  # the glTF's default rig, as it lights alone
            transform, first = lit_by_default[0]
            for light in first.scene.lights:
                scene.add_light(_moved(light, transform))
        if not scene.instances:
            raise self.fail("no geometry: add an [[objects]] table")
        if self.gltf_camera is not None:
            camera = self.camera(
                CameraTable(gltf_camera=self.gltf_camera), scene, gltf_scenes, "gltf_camera"
            )
        else:
            camera = self.camera(spec.camera, scene, gltf_scenes)
        notes = [
            f"{Path(str(o.path)).name}: {n}"
            for o, (_, g) in zip(gltf_objects, gltf_scenes, strict=True)
            for n in g.notes
        ]
        return SceneFile(self.path, scene, camera, spec.technique, spec.shading, notes)

    def environment(self, e: EnvironmentTable, where: str) -> Environment:
        """The [environment] table: ``type`` sky (its colours and sun, each optional),
        constant (``radiance``) or equirect (``file``: a .npy float image, H × W × 3 or 4, or
        an .exr or .hdr file, `vkrender.io.environment_files`)."""
        allowed = {
            "sky": ("zenith", "horizon", "ground", "sun", "sun_direction", "sun_radius_deg"),
            "constant": ("radiance",),
            "equirect": ("file",),
        }
        if e.type not in allowed:
            raise self.fail(f"{where}.type: expected one of {', '.join(allowed)}, got {e.type!r}")
        given = {k: getattr(e, k) for k in {n for v in allowed.values() for n in v}}
        for key, value in given.items():
            if value is not None and key not in allowed[e.type]:
                raise self.fail(
                    f"{where}.{key}: not a key of a {e.type} environment; expected "
                    f"{', '.join(allowed[e.type]) or 'none'}"
                )
        size: dict[str, Any] = {} if e.size is None else {"size": e.size}
        try:
            if e.type == "sky":
                sky: dict[str, Any] = {k: v for k, v in given.items() if v is not None}
                env = Environment.sky(**sky, **size)
            elif e.type == "constant":
                env = Environment.constant(1.0 if e.radiance is None else e.radiance, **size)
            else:
                if e.file is None:
                    raise self.fail(f"{where}.file: missing; an equirect environment needs one")
                env = Environment.equirect(self.float_image(e.file, f"{where}.file"), **size)
        except SceneFileError:
            raise
        except (TypeError, ValueError) as exc:
            raise self.fail(f"{where}: {exc}") from None
        if not e.background:
            env = replace(env, background=False)
        return env

    def float_image(self, relative: str, where: str) -> np.ndarray:
        path = self.file(relative, where)
        if path.suffix.lower() in (".exr", ".hdr"):  # vkrender.io.environment_files
            from .environment_files import read_environment_image

            try:
                return read_environment_image(path)
            except SceneFileError as exc:
                raise self.fail(f"{where}: {relative!r}: {exc.problem}") from None
        if path.suffix.lower() != ".npy":
            raise self.fail(f"{where}: {relative!r} is not a .npy, .exr or .hdr float image")
        image = read_npy(self.path, path, where, relative)
        if not isinstance(image, np.ndarray) or image.dtype.kind != "f":
            raise self.fail(f"{where}: {relative!r} does not hold a float image")
        return image

    def file(self, relative: str, where: str) -> Path:
        """The file ``relative`` names, under the resource policy (a SceneFileError names
        ``where`` and the rule it breaks)."""
        return self.policy.check_file(self.path, relative, where, self.path.parent, False)

    def texture(self, t: TextureTable, where: str) -> Texture:
        from ..scene import procedural

        given = [s for s in TEXTURE_SOURCES if getattr(t, s) is not None]
        if len(given) != 1:
            raise self.fail(
                f"{where}: expected exactly one of {', '.join(TEXTURE_SOURCES)}, got "
                f"{', '.join(given) or 'none'}"
            )
        source = given[0]
        table = getattr(t, source)
        for key in ("size", "cells", "bands", "rows", "columns"):
            value = getattr(table, key, None)
            top = 16384 if key == "size" else 4096
            if value is not None and not 1 <= value <= top:
                raise self.fail(
                    f"{where}.{source}.{key}: expected an integer in 1..{top}, got {value}"
                )
        # The procedural textures' real-valued parameters: a zero mortar divided by zero
        # (found by fuzzing), an enormous depth overflowed the normals to NaN.
        for key, low, high, open_low in (
            ("saturation", 0.0, 1.0, False),
            ("mortar", 0.0, 1.0, True),
            ("depth", 0.0, 1.0, False),
        ):
            value = getattr(table, key, None)
            if value is not None and not (
                low < value <= high if open_low else low <= value <= high
            ):
                bounds = f"({low}, {high}]" if open_low else f"[{low}, {high}]"
                raise self.fail(
                    f"{where}.{source}.{key}: expected a number in {bounds}, got {value}"
                )
        for key in ("a", "b"):
            value = getattr(table, key, None)
            if value is not None and not all(0.0 <= c <= 1.0 for c in value):
                raise self.fail(
                    f"{where}.{source}.{key}: expected a linear RGB colour in [0, 1], got "
                    f"{list(value)}"
                )
        srgb = t.srgb if t.srgb is not None else source != "brick_normals"
        name = where.split(".", 1)[1]
        try:
            if t.file is not None:
                file = self.file(t.file, f"{where}.file")
                return Texture.from_file(file, srgb=srgb, mipmaps=t.mipmaps)
            if t.checker is not None:
                c = t.checker
                pixels = procedural.checker(c.size, c.cells, c.a, c.b)
            elif t.hue_bands is not None:
                h = t.hue_bands
                pixels = procedural.hue_bands(h.size, h.bands, h.saturation)
            else:
                b = t.brick_normals
                assert b is not None
                heights = procedural.brick_heights(b.size, b.rows, b.columns, b.mortar)
                pixels = procedural.normal_map(heights, b.depth)
            return Texture.from_array(pixels, srgb=srgb, mipmaps=t.mipmaps, name=name)
        except (TextureFileError, ValueError) as exc:
            raise self.fail(f"{where}.{source}: {exc}") from None

    def material(self, m: MaterialTable, where: str, textures: dict[str, Texture]) -> Material:
        maps: dict[str, Any] = {}
        for slot in TEXTURE_SLOTS:
            ref = getattr(m, slot)
            if ref is not None:
                if ref not in textures:
                    known = ", ".join(textures) or "none defined"
                    raise self.fail(
                        f"{where}.{slot}: no texture {ref!r} in [textures] (known: {known})"
                    )
                maps[slot] = textures[ref]
        name = where.split(".", 1)[1]
        alpha: dict[str, Any] = {
            "opacity": m.opacity,
            "alpha_cutoff": m.alpha_cutoff,
            "occlusion_strength": m.occlusion_strength,
        }
        try:
            sampler = None
            if m.sampler is not None:
                s = m.sampler
                sampler = Sampler(
                    s.mag, s.min, s.mipmap, s.wrap_u, s.wrap_v,
                    anisotropy=s.anisotropy, lod_bias=s.lod_bias,
                )  # fmt: skip
            if m.preset is not None:
                base = Material.preset(
                    m.preset,
                    albedo=m.albedo,
                    shininess=m.shininess,
                    model=m.model or "blinn_phong_normalized",
                    roughness=m.roughness,
                )
                return _replace(base, sampler=sampler, **alpha, **maps)
            if m.model == "metallic_roughness" and m.f0 is None:
                base = Material.metallic_roughness(
                    m.albedo or (0.8, 0.8, 0.8), m.metallic, m.roughness, name
                )
                return _replace(base, sampler=sampler, **alpha, **maps)
            return Material(
                albedo=m.albedo or (0.8, 0.8, 0.8),
                f0=DIELECTRIC_F0 if m.f0 is None else m.f0,
                shininess=m.shininess,
                name=name,
                model=m.model or "blinn_phong_normalized",
                roughness=m.roughness,
                metallic=m.metallic,
                anisotropy=m.anisotropy,
                sampler=sampler,
                **alpha,
                **maps,
            )
        except (ValueError, TypeError) as exc:
            raise self.fail(f"{where}: {exc}") from None

    def transform(self, obj: ObjectTable) -> np.ndarray:
        rx, ry, rz = (math.radians(a) for a in obj.rotate_deg)
        m = translate(obj.translate)
        if any(obj.rotate_deg):
            m = m @ rotate_z(rz) @ rotate_y(ry) @ rotate_x(rx)
        if obj.scale != 1.0:
            m = m @ scale(obj.scale)
        return m

    def add_object(
        self, scene: Scene, obj: ObjectTable, where: str, materials: dict[str, Material]
    ) -> Any:
        if obj.shape not in SHAPES:
            raise self.fail(
                f"{where}.shape: expected one of {', '.join(SHAPES)}, got {obj.shape!r}"
            )
        needs_path = obj.shape in ("obj", "gltf")
        if needs_path != (obj.path is not None):
            raise self.fail(
                f"{where}.path: {'required' if needs_path else 'only for obj and gltf'} "
                f"(shape {obj.shape!r})"
            )
        if obj.size is not None and obj.shape not in ("plane", "cube"):
            raise self.fail(f"{where}.size: only for plane and cube (shape {obj.shape!r})")
        try:
            transform = self.transform(obj)
        except ValueError as exc:
            raise self.fail(f"{where}: {exc}") from None
        if obj.shape == "gltf":
            from . import gltf

            if obj.material is not None:
                raise self.fail(f"{where}.material: a glTF brings its own materials")
            assert obj.path is not None
            file = self.file(obj.path, f"{where}.path")
            try:
                loaded = gltf.load(file, policy=self.policy)
            except SceneFileError as exc:  # names the glTF; the key path names the include
                raise self.fail(f"{where}.path: {exc}") from None
            for inst in loaded.scene.instances:
                scene.add(inst.mesh, inst.material, transform @ inst.transform)
            if not loaded.default_lights:
                for light in loaded.scene.lights:
                    scene.add_light(_moved(light, transform))
            return loaded
        material = Material()
        if obj.material is not None:
            if obj.material not in materials:
                known = ", ".join(materials) or "none defined"
                raise self.fail(
                    f"{where}.material: no material {obj.material!r} in [materials] "
                    f"(known: {known})"
                )
            material = materials[obj.material]
        try:
            mesh = self.mesh(obj, f"{where}.path")
            scene.add(mesh, material, transform)
        except SceneFileError:
            raise
        except FileNotFoundError as exc:
            raise self.fail(f"{where}.path: {exc}") from None
        except ValueError as exc:
            raise self.fail(f"{where}: {exc}") from None
        return None

    def mesh(self, obj: ObjectTable, where: str) -> Mesh:
        """One Mesh per distinct shape, shared by the objects that use it (one instanced
        draw, as the built-in scenes do)."""
        if obj.shape == "sphere":
            key: tuple[Any, ...] = ("sphere", obj.radius, obj.segments, obj.rings)
        elif obj.shape in ("plane", "cube"):
            key = (obj.shape, 20.0 if obj.size is None and obj.shape == "plane" else obj.size)
        else:
            key = ("obj", str(self.file(obj.path or "", where)))
        if key not in self.meshes:
            if obj.shape == "sphere":
                made = uv_sphere(obj.radius, obj.segments, obj.rings)
            elif obj.shape == "plane":
                made = plane(key[1])
            elif obj.shape == "cube":
                made = cube(1.0 if obj.size is None else obj.size)
            else:
                made = load_obj(self.file(obj.path or "", where))
            self.meshes[key] = made
        return self.meshes[key]

    def light(self, t: LightTable, where: str) -> Light:
        if t.type not in LIGHT_TYPES:
            raise self.fail(
                f"{where}.type: expected one of {', '.join(LIGHT_TYPES)}, got {t.type!r}"
            )
        needs = {"point": ("position",), "spot": ("position", "direction")}.get(
            t.type, ("direction",)
        )
        allowed = {
            "point": {"position", "range", "shadows"},
            "spot": {"position", "direction", "range", "inner_deg", "outer_deg"},
            "directional": {"direction"},
        }[t.type]
        for name in needs:
            if getattr(t, name) is None:
                raise self.fail(f"{where}.{name}: required for a {t.type} light")
        defaults = LightTable(type=t.type)
        for name in ("position", "direction", "range", "shadows", "inner_deg", "outer_deg"):
            if name not in allowed and getattr(t, name) != getattr(defaults, name):
                raise self.fail(f"{where}.{name}: not used by a {t.type} light")
        try:
            if t.type == "point":
                assert t.position is not None
                return PointLight(t.position, t.color, t.intensity, t.range, t.shadows)
            if t.type == "spot":
                assert t.position is not None and t.direction is not None
                return SpotLight(
                    t.position, t.direction, t.color, t.intensity, t.inner_deg, t.outer_deg,
                    t.range,
                )  # fmt: skip
            assert t.direction is not None
            return DirectionalLight(t.direction, t.color, t.intensity)
        except ValueError as exc:
            raise self.fail(f"{where}: {exc}") from None

    def camera(
        self,
        c: CameraTable | None,
        scene: Scene,
        gltf_scenes: list[Any],
        label: str = "camera.gltf_camera",
    ) -> Camera:
        """The scene's camera: ``c``'s (its glTF camera, moved with its object), else the
        first glTF's camera 0, else the default rig framing the scene."""
        from . import gltf

        if c is not None and c.gltf_camera is not None:
            if c.eye is not None or c.target is not None:
                raise self.fail(f"{label}: give it or eye/target, not both")
            if not gltf_scenes:
                raise self.fail(
                    f"{label} = {c.gltf_camera}: no [[objects]] of shape gltf to take it from"
                )
            transform, loaded = gltf_scenes[0]
            try:
                return _moved_camera(loaded.camera(c.gltf_camera), transform)
            except SceneFileError as exc:
                raise self.fail(f"{label}: {exc}") from None
            except ValueError as exc:
                raise self.fail(
                    f"{label} = {c.gltf_camera} under its object's transform: {exc}"
                ) from None
        if c is None:
            for transform, loaded in gltf_scenes:
                if loaded.cameras and loaded.cameras[0] is not None:
                    try:
                        return _moved_camera(loaded.camera(0), transform)
                    except ValueError as exc:
                        raise self.fail(
                            f"the glTF's camera 0 under its object transform: {exc}"
                        ) from None
            points = np.concatenate(
                [transform_points(i.transform, i.mesh.positions) for i in scene.instances]
            )
            return gltf.default_camera((points.min(axis=0), points.max(axis=0)))
        for name in ("eye", "target"):
            if getattr(c, name) is None:
                raise self.fail(f"camera.{name}: missing; expected an array of 3 numbers")
        assert c.eye is not None and c.target is not None
        try:
            return Camera(
                eye=c.eye, target=c.target, up=c.up, fov_y_deg=c.fov_y_deg, near=c.near,
                far=c.far, ortho_height=c.ortho_height,
            )  # fmt: skip
        except ValueError as exc:
            raise self.fail(f"camera: {exc}") from None


def _replace(material: Material, **changes: Any) -> Material:
    from dataclasses import replace

    return replace(material, **{k: v for k, v in changes.items() if v is not None})


def _moved_camera(camera: Camera, m: np.ndarray) -> Camera:
    """``camera`` (a glTF's, in the file's own frame) under the object transform ``m`` that
    placed the file's geometry: eye and target moved, up turned, and near, far and the
    orthographic height scaled by m's mean scale (the cube root of |det|), so the view of
    the moved geometry is the view of the file's."""
    from dataclasses import replace

    if np.allclose(m, np.eye(4)):
        return camera
    k = float(abs(np.linalg.det(m[:3, :3]))) ** (1.0 / 3.0)
    up = m[:3, :3] @ np.asarray(camera.up, dtype=np.float64)
    return replace(
        camera,
        eye=transform_points(m, camera.eye),
        target=transform_points(m, camera.target),
        up=up / np.linalg.norm(up),
        near=camera.near * k,
        far=camera.far * k,
        ortho_height=None if camera.ortho_height is None else camera.ortho_height * k,
    )


def _moved(light: Light, m: np.ndarray) -> Light:
    """``light`` under the object transform ``m`` (position and direction)."""
    from dataclasses import replace

    changes: dict[str, Any] = {}
    if hasattr(light, "position"):
        changes["position"] = tuple(float(v) for v in transform_points(m, light.position))
    if hasattr(light, "direction"):
        d = m[:3, :3] @ np.asarray(light.direction)
        changes["direction"] = tuple(float(v) for v in d / np.linalg.norm(d))
    return replace(light, **changes)
