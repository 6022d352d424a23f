"""Standard workloads: scenes every renderer (this one or a peer) can draw identically.

`spheres_1080p` is SPEC §9, every constant as written there. `occluded_city` is the
occlusion-culling workload: three walls in front of the camera hide most of a city.
"""

from __future__ import annotations

import colorsys
import math
from dataclasses import replace

import numpy as np

from . import procedural
from .camera import Camera
from .geometry import cube, plane, uv_sphere
from .lights import DirectionalLight, PointLight
from .materials import Material
from .scene import Scene
from .texture import Sampler, Texture
from .transforms import scale, translate

SPHERES_1080P_SIZE = (1920, 1080)


def spheres_1080p(segments: int = 96, rings: int = 48, lights: int = 32) -> tuple[Scene, Camera]:
    """64 UV spheres (96×48) in an 8×8 grid on a 20×20 ground quad, 32 coloured point lights.

    Lambert + the lecture's energy-normalised Blinn-Phong, F0 = 0.04, shininess 64,
    ambient 0.03·k_d, lights L_i = (4/π)·HSV(i/32, 0.5, 1) falling off as 1/d².

    The scaling benchmark varies one of ``segments`` × ``rings`` (the spheres' tessellation)
    and ``lights`` at a time; with n lights, light i sits at angle 2πi/n on the same circle,
    coloured HSV(i/n, 0.5, 1), of intensity (4/π)·32/n, so the scene's total light (and how
    much of the image clamps) stays that of the standard workload.
    """
    if segments < 3 or rings < 2 or lights < 0:
        raise ValueError(
            f"spheres_1080p needs segments >= 3, rings >= 2 and lights >= 0, got "
            f"{segments}, {rings}, {lights}"
        )
    scene = Scene(ambient=(0.03, 0.03, 0.03), background=(0.0, 0.0, 0.0))
    sphere = uv_sphere(0.5, segments, rings, name=f"sphere{segments}x{rings}")
    for iz in range(8):
        for ix in range(8):
            k = 8 * iz + ix
            albedo = colorsys.hsv_to_rgb(k / 64, 0.65, 0.85)
            scene.add(
                sphere,
                Material(albedo=albedo, f0=0.04, shininess=64, name=f"sphere{k}"),
                translate((-5.25 + 1.5 * ix, 0.5, -5.25 + 1.5 * iz)),
            )
    scene.add(
        plane(20.0, name="ground"),
        Material(albedo=(0.5, 0.5, 0.5), f0=0.04, shininess=64, name="ground"),
    )
    for i in range(lights):
        a = 2 * math.pi * i / lights
        color = colorsys.hsv_to_rgb(i / lights, 0.5, 1.0)
        scene.add_light(
            PointLight(
                (6 * math.cos(a), 3.0, 6 * math.sin(a)),
                color=color,
                intensity=4 / math.pi * 32 / lights,
            )
        )
    camera = Camera(
        eye=(0.0, 6.0, 14.0), target=(0.0, 0.0, 0.0), fov_y_deg=45.0, near=0.1, far=100.0
    )
    return scene, camera


