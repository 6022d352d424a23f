"""A scene: mesh instances with materials and transforms, lights, ambient and background.

Pure data with validation at construction; passes turn it into GPU buffers.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from . import procedural
from .camera import Camera
from .environment import Environment
from .fog import Fog
from .geometry import Mesh, plane, uv_sphere
from .lights import MAX_RADIANCE, DirectionalLight, Light, PointLight, SpotLight
from .materials import Color, Material, _rgb
from .strokes import LineSet, PointSet
from .texture import Sampler, Texture
from .transforms import scale, transform_points, translate
from .water import Water


@dataclass(frozen=True)
class Instance:
    """One placement of a mesh: ``transform`` (4×4, object → world) and a material;
    ``name`` (a glTF node's name, or the caller's) finds it in `Scene.index` and masks."""

    mesh: Mesh
    material: Material = Material()
    transform: np.ndarray = field(default_factory=lambda: np.eye(4))
    name: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.mesh, Mesh):
            raise TypeError(f"Instance mesh must be a Mesh, got {type(self.mesh).__name__}")
        if not isinstance(self.material, Material):
            raise TypeError(
                f"Instance material must be a Material, got {type(self.material).__name__}"
            )
        m = np.asarray(self.transform, dtype=np.float64)
        if m.shape != (4, 4) or not np.all(np.isfinite(m)):
            raise ValueError(
                f"instance of mesh {self.mesh.name!r}: transform must be a finite "
                f"4x4 matrix, got shape {m.shape}"
            )
        if abs(np.linalg.det(m[:3, :3])) < 1e-12:
            raise ValueError(f"instance of mesh {self.mesh.name!r}: transform is singular")
        object.__setattr__(self, "transform", m)
        if not isinstance(self.name, str):
            raise TypeError(f"Instance name must be a string, got {type(self.name).__name__}")


@dataclass
class Scene:
    """Everything a render needs besides the camera. Colours are linear RGB.

    ``ambient`` is the lecture's ambient level: each surface adds k_d × ambient. Ambient and
    background are in [0, MAX_RADIANCE] (1e6) per channel. ``environment``: image-based
    lighting from an `Environment` (sky, image or constant), which is also the background
    where it says so; None (default): none. ``fog``: an exponential height `Fog` lit by
    the first directional light (vkrender/scene/fog.py), or None (default). ``water``: a
    `Water` surface (vkrender/scene/water.py, `add_water`), or None (default). ``points``
    and ``lines``: `PointSet`s and `LineSet`s drawn by colour after the surfaces
    (vkrender/scene/strokes.py).
    """

    instances: list[Instance] = field(default_factory=list)
    lights: list[Light] = field(default_factory=list)
    ambient: Color = (0.03, 0.03, 0.03)
    background: Color = (0.0, 0.0, 0.0)
    environment: Environment | None = None
    fog: Fog | None = None
    water: Water | None = None
    points: list[PointSet] = field(default_factory=list)
    lines: list[LineSet] = field(default_factory=list)

    def __post_init__(self) -> None:
        for name, cls in (("points", PointSet), ("lines", LineSet)):
            bad = [type(s).__name__ for s in getattr(self, name) if not isinstance(s, cls)]
            if bad:
                raise TypeError(f"scene {name} must be {cls.__name__}s, got a {bad[0]}")
        if self.water is not None and not isinstance(self.water, Water):
            raise TypeError(
                f"scene water must be a vkrender Water or None, got {type(self.water).__name__}"
            )
        if self.fog is not None and not isinstance(self.fog, Fog):
            raise TypeError(
                f"scene fog must be a vkrender Fog or None, got {type(self.fog).__name__}"
            )
        if self.environment is not None and not isinstance(self.environment, Environment):
            raise TypeError(
                f"scene environment must be a vkrender Environment or None, "
                f"got {type(self.environment).__name__}"
            )
        self.ambient = _rgb(self.ambient, "scene ambient")
        self.background = _rgb(self.background, "scene background")
        for name in ("ambient", "background"):
            if max(getattr(self, name)) > MAX_RADIANCE:
                raise ValueError(
                    f"scene {name} {getattr(self, name)} exceeds {MAX_RADIANCE:g} per channel"
                )

    def add(
        self,
        mesh: Mesh,
        material: Material | None = None,
        transform: np.ndarray | None = None,
        name: str = "",
    ) -> Instance:
        inst = Instance(
            mesh, material or Material(), np.eye(4) if transform is None else transform, name
        )
        self.instances.append(inst)
        return inst

    def add_water(self, water: Water) -> Water:
        """Give the scene its water surface (one; a second replaces it)."""
        if not isinstance(water, Water):
            raise TypeError(f"not a Water: {water!r}")
        self.water = water
        return water

    def indices(self, name: str) -> list[int]:
        """The places in ``instances`` of every instance called ``name`` (a glTF node of
        several primitives is several instances of one name)."""
        return [k for k, inst in enumerate(self.instances) if inst.name == name]

    def index(self, name: str) -> int:
        """The place in ``instances`` of the one instance called ``name``: what
        ``frame.instance_ids`` holds where it shows; a KeyError if none or several are."""
        found = self.indices(name)
        if len(found) != 1:
            known = sorted({inst.name for inst in self.instances if inst.name})
            what = "no instance" if not found else f"{len(found)} instances (use indices())"
            named = ", ".join(map(repr, known)) or "none"
            raise KeyError(f"{what} named {name!r} in the scene; named: {named}")
        return found[0]

    def add_light(self, light: Light) -> Light:
        if not isinstance(light, (PointLight, SpotLight, DirectionalLight)):
            raise TypeError(f"not a light: {light!r}")
        self.lights.append(light)
        return light

    @property
    def triangle_count(self) -> int:
        return sum(i.mesh.triangle_count for i in self.instances)


def world_points(scene: Scene) -> np.ndarray:
    """(N, 3) every instance's vertices in world space, deformed meshes as posed now."""
    if not scene.instances:
        raise ValueError("the scene has no instances")
    out = []
    for inst in scene.instances:
        mesh = inst.mesh
        positions: np.ndarray = mesh.positions
        if mesh.deformation is not None:
            positions = mesh.deformation.posed(mesh.positions, mesh.normals)[0]
        out.append(transform_points(inst.transform, positions))
    return np.concatenate(out)


