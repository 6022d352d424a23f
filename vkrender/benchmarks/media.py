"""What the media and the mirror cost (the lecture's light and matter, and its stencil):
``spheres-1080p`` under an exponential height fog lit by a sun, forward and deferred, and
``spheres-1080p`` with a planar mirror along the back of its ground and with a water
surface over its ground (forward), each as a ratio to the same frames without (frames
alternating, `alternated`). The goals: fog at most 1.1× its frame, water at most 2.5×."""

from __future__ import annotations

import dataclasses
import math

from ..renderer import Renderer
from ..scene.fog import Fog
from ..scene.geometry import plane
from ..scene.lights import DirectionalLight
from ..scene.materials import Material
from ..scene.transforms import rotate_x, scale, translate
from ..scene.water import Water
from ..scene.workloads import spheres_1080p
from .timing import alternated

BENCH_FOG = Fog(density=0.04, height_falloff=0.3, albedo=(0.8, 0.85, 0.9), anisotropy=0.5)
"""The benchmark's fog: thin near the ground, thinner above, forward scattering."""
BENCH_SUN = DirectionalLight(direction=(-0.3, -0.6, -0.7), color=(1.0, 0.95, 0.85), intensity=0.3)
"""The sun it scatters (added to both sides, so the ratio is the fog's alone)."""


def bench_fog(renderer: Renderer, frames: int, warmup: int) -> list[dict]:
    """Fog on / fog off on ``spheres-1080p`` plus a sun, forward and deferred."""
    scene, camera = spheres_1080p()
    scene.lights = [*scene.lights[:31], BENCH_SUN]  # 32 lights, as the workload has
    fogged = dataclasses.replace(scene, fog=BENCH_FOG)
    rows = []
    for technique in ("forward", "deferred"):
        res = alternated(renderer, scene, fogged, camera, technique, frames, warmup)
        res["no_fog_ms_median"] = res.pop("base_ms_median")
        res["vs_no_fog"] = round(res["ms_median"] / res["no_fog_ms_median"], 3)
        rows.append({"variant": technique, **res})
    return rows


BENCH_MIRROR = translate((0.0, 2.0, -10.0)) @ rotate_x(math.pi / 2) @ scale((1.0, 1.0, 0.2))
"""The benchmark's mirror: a 20 × 4 wall on the ground's back edge, facing the camera."""


def bench_mirror(renderer: Renderer, frames: int, warmup: int) -> list[dict]:
    """A planar mirror on / off on ``spheres-1080p`` (forward: the reflected view, the
    stencil and the composite against the plain frame)."""
    scene, camera = spheres_1080p()
    mirrored = dataclasses.replace(scene, instances=list(scene.instances))
    mirrored.add(plane(20.0, name="mirror"), Material.mirror((0.9, 0.9, 0.9)), BENCH_MIRROR)
    res = alternated(renderer, scene, mirrored, camera, "forward", frames, warmup)
    res["no_mirror_ms_median"] = res.pop("base_ms_median")
    res["vs_no_mirror"] = round(res["ms_median"] / res["no_mirror_ms_median"], 3)
    return [{"variant": "forward", **res}]


BENCH_WATER = Water(height=0.25, size=20.0)
"""The benchmark's water: over the whole ground, half a sphere's radius deep."""


def bench_water(renderer: Renderer, frames: int, warmup: int) -> list[dict]:
    """Water on / off on ``spheres-1080p`` (forward: the reflected view, the refraction
    copy and the surface against the plain frame)."""
    scene, camera = spheres_1080p()
    wet = dataclasses.replace(scene, water=BENCH_WATER)
    res = alternated(renderer, scene, wet, camera, "forward", frames, warmup)
    res["no_water_ms_median"] = res.pop("base_ms_median")
    res["vs_no_water"] = round(res["ms_median"] / res["no_water_ms_median"], 3)
    return [{"variant": "forward", **res}]
