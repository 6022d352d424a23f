"""Point clouds of rendered frames: pixels back-projected through their camera, and
written as PLY (binary, x y z and 8-bit RGBA per vertex) through trimesh."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..scene.camera import Camera
from .files import write_atomic


def back_project(z_depth: np.ndarray, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) float64 world points of the pixels with ``z_depth`` > 0 and the (H, W) mask of
    those pixels. Pixel (x, y)'s centre is NDC ((x + ½) / W · 2 − 1, (y + ½) / H · 2 − 1);
    the projection P of ``camera`` gives view space: perspective X = z (x_ndc + P02) / P00,
    orthographic X = (x_ndc − P03) / P00 (and Y alike), Z = −z; then the camera's pose."""
    z = np.asarray(z_depth, dtype=np.float64)
    if z.ndim != 2:
        raise ValueError(f"z_depth must be an (H, W) image, got shape {z.shape}")
    h, w = z.shape
    p = camera.projection(w / h)
    covered = z > 0.0
    ys, xs = np.nonzero(covered)
    zc = z[covered]
    x_ndc = (xs + 0.5) / w * 2.0 - 1.0
    y_ndc = (ys + 0.5) / h * 2.0 - 1.0
    if camera.ortho_height is not None:
        vx, vy = (x_ndc - p[0, 3]) / p[0, 0], (y_ndc - p[1, 3]) / p[1, 1]
    else:
        vx, vy = zc * (x_ndc + p[0, 2]) / p[0, 0], zc * (y_ndc + p[1, 2]) / p[1, 1]
    view = np.stack([vx, vy, -zc, np.ones_like(zc)], axis=1)
    world = view @ camera.pose("opengl").T
    return world[:, :3], covered


def save_ply(points: np.ndarray, colours: np.ndarray, path: str | Path) -> Path:
    """Write (N, 3) ``points`` with (N, 4) uint8 RGBA ``colours`` as a binary PLY."""
    import trimesh

    pts = np.asarray(points, dtype=np.float64)
    cols = np.asarray(colours)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must be (N, 3), got shape {pts.shape}")
    if cols.shape != (len(pts), 4) or cols.dtype != np.uint8:
        raise ValueError(
            f"colours must be (N, 4) uint8 like the points, got {cols.shape} {cols.dtype}"
        )
    cloud = trimesh.PointCloud(pts, colors=cols)
    data = cloud.export(file_type="ply")
    return write_atomic(path, lambda f: f.write(data))
