"""The depth pyramid as a user would otherwise build it on the same CPU, in a process of its
own: ``python -m vkrender.benchmarks.peers.moderngl_pyramid --size 1920x1080``.

- ``gl``: the lecture's method in OpenGL on llvmpipe (moderngl, EGL): an RG32F texture with
  a mip chain, level 0 by a full-screen pass copying the depth texture into (d, d), then one
  full-screen pass per level reading the level above with texelFetch (2×2 taps: it drops
  the odd rows and columns, so it is not the exact pyramid), ``glFinish`` at the end.
- ``numpy``: the same 2×2 floor halving on the host (level 0 is the depth array itself).
- ``numpy_exact``: `vkrender.hiz.build`, the exact footprints vkrender's GPU pyramid has.

It prints one JSON line: each one's wall-clock samples in ms, and the depth of the same
random values as `vkrender.benchmarks.pyramid_bench` uses. The process never loads Vulkan.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import time
from collections.abc import Callable

import numpy as np

from ...hiz import build as exact_pyramid
from .moderngl_peer import create_context

VERTEX = (
    "#version 450\nvoid main() { vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);"
    " gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0); }"
)
REDUCE = """#version 450
layout(binding = 0) uniform sampler2D last;
layout(location = 0) out vec2 minmax;
void main() {
    ivec2 c = 2 * ivec2(gl_FragCoord.xy);
    vec2 a = texelFetch(last, c, 0).xy, b = texelFetch(last, c + ivec2(1, 0), 0).xy;
    vec2 d = texelFetch(last, c + ivec2(0, 1), 0).xy, e = texelFetch(last, c + ivec2(1, 1), 0).xy;
    minmax = vec2(min(min(a.x, b.x), min(d.x, e.x)), max(max(a.y, b.y), max(d.y, e.y)));
}"""
COPY = """#version 450
layout(binding = 0) uniform sampler2D depth;
layout(location = 0) out vec2 minmax;
void main() { float d = texelFetch(depth, ivec2(gl_FragCoord.xy), 0).x; minmax = vec2(d); }"""
GL_TEXTURE_BASE_LEVEL, GL_TEXTURE_MAX_LEVEL, GL_COLOR_ATTACHMENT0 = 0x813C, 0x813D, 0x8CE0


def bench_depth(width: int, height: int) -> np.ndarray:
    """The benchmark's depth image: uniform random values, seed 1."""
    return np.random.default_rng(1).uniform(0.0, 1.0, (height, width)).astype(np.float32)


def _halve(a: np.ndarray, op: np.ufunc) -> np.ndarray:
    """One 2×2 floor-halving step of ``a`` (an axis 1 long is kept)."""
    h, w = a.shape
    if h > 1:
        a = op(a[0 : h // 2 * 2 : 2], a[1 : h // 2 * 2 : 2])
    if w > 1:
        a = op(a[:, 0 : w // 2 * 2 : 2], a[:, 1 : w // 2 * 2 : 2])
    return a


def numpy_pyramid(depth: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(min, max) per level by 2×2 floor halving, as the GL passes do."""
    lo = hi = depth
    levels = [(lo, hi)]
    while lo.shape != (1, 1):
        lo, hi = _halve(lo, np.minimum), _halve(hi, np.maximum)
        levels.append((lo, hi))
    return levels


def samples(step: Callable[[], object], frames: int, warmup: int) -> list[float]:
    for _ in range(warmup):
        step()
    out = []
    for _ in range(frames):
        t0 = time.perf_counter()
        step()
        out.append(round((time.perf_counter() - t0) * 1e3, 3))
    return out


# Long on purpose: the GL objects, the build and its timing read best as one sequence.
def gl_samples(depth: np.ndarray, frames: int, warmup: int) -> list[float]:
    """Wall ms of the GL pyramid (copy pass + one pass a level + glFinish) per frame."""
    import moderngl

    ctx = create_context()
    gl = ctypes.CDLL("libOpenGL.so.0")
    h, w = depth.shape
    reduce = ctx.vertex_array(ctx.program(vertex_shader=VERTEX, fragment_shader=REDUCE), [])
    copy = ctx.vertex_array(ctx.program(vertex_shader=VERTEX, fragment_shader=COPY), [])
    src = ctx.texture((w, h), 1, depth, dtype="f4")
    src.filter = (moderngl.NEAREST, moderngl.NEAREST)
    pyramid = ctx.texture((w, h), 2, dtype="f4")
    pyramid.build_mipmaps()  # allocates the chain
    pyramid.filter = (moderngl.NEAREST_MIPMAP_NEAREST, moderngl.NEAREST)
    sizes = [(w, h)]
    while sizes[-1] != (1, 1):
        sw, sh = sizes[-1]
        sizes.append((max(1, sw // 2), max(1, sh // 2)))
    fbos = [ctx.framebuffer(color_attachments=[pyramid]) for _ in sizes]
    for level, fbo in enumerate(fbos):  # moderngl attaches mip 0 only
        gl.glNamedFramebufferTexture(fbo.glo, GL_COLOR_ATTACHMENT0, pyramid.glo, level)

    def build() -> None:
        fbos[0].use()
        ctx.viewport = (0, 0, w, h)
        src.use(0)
        copy.render(moderngl.TRIANGLES, vertices=3)
        pyramid.use(0)
        for level in range(1, len(sizes)):
            gl.glTextureParameteri(pyramid.glo, GL_TEXTURE_BASE_LEVEL, level - 1)
            gl.glTextureParameteri(pyramid.glo, GL_TEXTURE_MAX_LEVEL, level - 1)
            fbos[level].use()
            ctx.viewport = (0, 0, *sizes[level])
            reduce.render(moderngl.TRIANGLES, vertices=3)
        gl.glTextureParameteri(pyramid.glo, GL_TEXTURE_BASE_LEVEL, 0)
        gl.glTextureParameteri(pyramid.glo, GL_TEXTURE_MAX_LEVEL, len(sizes) - 1)
        ctx.finish()

    try:
        return samples(build, frames, warmup)
    finally:
        for fbo in fbos:
            fbo.release()
        src.release()
        pyramid.release()
        ctx.release()


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m vkrender.benchmarks.peers.moderngl_pyramid")
    p.add_argument("--size", required=True, help="WxH of the depth image")
    p.add_argument("--frames", type=int, default=10)
    p.add_argument("--warmup", type=int, default=1)
    args = p.parse_args(argv)
    try:
        w, h = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        p.error(f"--size must look like 1920x1080, got {args.size!r}")
    depth = bench_depth(w, h)
    print(
        json.dumps(
            {
                "gl": gl_samples(depth, args.frames, args.warmup),
                "numpy": samples(lambda: numpy_pyramid(depth), args.frames, args.warmup),
                "numpy_exact": samples(lambda: exact_pyramid(depth), args.frames, args.warmup),
            }
        )
    )


if __name__ == "__main__":
    main()
