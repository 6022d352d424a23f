"""The depth pyramid as a user would otherwise build it on the same CPU: the lecture's one
full-screen draw a level in OpenGL (moderngl on llvmpipe), and numpy on the host.

Both halve with the floor and reduce 2×2 texels (a level of an odd size drops the last
row or column of the one above: the lecture's pyramid, not vkrender's exact footprints,
`vkrender.hiz`); they serve as the yardsticks of the pyramid's speed, not of its values.

`run_gl_pyramid` (the parent side, no moderngl needed) starts ``python -m
vkrender.benchmarks.peers.pyramid`` in a process of its own, as the frame peer runs
(`vkrender.benchmarks.peers.process`); the child builds each size's pyramid of a random
R32F depth image (seed 1, as ``bench --micro hiz``) in an RG32F mip chain: a draw copying
the depth into level 0, then one draw a level reading the level above with ``texelFetch``,
then ``glFinish``. It checks its 1×1 level against `numpy_pyramid`'s and writes its rows.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..timing import stats, wall_ms
from .child import run_child

RESULT = "pyramid.json"
_PACKAGE_ROOT = Path(__file__).resolve().parents[3]  # the folder that holds vkrender/

FULLSCREEN = """#version 450 core
void main() {
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""
COPY_FRAGMENT = """#version 450 core
layout(binding = 0) uniform sampler2D src;
layout(location = 0) out vec2 out_depth;
void main() {
    float d = texelFetch(src, ivec2(gl_FragCoord.xy), 0).x;
    out_depth = vec2(d, d);
}
"""
REDUCE_FRAGMENT = """#version 450 core
layout(binding = 0) uniform sampler2D above;  // base and max level = the level above
layout(location = 0) out vec2 out_depth;      // (min, max)
void main() {
    ivec2 c = 2 * ivec2(gl_FragCoord.xy);
    ivec2 last = textureSize(above, 0) - 1;  // a 1-wide axis reads its one texel twice
    vec2 a = texelFetch(above, c, 0).xy;
    vec2 b = texelFetch(above, min(c + ivec2(1, 0), last), 0).xy;
    vec2 d = texelFetch(above, min(c + ivec2(0, 1), last), 0).xy;
    vec2 e = texelFetch(above, min(c + ivec2(1, 1), last), 0).xy;
    out_depth = vec2(min(min(a.x, b.x), min(d.x, e.x)), max(max(a.y, b.y), max(d.y, e.y)));
}
"""
GL_COLOR_ATTACHMENT0 = 0x8CE0
GL_TEXTURE_BASE_LEVEL, GL_TEXTURE_MAX_LEVEL = 0x813C, 0x813D


class GLPyramidError(RuntimeError):
    """The pyramid peer's process failed; the message ends with what it printed on stderr."""


def random_depth(width: int, height: int) -> np.ndarray:
    """The benchmark's depth image: uniform in [0, 1), seed 1, (height, width) float32."""
    return np.random.default_rng(1).uniform(0.0, 1.0, (height, width)).astype(np.float32)


def level_sizes(width: int, height: int) -> list[tuple[int, int]]:
    """(w, h) of every level, halving with the floor down to 1×1."""
    sizes = [(width, height)]
    while sizes[-1] != (1, 1):
        w, h = sizes[-1]
        sizes.append((max(1, w // 2), max(1, h // 2)))
    return sizes


def numpy_pyramid(depth: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(min, max) of every level of ``depth`` (h, w), the lecture's way: 2×2 texels of the
    level above, halving with the floor (a 1-wide axis is kept)."""
    lo = hi = np.asarray(depth, dtype=np.float32)
    levels = [(lo, hi)]
    while lo.shape != (1, 1):
        h, w = lo.shape
        h2, w2 = max(1, h // 2), max(1, w // 2)
        if h > 1:
            lo = np.minimum(lo[0 : 2 * h2 : 2], lo[1 : 2 * h2 : 2])
            hi = np.maximum(hi[0 : 2 * h2 : 2], hi[1 : 2 * h2 : 2])
        if w > 1:
            lo = np.minimum(lo[:, 0 : 2 * w2 : 2], lo[:, 1 : 2 * w2 : 2])
            hi = np.maximum(hi[:, 0 : 2 * w2 : 2], hi[:, 1 : 2 * w2 : 2])
        levels.append((lo, hi))
    return levels


def run_gl_pyramid(
    sizes: list[tuple[int, int]], frames: int, warmup: int, timeout_s: float = 600.0
) -> list[dict[str, Any]]:
    """The OpenGL pyramid's rows at ``sizes``, ``warmup`` untimed and ``frames`` timed builds
    each, measured in a new process. Raises GLPyramidError with the child's error output."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(_PACKAGE_ROOT), env.get("PYTHONPATH")) if p)
    with tempfile.TemporaryDirectory(prefix="vkrender-pyramid-peer-") as out:
        cmd = [sys.executable, "-m", "vkrender.benchmarks.peers.pyramid", "--out", out]
        cmd += ["--frames", str(frames), "--warmup", str(warmup), "--sizes"]
        cmd += [f"{w}x{h}" for w, h in sizes]
        run_child(cmd, env, timeout_s, "the OpenGL pyramid process", GLPyramidError)
        rows: list[dict[str, Any]] = json.loads((Path(out) / RESULT).read_text())
    return rows


def _gl_function(name: str, *argtypes: Any) -> Any:
    """A GL 4.5 entry point of the current EGL context (libEGL's eglGetProcAddress)."""
    from .moderngl_peer import LIBEGL

    egl = ctypes.CDLL(LIBEGL)
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    address = egl.eglGetProcAddress(name.encode())
    if not address:
        raise RuntimeError(f"the OpenGL driver has no {name}")
    return ctypes.CFUNCTYPE(None, *argtypes)(address)


def _time_size(ctx: Any, width: int, height: int, frames: int, warmup: int) -> dict[str, Any]:
    """One size's pyramid, built ``warmup`` + ``frames`` times, and its check against numpy."""
    import moderngl

    uint, enum, i32 = ctypes.c_uint, ctypes.c_uint, ctypes.c_int
    attach = _gl_function("glNamedFramebufferTexture", uint, enum, uint, i32)
    parameter = _gl_function("glTextureParameteri", uint, enum, i32)
    copy = ctx.program(vertex_shader=FULLSCREEN, fragment_shader=COPY_FRAGMENT)
    reduce = ctx.program(vertex_shader=FULLSCREEN, fragment_shader=REDUCE_FRAGMENT)
    copy_draw, reduce_draw = ctx.vertex_array(copy, []), ctx.vertex_array(reduce, [])
    depth = random_depth(width, height)
    src = ctx.texture((width, height), 1, depth.tobytes(), dtype="f4")
    pyramid = ctx.texture((width, height), 2, dtype="f4")
    pyramid.build_mipmaps()  # allocates the chain
    sizes = level_sizes(width, height)
    fbos = [ctx.framebuffer(color_attachments=[pyramid]) for _ in sizes]
    for level, fbo in enumerate(fbos):
        attach(fbo.glo, GL_COLOR_ATTACHMENT0, pyramid.glo, level)

    def build() -> None:
        parameter(pyramid.glo, GL_TEXTURE_BASE_LEVEL, 0)
        parameter(pyramid.glo, GL_TEXTURE_MAX_LEVEL, len(sizes) - 1)
        fbos[0].use()
        ctx.viewport = (0, 0, width, height)
        src.use(0)
        copy_draw.render(moderngl.TRIANGLES, vertices=3)
        pyramid.use(0)
        for level in range(1, len(sizes)):
            parameter(pyramid.glo, GL_TEXTURE_BASE_LEVEL, level - 1)
            parameter(pyramid.glo, GL_TEXTURE_MAX_LEVEL, level - 1)
            fbos[level].use()
            ctx.viewport = (0, 0, *sizes[level])
            reduce_draw.render(moderngl.TRIANGLES, vertices=3)
        ctx.finish()

    wall = wall_ms(build, frames, warmup)
    parameter(pyramid.glo, GL_TEXTURE_BASE_LEVEL, 0)
    parameter(pyramid.glo, GL_TEXTURE_MAX_LEVEL, len(sizes) - 1)
    top = np.frombuffer(pyramid.read(level=len(sizes) - 1), dtype=np.float32)
    lo, hi = numpy_pyramid(depth)[-1]
    for obj in (*fbos, pyramid, src, copy_draw, reduce_draw, copy, reduce):
        obj.release()
    return {
        **stats(wall),
        "frames": frames,
        "draws": len(sizes),
        "top_matches_numpy": bool(top[0] == lo[0, 0] and top[1] == hi[0, 0]),
    }


def main(argv: list[str] | None = None) -> int:
    """The child: time the OpenGL pyramid at each size and write the rows (module docstring)."""
    from .moderngl_peer import create_context
    from .process import _size

    p = argparse.ArgumentParser(prog="python -m vkrender.benchmarks.peers.pyramid")
    p.add_argument("--sizes", type=_size, nargs="+", required=True, help="WxH ...")
    p.add_argument("--frames", type=int, required=True)
    p.add_argument("--warmup", type=int, default=1)
    p.add_argument("--out", type=Path, required=True, help=f"folder for {RESULT}")
    args = p.parse_args(argv)
    try:
        ctx = create_context()
    except RuntimeError as exc:
        print(f"vkrender pyramid peer: {exc}", file=sys.stderr)
        return 2
    rows = []
    for width, height in args.sizes:
        rows.append(
            {
                "width": width,
                "height": height,
                "renderer": "moderngl",
                "variant": "one-draw-a-level",
                "device": str(ctx.info.get("GL_RENDERER", "?")),
                "driver": f"OpenGL {ctx.info.get('GL_VERSION', '?')}",
                "vulkan_imported": "vulkan" in sys.modules,
                **_time_size(ctx, width, height, args.frames, args.warmup),
            }
        )
    ctx.release()
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / RESULT).write_text(json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
