"""The first frame of a helmet-like glTF file (``bench --micro first-frame``): the time from
a fresh process to the first image as a numpy array, by phase.

The file (`write_helmet_like`) is written once into a temporary folder: a UV sphere with
five 2048² PNG maps (base colour, metallic-roughness, normal, occlusion, emissive), as
Khronos' DamagedHelmet has, deterministic. Each run is a new Python process (nothing of an
earlier run is warm in it) that imports vkrender, loads the file (PNG decode), makes a
`Renderer` and renders once with readback; `child_run` times the phases:

- ``import_ms``, ``load_ms`` (`vkrender.io.gltf.load`, the PNG decode), ``renderer_ms``
  (the device);
- ``maps_ms``: `MaterialMaps` (staging, recording and submitting the uploads and mips);
- ``pipelines_ms``: every ``vkCreate*Pipelines`` call, summed;
- ``upload_wait_ms``: the time the first frame waited for the uploads after its pipelines
  were built (the part of the uploads the compiles did not hide);
- ``draw_ms``: the rest of the first render (recording, the draw, the readback);
- ``first_frame_ms``: load + renderer + render, ``total_ms`` with the import;
- ``cpu_ms``: the CPU time of the whole process over ``total_ms``, every thread (the
  driver's too): the work done, which a loaded machine does not inflate as it does the
  wall times.

Mesa's own disk shader cache (``MESA_SHADER_CACHE_DIR``) keeps llvmpipe's compiled code
between processes, so the row runs once with an empty cache folder (``cold``) and then
``runs`` times with the folder that run filled (``warm``). lavapipe's VkPipelineCache (Mesa
22.3) returns only its 32-byte header, so it carries nothing between processes.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

MAP_SIDE = 2048
PHASES = (
    "import_ms",
    "load_ms",
    "renderer_ms",
    "maps_ms",
    "pipelines_ms",
    "upload_wait_ms",
    "draw_ms",
    "first_frame_ms",
    "total_ms",
    "cpu_ms",
)


def helmet_maps(side: int = MAP_SIDE) -> list[np.ndarray]:
    """Five deterministic RGB maps of ``side``²: smooth waves with a little noise, so the
    PNGs compress about as photographs' maps do (~8 MB each at 2048²)."""
    y, x = np.mgrid[0:side, 0:side].astype(np.float32) / side
    rng = np.random.default_rng(7)
    maps = []
    for k in range(5):
        waves = np.stack(
            [
                np.sin(x * (k + 3) * 2 * np.pi) * 100 + 120,
                np.cos(y * (k + 2) * 2 * np.pi) * 100 + 120,
                x * y * 255,
            ],
            axis=-1,
        )
        noise = rng.integers(0, 24, (side, side, 3), dtype=np.uint8)
        maps.append((waves + noise).clip(0, 255).astype(np.uint8))
    return maps


def write_helmet_like(folder: str | os.PathLike[str], side: int = MAP_SIDE) -> Path:
    """``folder/helmet.gltf``: a UV sphere with five ``side``² PNG maps beside it."""
    from ..io.gltf_writer import GltfWriter
    from ..scene.geometry import uv_sphere

    w = GltfWriter()
    tex = [w.texture(w.image_png(m, f"map{k}.png")) for k, m in enumerate(helmet_maps(side))]
    pbr = w.lib.PbrMetallicRoughness(
        baseColorTexture=w.lib.TextureInfo(index=tex[0]),
        metallicRoughnessTexture=w.lib.TextureInfo(index=tex[1]),
    )
    mat = w.material(
        name="helmet",
        pbrMetallicRoughness=pbr,
        normalTexture=w.lib.NormalMaterialTexture(index=tex[2]),
        occlusionTexture=w.lib.OcclusionTextureInfo(index=tex[3]),
        emissiveTexture=w.lib.TextureInfo(index=tex[4]),
        emissiveFactor=[1.0, 1.0, 1.0],
    )
    w.node(mesh=w.mesh(uv_sphere(1.0, 128, 96), mat), name="helmet")
    return w.save(Path(folder) / "helmet.gltf")


