"""The built-in ``water`` scene: a pool with objects above and under its surface.

A 6 × 6 pool 0.8 deep (a tiled floor and four walls) set in a stone terrace, water at y = 0
over it, a sphere resting on the pool's floor, one half under the surface, a cube and a
sphere standing on the terrace above it, under a sun and a fill light. Its lights are
fixed; `vkrender turntable water` orbits the camera (`pool_camera`).
"""

from __future__ import annotations

import math

from .camera import Camera
from .fog import Fog
from .geometry import cube, plane, uv_sphere
from .lights import DirectionalLight, PointLight
from .materials import Material
from .scene import Scene
from .transforms import rotate_x, rotate_y, scale, translate
from .water import Water

POOL = 6.0
"""Side of the pool's square."""
DEPTH = 0.8
"""Depth of its floor under the surface."""


def pool_camera(angle_rad: float = 0.0) -> Camera:
    """The camera of the ``water`` scene, turned ``angle_rad`` about the pool's axis."""
    r, h = 8.5, 3.2
    eye = (r * math.sin(angle_rad), h, r * math.cos(angle_rad))
    return Camera(eye=eye, target=(0.0, -0.2, 0.0), fov_y_deg=45.0, near=0.1, far=100.0)


def pool_scene(water: bool = True, mirror: bool = False, fog: bool = False) -> tuple[Scene, Camera]:
    """The ``water`` scene (module docstring) and its camera; the gallery's variants: the
    pool dry (``water=False``), with a mirror wall behind it (``mirror``), under a height
    fog lit by its sun (``fog``)."""
    scene = Scene(ambient=(0.05, 0.06, 0.08), background=(0.35, 0.5, 0.7))
    half = POOL / 2
    scene.add(
        plane(POOL),
        Material(albedo=(0.55, 0.7, 0.72), name="pool floor"),
        translate((0, -DEPTH, 0)),
    )
    wall = Material(albedo=(0.6, 0.62, 0.6), name="pool wall")
    for k in range(4):
        side = rotate_y(k * math.pi / 2) @ translate((0.0, -DEPTH / 2, half + 0.1))
        scene.add(cube(1.0), wall, side @ scale((POOL + 0.4, DEPTH, 0.2)))
    terrace = Material(albedo=(0.7, 0.66, 0.58), name="terrace")
    for k in range(4):
        ring = rotate_y(k * math.pi / 2) @ translate((half + 2.7, 0.05, 1.25))
        scene.add(cube(1.0), terrace, ring @ scale((5.0, 0.1, POOL + 5.4)))
    ball = uv_sphere(0.5, 48, 24)
    scene.add(
        ball,
        Material(albedo=(0.85, 0.3, 0.2), name="sunk ball"),
        translate((-1.2, -DEPTH + 0.5, -0.8)),
    )
    scene.add(
        ball,
        Material(albedo=(0.95, 0.8, 0.2), shininess=96, name="floating ball"),
        translate((1.0, 0.05, 0.4)),
    )
    scene.add(
        cube(0.8),
        Material(albedo=(0.3, 0.45, 0.85), name="cube"),
        translate((0.5, 0.5, -half - 1.0)),
    )
    scene.add(
        ball,
        Material(albedo=(0.35, 0.75, 0.35), name="green ball"),
        translate((-half - 1.0, 0.6, 0.8)),
    )
    scene.add_light(
        DirectionalLight(direction=(-0.4, -0.8, -0.45), color=(1.0, 0.95, 0.85), intensity=0.9)
    )
    scene.add_light(PointLight((3.0, 4.0, 4.0), color=(0.7, 0.8, 1.0), intensity=6.0))
    if water:
        absorption, scattering = (0.35, 0.08, 0.05), (0.01, 0.04, 0.05)
        scene.add_water(Water(height=0.0, size=POOL, absorption=absorption, scattering=scattering))
    if mirror:
        glass = translate((0.0, 1.5, -half - 2.6)) @ rotate_x(math.pi / 2) @ scale((0.7, 1.0, 0.3))
        scene.add(plane(POOL + 4.0, name="mirror"), Material.mirror((0.9, 0.92, 0.95)), glass)
    if fog:
        scene.fog = Fog(density=0.12, height_falloff=0.6, albedo=(0.85, 0.88, 0.92), anisotropy=0.5)
    return scene, pool_camera()