def world_bounds(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """The world-space axis-aligned box (float64 lo, hi) of `world_points`."""
    points = world_points(scene)
    return points.min(axis=0).astype(np.float64), points.max(axis=0).astype(np.float64)


def default_scene(textures: bool = True) -> tuple[Scene, Camera]:
    """Spheres of several materials on a plane under three coloured point lights.

    ``textures`` (default): the floor is a checkerboard, and a back row holds a sphere with
    a hue-band albedo map, one with a brick normal map and one with both (SPEC §5), all
    procedural (`vkrender.scene.procedural`); the five front spheres are untextured; the
    scene is lit by the analytic sky too (`Environment.sky`: image-based lighting, so the
    gold and copper spheres reflect it, and it is the background), whose irradiance
    replaces the ambient term it stood in for. False: the untextured scene (grey floor, no
    back row, no sky) the renderer started with.
    """
    scene = Scene(ambient=(0.03, 0.03, 0.03), background=(0.01, 0.012, 0.02))
    if textures:
        scene.ambient = (0.0, 0.0, 0.0)
        # A dimmer sky than Environment.sky's default, so the lights' shading still shows.
        scene.environment = Environment.sky(
            zenith=(0.04, 0.08, 0.2), horizon=(0.25, 0.27, 0.31), ground=(0.06, 0.055, 0.05)
        )
    sphere = uv_sphere(1.0, 64, 32)
    floor = Material(albedo=(0.5, 0.5, 0.5), f0=0.04, shininess=16, name="floor")
    if textures:
        floor = replace(
            floor,
            albedo=(1.0, 1.0, 1.0),
            albedo_texture=Texture.from_array(
                procedural.checker(256, 16, (0.55, 0.55, 0.52), (0.22, 0.23, 0.25)),
                srgb=True,
                name="floor checker",
            ),
            sampler=Sampler(anisotropy=8.0),
        )
    scene.add(plane(16.0), floor)
    materials = [
        Material(albedo=(0.70, 0.08, 0.06), f0=0.04, shininess=64, name="red plastic"),
        Material.preset("gold", shininess=128),
        Material(albedo=(0.10, 0.30, 0.75), f0=0.05, shininess=256, name="blue plastic"),
        Material.preset("copper", shininess=64),
        Material(albedo=(0.80, 0.80, 0.78), f0=0.04, shininess=8, name="chalk"),
    ]
    for k, mat in enumerate(materials):
        x = -4.0 + 2.0 * k
        scene.add(sphere, mat, translate((x, 0.8, 0.0)) @ scale(0.8))
    if textures:
        bands = Texture.from_array(procedural.hue_bands(256), srgb=True, name="hue bands")
        bricks = Texture.from_array(
            procedural.normal_map(procedural.brick_heights(256, 8, 4)), name="brick normals"
        )
        back = [
            Material(albedo=(1.0, 1.0, 1.0), shininess=32, albedo_texture=bands, name="bands"),
            Material(albedo=(0.6, 0.6, 0.6), shininess=32, normal_texture=bricks, name="bricks"),
            Material(
                albedo=(1.0, 1.0, 1.0),
                shininess=32,
                albedo_texture=bands,
                normal_texture=bricks,
                name="banded bricks",
            ),
        ]
        for k, mat in enumerate(back):
            scene.add(sphere, mat, translate((-3.0 + 3.0 * k, 1.0, -3.5)))
    scene.add_light(
        PointLight((-4.0, 4.0, 4.0), color=(1.0, 0.85, 0.7), intensity=14.0, shadows=True)
    )
    scene.add_light(
        PointLight((4.0, 3.0, 3.0), color=(0.6, 0.75, 1.0), intensity=10.0, shadows=True)
    )
    scene.add_light(
        PointLight((0.0, 5.0, -4.0), color=(1.0, 1.0, 1.0), intensity=12.0, shadows=True)
    )
    camera = Camera(eye=(0.0, 3.5, 9.0), target=(0.0, 0.6, 0.0), fov_y_deg=40.0)
    return scene, camera