class _Clock:
    """Sums the wall time of calls to the wrapped functions, per phase."""

    def __init__(self) -> None:
        self.ms: dict[str, float] = {}

    def wrap(self, owner: Any, name: str, phase: str) -> None:
        inner = getattr(owner, name)

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.ms[phase] = self.ms.get(phase, 0.0) + (time.perf_counter() - t0) * 1e3

        setattr(owner, name, timed)


def child_run(path: Path, width: int, height: int, device: str | None) -> dict[str, float]:
    """One first frame in this (fresh) process, by phase (see the module docstring)."""
    t0, c0 = time.perf_counter(), time.process_time()
    import vulkan

    from ..gpu_scene import material_maps
    from ..io import gltf
    from ..renderer import Renderer

    t1 = time.perf_counter()
    clock = _Clock()
    clock.wrap(vulkan, "vkCreateGraphicsPipelines", "pipelines_ms")
    clock.wrap(vulkan, "vkCreateComputePipelines", "pipelines_ms")
    clock.wrap(material_maps.MaterialMaps, "__init__", "maps_ms")
    if hasattr(material_maps.MaterialMaps, "wait_uploaded"):
        clock.wrap(material_maps.MaterialMaps, "wait_uploaded", "upload_wait_ms")
    loaded = gltf.load(path)
    t2 = time.perf_counter()
    with Renderer(width, height, device=device) as r:
        t3 = time.perf_counter()
        color = r.render(loaded.scene, loaded.camera()).color
        t4 = time.perf_counter()
    assert color.shape[:2] == (height, width)
    ms = {k: clock.ms.get(k, 0.0) for k in ("maps_ms", "pipelines_ms", "upload_wait_ms")}
    render_ms = (t4 - t3) * 1e3
    return {
        "import_ms": (t1 - t0) * 1e3,
        "load_ms": (t2 - t1) * 1e3,
        "renderer_ms": (t3 - t2) * 1e3,
        **ms,
        "draw_ms": render_ms - sum(ms.values()),
        "first_frame_ms": (t4 - t1) * 1e3,
        "total_ms": (t4 - t0) * 1e3,
        "cpu_ms": (time.process_time() - c0) * 1e3,
    }


def _spawn(path: Path, size: tuple[int, int], device: str | None, cache: Path) -> dict:
    env = {**os.environ, "MESA_SHADER_CACHE_DIR": str(cache)}
    env.pop("MESA_SHADER_CACHE_DISABLE", None)
    here = Path(__file__).resolve().parents[2]
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(here), env.get("PYTHONPATH")]))
    cmd = [sys.executable, "-m", "vkrender.benchmarks.first_frame", str(path), *map(str, size)]
    if device is not None:
        cmd += ["--device", device]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        raise RuntimeError(f"the first-frame run failed ({done.returncode}):\n{done.stderr}")
    return dict(json.loads(done.stdout.strip().splitlines()[-1]))


def bench_first_frame(
    size: tuple[int, int] = (640, 480),
    runs: int = 2,
    device: str | None = None,
    side: int = MAP_SIDE,
) -> list[dict]:
    """Rows ``cold`` (one run, an empty Mesa shader cache) and ``warm`` (``runs`` runs,
    the cache the cold run filled; medians), each phase in ms; maps of ``side``²."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="vkrender-first-frame-") as tmp:
        path = write_helmet_like(tmp, side)
        cache = Path(tmp) / "mesa-cache"
        cold = _spawn(path, size, device, cache)
        warm = [_spawn(path, size, device, cache) for _ in range(max(1, runs))]
    for variant, samples in (("cold", [cold]), ("warm", warm)):
        row: dict[str, Any] = {"workload": "first-frame-helmet", "variant": variant}
        row.update(width=size[0], height=size[1], maps=5, map_side=side, runs=len(samples))
        for phase in PHASES:
            row[phase] = round(statistics.median(s[phase] for s in samples), 1)
        rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> None:
    """The child process: ``python -m vkrender.benchmarks.first_frame FILE W H
    [--device NAME]``; prints one JSON line of phases."""
    args = list(sys.argv[1:] if argv is None else argv)
    device = None
    if "--device" in args:
        i = args.index("--device")
        device = args[i + 1]
        del args[i : i + 2]
    path, width, height = Path(args[0]), int(args[1]), int(args[2])
    print(json.dumps({k: round(v, 2) for k, v in child_run(path, width, height, device).items()}))


if __name__ == "__main__":
    main()
