"""Benchmark rows of the path tracer (`vkrender bench --micro path`): the BVH build of
spheres-1080p, rays per second on a closed Lambert room lit by an emissive square and on
spheres-1080p, and the time of one sample a pixel of spheres-1080p (the goal: at most 1 s
at 640×360 on the project's 2-core machine)."""

from __future__ import annotations

import statistics
import time

import numpy as np

from ..renderer import Renderer
from ..scene.bvh import build, world_triangles
from ..scene.camera import Camera
from ..scene.geometry import Mesh
from ..scene.materials import Material
from ..scene.scene import Scene
from ..scene.workloads import spheres_1080p


def _quad(o: tuple, u: tuple, v: tuple) -> Mesh:
    o_, u_, v_ = (np.asarray(a, np.float32) for a in (o, u, v))
    n = np.cross(u_, v_)
    p = np.array([o_, o_ + u_, o_ + u_ + v_, o_ + v_], np.float32)
    return Mesh(
        p,
        np.tile(n / np.linalg.norm(n), (4, 1)),
        np.zeros((4, 2), np.float32),
        np.array([[0, 1, 2], [0, 2, 3]], np.uint32),
    )


def cornell_room() -> tuple[Scene, Camera]:
    """A closed unit box, Lambert walls (red left, green right, grey else), an emissive
    0.2 × 0.2 square under the ceiling: the path tracer's benchmark and gallery room."""
    grey, red, green = (0.6, 0.6, 0.6), (0.6, 0.1, 0.1), (0.1, 0.6, 0.1)
    walls = [
        ((0, 0, 0), (0, 0, 1), (1, 0, 0), grey),
        ((0, 1, 0), (1, 0, 0), (0, 0, 1), grey),
        ((0, 0, 0), (1, 0, 0), (0, 1, 0), grey),
        ((0, 0, 1), (0, 1, 0), (1, 0, 0), grey),
        ((0, 0, 0), (0, 1, 0), (0, 0, 1), red),
        ((1, 0, 0), (0, 0, 1), (0, 1, 0), green),
    ]
    scene = Scene(ambient=(0, 0, 0), background=(0, 0, 0))
    for o, u, v, albedo in walls:
        scene.add(_quad(o, u, v), Material(albedo=albedo, model="lambert"))
    light = Material(albedo=(0, 0, 0), model="lambert", emission=(10, 10, 10), name="light")
    scene.add(_quad((0.4, 1.0 - 1e-4, 0.4), (0.2, 0, 0), (0, 0, 0.2)), light)
    camera = Camera(eye=(0.5, 0.45, 0.97), target=(0.5, 0.35, 0.0), fov_y_deg=60.0, near=0.01)
    return scene, camera


def bench_bvh(repeats: int = 3) -> dict:
    """Median time to build the BVH of spheres-1080p's 577,538 world triangles."""
    scene, _ = spheres_1080p()
    tri, _, _ = world_triangles(scene.instances)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        tree = build(tri)
        times.append((time.perf_counter() - t0) * 1e3)
    return {
        "workload": "spheres-1080p",
        "variant": "path-bvh-build",
        "triangles": int(tri.shape[0]),
        "nodes": tree.node_count,
        "depth": tree.depth,
        "build_ms_median": round(statistics.median(times), 1),
        "build_ms_min": round(min(times), 1),
        "repeats": repeats,
        "goal_ms": 2000,
    }


def bench_rays(
    name: str,
    scene: Scene,
    camera: Camera,
    size: tuple[int, int],
    samples: int,
    bounces: int,
    runs: int,
    device: str | None,
) -> dict:
    """Rays per second and ms per sample a pixel of one prepared path frame (first run
    untimed: it compiles)."""
    width, height = size
    with Renderer(width, height, device=device) as r:
        with r.prepare(scene, camera, technique="path", samples=samples, bounces=bounces) as p:
            p.run()
            wall, rays = [], []
            for _ in range(runs):
                t0 = time.perf_counter()
                p.run()
                wall.append(time.perf_counter() - t0)
                rays.append(p.rays())
    seconds = statistics.median(wall)
    return {
        "workload": name,
        "variant": f"path-{bounces}-bounces",
        "width": width,
        "height": height,
        "triangles": scene.triangle_count,
        "lights": len(scene.lights),
        "samples_per_run": samples,
        "rays_per_s": round(statistics.median(rays) / seconds),
        "ms_per_spp": round(seconds * 1e3 / samples, 1),
        "ms_min_per_spp": round(min(wall) * 1e3 / samples, 1),
    }


def bench_path(
    runs: int = 3, device: str | None = None, size: tuple[int, int] = (640, 360)
) -> list[dict]:
    """Every row: BVH build, the room, spheres-1080p at ``size`` (8 bounces, 1 spp a run)."""
    rows = [bench_bvh(max(1, min(3, runs)))]
    room, room_cam = cornell_room()
    rows.append(bench_rays("cornell-room", room, room_cam, size, 4, 8, runs, device))
    spheres, cam = spheres_1080p()
    row = bench_rays("spheres-1080p", spheres, cam, size, 1, 8, runs, device)
    if size == (640, 360):
        row["goal_ms_per_spp"] = 1000
    rows.append(row)
    return rows


def path_line(r: dict) -> str:
    """The benchmark table's line of a path row (the BVH build or a rays/s row)."""
    if "build_ms_median" in r:
        return (
            f"{r['workload']:<20} {r['variant']:<20} {r['build_ms_median']:.0f} ms for "
            f"{r['triangles']} triangles ({r['nodes']} nodes, depth {r['depth']})"
        )
    return (
        f"{r['workload']:<20} {r['variant']:<20} {r['rays_per_s'] / 1e6:.2f} Mrays/s, "
        f"{r['ms_per_spp']:.1f} ms a sample a pixel at {r['width']}x{r['height']}"
    )