def spheres_1080p_textured(size: int = 512) -> tuple[Scene, Camera]:
    """`spheres_1080p` with an albedo map on every sphere: 64 distinct ``size``² sRGB
    checkerboards (mipmapped, sampled trilinear with repeat), each multiplying the sphere's
    k_d; the ground stays untextured. The benchmark's textured variant."""
    scene, camera = spheres_1080p()
    for k, inst in enumerate(scene.instances[:64]):
        light = 0.55 + 0.45 * (k % 8) / 7
        pixels = procedural.checker(size, 8 + 2 * (k // 8), (1.0, 1.0, 1.0), (light,) * 3)
        tex = Texture.from_array(pixels, srgb=True, name=f"sphere{k} checker")
        scene.instances[k] = replace(
            inst, material=replace(inst.material, albedo_texture=tex, sampler=Sampler())
        )
    return scene, camera


def many_lights(count: int, seed: int = 7, light_range: float = 2.5) -> tuple[Scene, Camera]:
    """A 7×7 field of spheres on a ground quad under ``count`` small lights of finite range,
    scattered at random (fixed seed): the workload of tiled light culling."""
    rng = np.random.default_rng(seed)
    scene = Scene(ambient=(0.02, 0.02, 0.02))
    scene.add(plane(24.0), Material(albedo=(0.5, 0.5, 0.5), shininess=32, name="ground"))
    ball = uv_sphere(0.6, 24, 12)
    for x in np.linspace(-8, 8, 7):
        for z in np.linspace(-8, 8, 7):
            scene.add(
                ball,
                Material(albedo=tuple(rng.uniform(0.2, 0.9, 3)), shininess=64),
                translate((x, 0.6, z)),
            )
    for _ in range(count):
        pos = (rng.uniform(-11, 11), rng.uniform(0.3, 2.0), rng.uniform(-11, 11))
        scene.add_light(
            PointLight(
                pos,
                color=tuple(rng.uniform(0.3, 1.0, 3)),
                intensity=float(rng.uniform(0.5, 2.0)),
                range=light_range,
            )
        )
    return scene, Camera(eye=(0.0, 9.0, 13.0), target=(0.0, 0.0, 0.0), fov_y_deg=50.0)


def cube_room() -> tuple[Scene, tuple[float, float, float]]:
    """The cube-map workload: 24 UV spheres (64×32, 4,032 triangles each: ~97k with the
    floor, walls and ceiling) around a point, in every direction, under 4 point lights;
    and that point, the cube map's centre."""
    scene = Scene(ambient=(0.03, 0.03, 0.03), background=(0.1, 0.1, 0.12))
    ball = uv_sphere(0.5, 64, 32, name="sphere64x32")
    for k in range(24):
        # A Fibonacci sphere of directions, at radius 4 around the centre (0, 2, 0).
        y = 1.0 - 2.0 * (k + 0.5) / 24
        a = k * math.pi * (3.0 - math.sqrt(5.0))
        r = math.sqrt(1.0 - y * y)
        albedo = colorsys.hsv_to_rgb(k / 24, 0.6, 0.85)
        scene.add(
            ball,
            Material(albedo=albedo, f0=0.04, shininess=32, name=f"ball{k}"),
            translate((4.0 * r * math.cos(a), 2.0 + 4.0 * y, 4.0 * r * math.sin(a))),
        )
    scene.add(plane(20.0, name="floor"), Material(albedo=(0.5, 0.5, 0.5), name="floor"))
    for i in range(4):
        a = 2 * math.pi * (i + 0.5) / 4
        scene.add_light(PointLight((3 * math.cos(a), 5.0, 3 * math.sin(a)), intensity=6.0))
    return scene, (0.0, 2.0, 0.0)


OCCLUDED_CITY_SIZE = (1280, 720)


def occluded_city(count: int = 2000, seed: int = 3) -> tuple[Scene, Camera]:
    """``count`` domed towers (ellipsoids of 528 triangles) on a 2-unit grid behind three
    8-unit-high walls that fill the view but for two narrow gaps; one directional light.

    Most towers are hidden behind the walls from `occluded_city_camera` (any ``t``), a few
    show through the gaps. No two surfaces are coplanar, so the image does not depend on
    the order instances are drawn in.
    """
    rng = np.random.default_rng(seed)
    scene = Scene(ambient=(0.08, 0.08, 0.08), background=(0.55, 0.7, 0.9))
    scene.add(plane(400.0, name="ground"), Material(albedo=(0.35, 0.35, 0.33), name="ground"))
    wall = cube(1.0, name="wall")
    for x, width in ((-9.0, 8.0), (0.0, 9.0), (9.0, 8.0)):  # gaps at |x| in [4.5, 5]
        scene.add(
            wall,
            Material(albedo=(0.6, 0.55, 0.5), name="wall"),
            translate((x, 4.0, 6.0)) @ scale((width, 8.0, 0.6)),
        )
    tower = uv_sphere(0.8, 24, 12, name="tower")
    columns = 40
    for k in range(count):
        ix, iz = k % columns, k // columns
        height = float(rng.uniform(1.0, 3.0))
        scene.add(
            tower,
            Material(albedo=tuple(rng.uniform(0.2, 0.9, 3)), name=f"tower{k}"),
            translate((-39.0 + 2.0 * ix, 0.8 * height + 0.02, -2.0 * iz))
            @ scale((1.0, height, 1.0)),
        )
    scene.add_light(DirectionalLight((-0.4, -1.0, -0.6), intensity=1.5))
    return scene, occluded_city_camera(0.0)


def occluded_city_camera(t: float) -> Camera:
    """The camera of `occluded_city` at time ``t`` (a slow sideways sway and bob)."""
    x, y = 1.5 * math.sin(t), 2.0 + 0.3 * math.sin(2.0 * t)
    return Camera(eye=(x, y, 16.0), target=(0.5 * x, 2.5, 0.0), fov_y_deg=50.0, far=200.0)
