"""The moderngl peer, run as the benchmark runs it (a process of its own), draws spheres-1080p
as vkrender does and as the float64 reference does, in both of its variants.

Rendered at 320×180 so the test stays fast; the peer is a benchmark baseline, so its images
must be the same as vkrender's before its timings mean anything. Figures measured when this
test was written (llvmpipe and lavapipe, Mesa 22.3.6, LLVM 15, AMD EPYC):

* peer vs vkrender, same variant: max 1 LSB per channel; mean |Δ| 0.0000 LSB forward,
  0.0009 deferred (at 1920×1080: 0.0000 and 0.0013). Tolerances: max 2 LSB, at most 0.1 %
  of pixels more than 1 LSB apart, mean 0.01 LSB.
* peer forward vs deferred: mean |Δ| 0.11 LSB, max 1 LSB (both G-buffers keep albedo 8-bit).
* against the reference on sampled interior pixels: max 1 LSB; tolerance 99 % within 2 LSB,
  none over 3.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from reference.color import encode_srgb8
from reference.raycast import camera_rays, ray_plane, ray_sphere
from reference.shading import PointLight as RefPointLight
from reference.shading import shade

pytest.importorskip("moderngl")

from vkrender.benchmarks.peers.process import run_peer  # noqa: E402
from vkrender.scene.workloads import spheres_1080p  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
WIDTH, HEIGHT = 320, 180
VARIANTS = ("forward", "deferred")
SPHERE_SAMPLES, GROUND_SAMPLES = 256, 128


@pytest.fixture(scope="module")
def runs() -> dict[str, tuple[dict[str, Any], np.ndarray]]:
    """One frame of each variant of the peer, each from its own process: (result, image)."""
    return {v: run_peer(v, WIDTH, HEIGHT, frames=1, warmup=0) for v in VARIANTS}


@pytest.fixture(scope="module")
def frames(runs: dict[str, tuple[dict[str, Any], np.ndarray]]) -> dict[str, np.ndarray]:
    """The peer's forward and deferred frames of spheres-1080p at 320×180."""
    return {v: image for v, (_, image) in runs.items()}


def test_runs_in_its_own_process_without_vulkan(
    runs: dict[str, tuple[dict[str, Any], np.ndarray]],
) -> None:
    for variant, (result, image) in runs.items():
        peer = result["peer"]
        assert peer["process"] == "separate" and peer["renderer"] == "moderngl"
        assert peer["pid"] != os.getpid()
        assert not peer["vulkan_imported"], f"{variant}: the peer process imported vulkan"
        assert not peer["libvulkan_mapped"], f"{variant}: libvulkan is mapped in the peer"
        assert result["variant"] == variant and result["frames"] == len(result["samples"]) == 1
        assert result["ms_min"] <= result["ms_median"] <= result["ms_max"]
        assert (
            set(result["pass_ms"])
            == set(result["pass_gl_timer_ms"])
            == ({"forward"} if variant == "forward" else {"gbuffer", "lighting"})
        )
        assert "llvmpipe" in result["device"]
        assert image.shape == (HEIGHT, WIDTH, 4) and image.dtype == np.uint8


def test_renderer_never_imports_the_peer() -> None:
    code = (
        "import pkgutil, sys, importlib, vkrender.renderer, vkrender.techniques as p\n"
        "for m in pkgutil.iter_modules(p.__path__):\n"
        "    importlib.import_module('vkrender.techniques.' + m.name)\n"
        "print(sorted(n for n in sys.modules if n.startswith('vkrender.benchmarks.peers') "
        "or n.split('.')[0] == 'moderngl'))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
        check=True,
    ).stdout
    assert out.strip() == "[]", out


@pytest.mark.parametrize("variant", VARIANTS)
def test_matches_vkrender(
    frames: dict[str, np.ndarray], renderer: Callable[..., Any], variant: str
) -> None:
    scene, camera = spheres_1080p()
    ours = renderer(WIDTH, HEIGHT).render(scene, camera, technique=variant).color
    peer = frames[variant]
    diff = np.abs(peer[..., :3].astype(int) - ours[..., :3].astype(int))
    over_1 = float((diff.max(axis=-1) > 1).mean())
    assert diff.max() <= 2, f"{variant}: max |peer - vkrender| = {diff.max()} LSB"
    assert over_1 <= 0.001, f"{variant}: {over_1:.2%} of pixels more than 1 LSB apart"
    assert diff.mean() <= 0.01, f"{variant}: mean |peer - vkrender| = {diff.mean():.4f} LSB"
    assert np.all(peer[..., 3] == 255)


