"""vkrender's own scene file: TOML, checked against dataclasses before anything is built.

`load(path)` returns a `SceneFile`: the `Scene`, its `Camera`, and how to render it (the
`RenderOptions` and `RendererSettings` its [render] table asks for). Every key is known
(`vkrender.io.toml_schema`): a typo, a wrong type, a value out of range or a name that
refers to nothing raises `SceneFileError` naming the file, the key path
(``objects[2].material``) and what was expected. The format, every key optional unless
marked:

.. code-block:: toml

    ambient = [0.03, 0.03, 0.03]         # linear RGB; the lecture's ambient level
    background = [0.0, 0.0, 0.0]
    technique = "forward"                # or "deferred" (or in [render]; not both)
    shading = "phong"                    # or "gouraud", "flat"

    [render]                             # vkrender.options: RenderOptions, RendererSettings
    technique = "forward"
    shading = "phong"
    culling = "tiled"                    # deferred light culling: tiled, none
    bake_lights = true
    depth_pyramid = false                # or true, "levels", "single"
    occlusion_culling = false            # forward only
    size = [1280, 720]                   # the Renderer's: width, height
    output_format = "rgba8"              # rgba8, rgba8_srgb, rgba16, rgb565, rgba16f, rgba32f
    tonemap = "clamp"                    # clamp, reinhard, aces
    exposure = 0.0                       # EV
    msaa = 1                             # samples per pixel (forward)
    background = "scene"                 # or "transparent": alpha 0 where no surface
    ambient_occlusion = "gtao"           # or "ssao" (deferred; vkrender.AO's defaults); no key: off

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

A ``gltf`` object adds the file's instances, points, lines and lights, and lends its
cameras, all under the object's transform (a camera's eye and target moved, its up turned,
near / far scaled by the transform's mean scale); without [camera] its first camera is
used. A broken glTF is named after the key path (``objects[2].path: model.glb: truncated
.glb ...``). Without any light the scene has none (only ambient); without a camera and
without a glTF camera, the glTF default rig's camera frames the scene's bounds
(`vkrender.io.gltf.default_camera`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SceneFileError
from ..options import RendererSettings, RenderOptions, Shading, Technique
from ..scene.camera import Camera
from ..scene.environment import Environment
from ..scene.geometry import Mesh, cube, load_obj, plane, uv_sphere
from ..scene.lights import DirectionalLight, Light, PointLight, SpotLight
from ..scene.materials import Material
from ..scene.scene import Scene
from ..scene.transforms import rotate_x, rotate_y, rotate_z, scale, transform_points, translate
from .resources import ResourcePolicy, read_npy
from .scene_materials import MaterialTable, MaterialTables, TextureTable
from .scene_render import RenderTable, render_table
from .toml_schema import Checker, Vec3, read_toml

SHAPES = ("sphere", "plane", "cube", "obj", "gltf")
LIGHT_TYPES = ("point", "spot", "directional")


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
    technique: Technique | None = None
    shading: Shading | None = None
    render: RenderTable | None = None
    camera: CameraTable | None = None
    environment: EnvironmentTable | None = None
    textures: dict[str, TextureTable] = field(default_factory=dict)
    materials: dict[str, MaterialTable] = field(default_factory=dict)
    objects: list[ObjectTable] = field(default_factory=list)
    lights: list[LightTable] = field(default_factory=list)


@dataclass
class SceneFile:
    """A loaded scene file: what to render, from where, and how: ``options`` for
    `Renderer.prepare` / `render` and ``settings`` for the `Renderer` (each the file's
    values over the defaults)."""

    path: Path
    scene: Scene
    camera: Camera
    options: RenderOptions = field(default_factory=RenderOptions)
    settings: RendererSettings = field(default_factory=RendererSettings)
    notes: list[str] = field(default_factory=list)  # what included glTF files left out

    @property
    def technique(self) -> Technique:
        return self.options.technique

    @property
    def shading(self) -> Shading:
        return self.options.shading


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


# -- building the scene ---------------------------------------------------------------------


class _Builder(MaterialTables):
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

    def build(self) -> SceneFile:
        spec = Checker(self.fail).table(SceneTable, read_toml(self.path, self.fail, self.text), "")
        options, settings = render_table(spec.render, spec.technique, spec.shading, self.fail)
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
        return SceneFile(self.path, scene, camera, options, settings, notes)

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
                scene.add(inst.mesh, inst.material, transform @ inst.transform, inst.name)
            scene.points += [
                replace(p, transform=transform @ p.transform) for p in loaded.scene.points
            ]
            scene.lines += [
                replace(s, transform=transform @ s.transform) for s in loaded.scene.lines
            ]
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
