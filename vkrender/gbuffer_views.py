"""The G-buffer as numpy arrays a user can read, and as images a person can look at."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .color import linear_to_srgb
from .io.images import save_png


def oct_decode(e: np.ndarray) -> np.ndarray:
    """Octahedral [-1,1]² → unit vectors (the inverse of glsl/lib/normals.glsl oct_encode)."""
    e = np.asarray(e, dtype=np.float64)
    n = np.dstack([e[..., 0], e[..., 1], 1.0 - np.abs(e[..., 0]) - np.abs(e[..., 1])])
    t = np.maximum(-n[..., 2], 0.0)
    n[..., 0] -= np.where(n[..., 0] >= 0, t, -t)
    n[..., 1] -= np.where(n[..., 1] >= 0, t, -t)
    return (n / np.linalg.norm(n, axis=-1, keepdims=True)).astype(np.float32)


MATERIAL_TARGETS = ("roughness_metallic", "emissive", "occlusion")
"""The G-buffer targets only scenes with roughness-metallic, emissive or occlusion maps have."""


def decode_gbuffer(raw: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Raw attachment views → ``albedo`` (H×W×3 linear k_d), ``normal`` (H×W×3 unit world
    normals), ``instance`` (H×W instance index), ``light_count`` (H×W lights evaluated),
    and where the scene's maps gave the G-buffer those targets: ``roughness`` and
    ``metallic`` (H×W, the instance's values × the map's G and B), ``emissive`` (H×W×3
    radiance) and ``occlusion`` (H×W, the indirect light's factor 1 + s (ao - 1))."""
    albedo = (raw["albedo"][..., :3] / np.float32(255.0)).astype(np.float32)
    normal = oct_decode(np.maximum(raw["normal"] / 32767.0, -1.0))
    out = {
        "albedo": albedo,
        "normal": normal,
        "instance": raw["instance"][..., 0].copy(),
        "light_count": raw["light_count"][..., 0].copy(),
    }
    if "roughness_metallic" in raw:
        rm = (raw["roughness_metallic"] / np.float32(65535.0)).astype(np.float32)
        out["roughness"], out["metallic"] = rm[..., 0].copy(), rm[..., 1].copy()
    if "emissive" in raw:
        out["emissive"] = raw["emissive"][..., :3].astype(np.float32)
    if "occlusion" in raw:
        out["occlusion"] = (raw["occlusion"][..., 0] / np.float32(255.0)).astype(np.float32)
    return out


def write_debug_views(
    gbuffer: dict[str, np.ndarray],
    depth_linear: np.ndarray,
    out_dir: str | Path,
    stem: str = "render",
) -> list[Path]:
    """One PNG per attachment: albedo, normal (n·½+½), instance (hashed colours), depth
    (near = white), lights evaluated per pixel (black = 0 … white = the maximum), and the
    material targets the scene has: roughness, metallic and occlusion (grey, 0 … 1) and
    emissive (clamped, sRGB-encoded)."""
    out = Path(out_dir)
    covered = np.isfinite(depth_linear)
    paths = []
    albedo = linear_to_srgb(gbuffer["albedo"] * covered[..., None])  # shown as it would render
    paths.append(
        save_png(
            np.dstack([albedo, np.ones(albedo.shape[:2])]).astype(np.float32),
            out / f"{stem}.albedo.png",
        )
    )
    normal = (gbuffer["normal"] * 0.5 + 0.5) * covered[..., None]
    paths.append(
        save_png(
            np.dstack([normal, np.ones(normal.shape[:2])]).astype(np.float32),
            out / f"{stem}.normal.png",
        )
    )
    ids = gbuffer["instance"].astype(np.uint64) + np.uint64(1)  # id 0 must not be black
    hashed = (ids * np.uint64(2654435761)) % np.uint64(1 << 24)
    rgb = np.dstack([(hashed >> np.uint64(s)) & np.uint64(255) for s in (16, 8, 0)])
    rgb = (rgb * covered[..., None]).astype(np.uint8)
    paths.append(save_png(rgb, out / f"{stem}.instance.png"))
    d = np.where(covered, depth_linear, np.nan)
    lo, hi = np.nanmin(d) if covered.any() else 0, np.nanmax(d) if covered.any() else 1
    shade = np.where(covered, 1.0 - (d - lo) / max(hi - lo, 1e-9), 0.0)
    paths.append(
        save_png(
            np.dstack([shade] * 3 + [np.ones_like(shade)]).astype(np.float32),
            out / f"{stem}.depth.png",
        )
    )
    if "light_count" in gbuffer:
        counts = gbuffer["light_count"].astype(np.float64)
        heat = counts / max(counts.max(), 1.0)
        paths.append(
            save_png(
                np.dstack([heat] * 3 + [np.ones_like(heat)]).astype(np.float32),
                out / f"{stem}.light_count.png",
            )
        )
    for name in ("roughness", "metallic", "occlusion"):  # material targets: values in [0, 1]
        if name in gbuffer:
            grey = np.clip(gbuffer[name], 0.0, 1.0) * covered
            paths.append(
                save_png(
                    np.dstack([grey] * 3 + [np.ones_like(grey)]).astype(np.float32),
                    out / f"{stem}.{name}.png",
                )
            )
    if "emissive" in gbuffer:
        glow = linear_to_srgb(np.clip(gbuffer["emissive"], 0.0, 1.0) * covered[..., None])
        paths.append(
            save_png(
                np.dstack([glow, np.ones(glow.shape[:2])]).astype(np.float32),
                out / f"{stem}.emissive.png",
            )
        )
    return paths
