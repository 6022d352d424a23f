"""The moderngl peer draws spheres-1080p like the float64 reference, in both of its variants.

Rendered at 320×180 so the test stays fast; the peer is a benchmark baseline, so its images
must be the same as vkrender's before its timings mean anything. Figures measured when this
test was written (llvmpipe, Mesa 22.3.6): forward vs deferred mean |Δ| 0.11 LSB per channel,
max 1 LSB (27% of pixels 1 LSB apart in some channel: the deferred albedo is 8-bit). Against
the reference on every interior pixel (7,784 sphere, 24,020 ground), both variants: max 1 LSB;
exact on 95% / 99.99% (forward) and 79% / 49% (deferred) of sphere / ground pixels.
"""
from __future__ import annotations

import numpy as np
import pytest

from reference.color import encode_srgb8
from reference.raycast import camera_rays, ray_plane, ray_sphere
from reference.shading import PointLight as RefPointLight
from reference.shading import shade

moderngl = pytest.importorskip("moderngl")

from vkrender.peers.moderngl_peer import ModernGLPeer  # noqa: E402
from vkrender.scene.workloads import spheres_1080p  # noqa: E402

WIDTH, HEIGHT = 320, 180
SPHERE_SAMPLES, GROUND_SAMPLES = 256, 128


@pytest.fixture(scope="module")
def frames() -> dict[str, np.ndarray]:
    """The forward and deferred frames of spheres-1080p at 320×180."""
    scene, camera = spheres_1080p()
    with ModernGLPeer(scene, camera, WIDTH, HEIGHT) as peer:
        peer.forward()
        forward = peer.read()
        peer.deferred()
        deferred = peer.read()
    return {"forward": forward, "deferred": deferred}


def reference_hits() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Ray-cast exact spheres and the bounded ground quad: (object id, t, origins, dirs).

    Ids are scene instance indices, -1 where nothing is hit.
    """
    scene, camera = spheres_1080p()
    origins, dirs = camera_rays(camera.eye, camera.target, camera.up, camera.fov_y_deg,
                                WIDTH, HEIGHT)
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


@pytest.mark.parametrize("variant", ["forward", "deferred"])
def test_matches_reference(frames: dict[str, np.ndarray], variant: str) -> None:
    scene, camera = spheres_1080p()
    image = frames[variant]
    ids, t, origins, dirs = reference_hits()

    background = ids < 0
    assert np.all(image[background][:, :3] == 0), "background pixels must be black"

    interior = np.zeros_like(ids, dtype=bool)
    centre = ids[1:-1, 1:-1]
    interior[1:-1, 1:-1] = ((centre >= 0) & (ids[:-2, 1:-1] == centre) & (ids[2:, 1:-1] == centre)
                            & (ids[1:-1, :-2] == centre) & (ids[1:-1, 2:] == centre))
    ground = len(scene.instances) - 1
    rng = np.random.default_rng(1)
    rows, cols = [], []
    for mask, count in ((interior & (ids != ground), SPHERE_SAMPLES),
                        (interior & (ids == ground), GROUND_SAMPLES)):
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
    assert within >= 0.99, (f"{variant}: {within:.1%} of {diff.size} pixels within 2 LSB "
                            f"(max {diff.max()} LSB, mean {diff.mean():.3f})")
    assert diff.max() <= 3, f"{variant}: max difference {diff.max()} LSB"
