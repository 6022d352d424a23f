"""What the media cost (the lecture's light and matter): ``spheres-1080p`` under an
exponential height fog lit by a sun, forward and deferred, as a ratio to the same frames
without fog (frames alternating, `alternated`). The goal: fog at most 1.1× its frame."""

from __future__ import annotations

import dataclasses

from ..renderer import Renderer
from ..scene.fog import Fog
from ..scene.lights import DirectionalLight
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