def reference_hits() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Ray-cast exact spheres and the bounded ground quad: (object id, t, origins, dirs).

    Ids are scene instance indices, -1 where nothing is hit.
    """
    scene, camera = spheres_1080p()
    origins, dirs = camera_rays(
        camera.eye, camera.target, camera.up, camera.fov_y_deg, WIDTH, HEIGHT
    )
    best_t = np.full((HEIGHT, WIDTH), np.inf)
    ids = np.full((HEIGHT, WIDTH), -1)
    for k, inst in enumerate(scene.instances):
        mesh = inst.mesh
        if mesh.name == "ground":
            half = float(np.abs(mesh.positions[:, [0, 2]]).max())
            t = ray_plane(origins, dirs, inst.transform[:3, 3], (0.0, 1.0, 0.0))
            x = origins + np.nan_to_num(t, nan=0.0)[..., None] * dirs
            t = np.where((np.abs(x[..., 0]) <= half) & (np.abs(x[..., 2]) <= half), t, np.nan)
        else:
            radius = float(np.linalg.norm(mesh.positions, axis=1).max())
            t = ray_sphere(origins, dirs, inst.transform[:3, 3], radius)
        nearer = np.isfinite(t) & (t < best_t)
        best_t = np.where(nearer, t, best_t)
        ids = np.where(nearer, k, ids)
    return ids, best_t, origins, dirs


def test_forward_and_deferred_agree(frames: dict[str, np.ndarray]) -> None:
    forward, deferred = frames["forward"], frames["deferred"]
    assert forward.shape == deferred.shape == (HEIGHT, WIDTH, 4)
    assert forward.dtype == deferred.dtype == np.uint8
    diff = np.abs(forward[..., :3].astype(int) - deferred[..., :3].astype(int))
    assert diff.mean() < 0.25, f"mean |forward - deferred| = {diff.mean():.3f} LSB"
    assert diff.max() <= 2, f"max |forward - deferred| = {diff.max()} LSB"
    assert np.all(forward[..., 3] == 255) and np.all(deferred[..., 3] == 255)


@pytest.mark.parametrize("variant", VARIANTS)
def test_matches_reference(frames: dict[str, np.ndarray], variant: str) -> None:
    scene, camera = spheres_1080p()
    image = frames[variant]
    ids, t, origins, dirs = reference_hits()

    background = ids < 0
    assert np.all(image[background][:, :3] == 0), "background pixels must be black"

    interior = np.zeros_like(ids, dtype=bool)
    centre = ids[1:-1, 1:-1]
    interior[1:-1, 1:-1] = (
        (centre >= 0)
        & (ids[:-2, 1:-1] == centre)
        & (ids[2:, 1:-1] == centre)
        & (ids[1:-1, :-2] == centre)
        & (ids[1:-1, 2:] == centre)
    )
    ground = len(scene.instances) - 1
    rng = np.random.default_rng(1)
    rows, cols = [], []
    for mask, count in (
        (interior & (ids != ground), SPHERE_SAMPLES),
        (interior & (ids == ground), GROUND_SAMPLES),
    ):
        r, c = np.nonzero(mask)
        pick = rng.choice(r.size, size=count, replace=False)
        rows.append(r[pick])
        cols.append(c[pick])
    rows, cols = np.concatenate(rows), np.concatenate(cols)

    k = ids[rows, cols]
    x = origins[rows, cols] + t[rows, cols][:, None] * dirs[rows, cols]
    centres = np.array([inst.transform[:3, 3] for inst in scene.instances])[k]
    radius = float(np.linalg.norm(scene.instances[0].mesh.positions, axis=1).max())
    n = np.where((k == ground)[:, None], np.array([0.0, 1.0, 0.0]), (x - centres) / radius)
    materials = [inst.material for inst in scene.instances]
    kd = np.array([m.albedo for m in materials])[k]
    f0 = np.array([m.f0 for m in materials])[k]
    s = np.array([m.shininess for m in materials], dtype=np.float64)[k]
    lights = [RefPointLight(light.position, light.radiance) for light in scene.lights]
    expected = encode_srgb8(shade(x, n, -dirs[rows, cols], kd, f0, s, lights, scene.ambient))

    diff = np.abs(image[rows, cols, :3].astype(int) - expected.astype(int)).max(axis=1)
    within = float(np.mean(diff <= 2))
    assert within >= 0.99, (
        f"{variant}: {within:.1%} of {diff.size} pixels within 2 LSB "
        f"(max {diff.max()} LSB, mean {diff.mean():.3f})"
    )
    assert diff.max() <= 3, f"{variant}: max difference {diff.max()} LSB"
