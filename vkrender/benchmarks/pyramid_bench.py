"""The depth-pyramid micro-benchmark (``--micro hiz``): vkrender's pyramid of a random D32F
depth image, both methods, against a GPU copy of the same depth (vkCmdCopyImage, D32F to
D32F); with ``--peer moderngl`` also against what a user would otherwise run on the same
CPU: the lecture's one full-screen draw a level in OpenGL on llvmpipe, in a process of its
own (`vkrender.benchmarks.peers.pyramid`), and numpy on the host (the same 2×2 halving,
``host``, and `vkrender.hiz.build`, the exact footprints vkrender builds, ``host-exact``),
half of their frames just before vkrender's and half just after. Each size also times the
default method again after a 4096² texture upload + mips in the same process, since the
pyramid's time once depended on what ran before it."""

from __future__ import annotations

import statistics
from typing import Any

import numpy as np

from ..hiz import build as exact_pyramid
from .peers.pyramid import numpy_pyramid, random_depth, run_gl_pyramid
from .timing import stats, time_frames, wall_ms


def _peer_half(width: int, height: int, frames: int, warmup: int) -> dict[str, list[float]]:
    """One half of the peers' samples: the GL pyramid (its own process; its median stands
    for its frames) and the two numpy builds."""
    gl = run_gl_pyramid([(width, height)], frames, warmup)[0]
    depth = random_depth(width, height)
    return {
        "one-draw-a-level": [gl["ms_median"]] * frames,
        "host": wall_ms(lambda: numpy_pyramid(depth), frames, warmup),
        "host-exact": wall_ms(lambda: exact_pyramid(depth), frames, warmup),
    }


def _upload_texture(device: Any, size: int = 4096) -> None:
    """A ``size``² RGBA8 sRGB texture uploaded with its mips and freed, as a scene load
    does: what ran before the pyramid in the process where it once took 2-3× as long."""
    from ..gpu_scene.textures import GpuTexture, TextureKernels
    from ..scene.texture import Texture

    pixels = np.random.default_rng(2).integers(0, 256, (size, size, 4), dtype=np.uint8)
    with TextureKernels(device) as kernels:
        gpu = GpuTexture(device, Texture(pixels, srgb=True, name="bench texture"), kernels)
        try:
            gpu.upload()
        finally:
            gpu.close()


def _time_variant(dev: Any, src: Any, copy: Any, variant: str, frames: int, warmup: int) -> dict:
    from ..gpu.commands import CommandBuffer
    from ..gpu.graph import FrameGraph, Pass, PassTimer
    from ..gpu.passes import CopyImagePass
    from ..techniques.depth_pyramid import DepthPyramidPass

    method = variant.removesuffix("-after-upload")
    hiz = DepthPyramidPass(dev, src, method) if variant != "copy" else None
    passes: list[Pass] = hiz.passes() if hiz else [CopyImagePass("depth_pyramid", src, copy)]
    timer = PassTimer(dev)
    cb = CommandBuffer(dev)
    try:
        FrameGraph(dev, passes, inputs=[src], timer=timer).record(cb.begin())
        cb.end()
        res = time_frames(cb.run, frames, warmup, timer.read_ms)
        res["dispatches"] = sum(p.name.startswith("hiz_") for p in passes) if hiz else 0
        return res
    finally:
        cb.close()
        timer.close()
        if hiz:
            hiz.close()


# Long on purpose: per size, the peer's first half, vkrender's variants, the peer's second
# half, and the rows with their ratios, in the order they are measured.
def bench_depth_pyramid(
    sizes: list[tuple[int, int]],
    frames: int,
    warmup: int,
    device: str | None,
    peer: str | None = None,
    upload: int | None = 4096,
) -> list[dict]:
    """Rows per size: ``gpu-copy``, each method, ``levels-after-upload`` (after an
    ``upload``² texture; none without ``upload``), and with ``peer`` the peers' rows; the
    vkrender rows carry ``vs_copy_gpu`` (GPU ms) and, with a peer, ``vs_gl`` / ``vs_numpy``
    (wall ms medians)."""
    from ..gpu._vk import vk
    from ..gpu.device import Device
    from ..gpu.graph import Use, run_once
    from ..gpu.memory import Buffer, Image
    from ..gpu.passes import LeavePass, UploadPass
    from ..techniques.depth_pyramid import DEFAULT_METHOD, METHODS

    rows = []
    usage = (
        vk.VK_IMAGE_USAGE_SAMPLED_BIT
        | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
        | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT
        | vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT
    )
    half = max(2, frames // 2)
    with Device(device) as dev:
        for w, h in sizes:
            peer_samples: dict[str, list[float]] = {}
            if peer:
                for key, ms in _peer_half(w, h, half, warmup).items():
                    peer_samples.setdefault(key, []).extend(ms)
            src = Image(dev, w, h, vk.VK_FORMAT_D32_SFLOAT, usage, name="depth")
            copy = Image(dev, w, h, vk.VK_FORMAT_D32_SFLOAT, usage, name="depth_copy")
            depth = random_depth(w, h)
            with Buffer.from_array(dev, depth, vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT) as staging:
                run_once(
                    dev,
                    [UploadPass("upload", staging, src), LeavePass("keep", [Use(src, "sampled")])],
                    inputs=[staging],
                )
            try:
                results: dict[str, dict[str, Any]] = {}
                for variant in ("copy", *METHODS):
                    results[variant] = _time_variant(dev, src, copy, variant, frames, warmup)
                if upload:
                    _upload_texture(dev, upload)
                    after = f"{DEFAULT_METHOD}-after-upload"
                    results[after] = _time_variant(dev, src, copy, after, frames, warmup)
            finally:
                copy.close()
                src.close()
            if peer:
                for key, ms in _peer_half(w, h, half, warmup).items():
                    peer_samples.setdefault(key, []).extend(ms)
            base = {"workload": f"depth-pyramid-{w}x{h}", "width": w, "height": h}
            base |= {"triangles": 0, "lights": 0}
            peer_ms = {k: statistics.median(v) for k, v in peer_samples.items()}
            copy_gpu = results["copy"]["gpu_ms"]["depth_pyramid"]
            for variant, res in results.items():
                gpu = res["gpu_ms"]["depth_pyramid"]
                row = {**base, "variant": "gpu-copy" if variant == "copy" else variant}
                row["vs_copy_gpu"] = round(gpu / max(copy_gpu, 1e-9), 3)
                if peer and variant != "copy":
                    row["vs_gl"] = round(res["ms_median"] / peer_ms["one-draw-a-level"], 3)
                    row["vs_numpy"] = round(res["ms_median"] / peer_ms["host"], 3)
                rows.append({**row, **res})
            for variant, ms in peer_samples.items():
                renderer = "moderngl" if variant == "one-draw-a-level" else "numpy"
                rows.append(
                    {
                        **base,
                        "variant": variant,
                        "renderer": renderer,
                        "frames": len(ms),
                        **stats(ms),
                    }
                )
    return rows
