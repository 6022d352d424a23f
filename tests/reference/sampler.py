"""A texture sampler in float64, written from the Vulkan specification (chapter "Image
Operations": Level-of-Detail Operation, Image Level(s) Selection, Wrapping Operation, Texel
Filtering), and the mip box filter. Independent of the shaders: numpy only.

Sampling ``textureLod(s, t, lod)`` of a texture with levels ``levels[k]`` (H_k, W_k, 4)
holding linear values (sRGB texels are decoded per texel *before* filtering):

1. λ' = lod + clamp(mipLodBias, ±maxSamplerLodBias); λ = clamp(λ', minLod, maxLod), with
   minLod = 0 and maxLod = 0.25 for mipmap "none" (level 0 only), else unbounded.
2. λ ≤ 0: magnified, magFilter; else minified, minFilter.
3. d' = clamp(λ, 0, q) (q = levels - 1). mipmapMode nearest: d = ceil(d' + 0.5) - 1;
   linear: d_hi = floor(d'), d_lo = min(d_hi + 1, q), δ = frac(d'),
   τ = (1 - δ) τ[d_hi] + δ τ[d_lo].
4. In a level of W × H texels: u = s W, v = t H. Nearest: (i, j) = floor(u, v). Linear:
   i0 = floor(u - 0.5), i1 = i0 + 1, α = frac(u - 0.5) (texel centres at +0.5), likewise j,
   β; τ = Σ of the four texels weighted (1 - α)(1 - β), α(1 - β), (1 - α)β, αβ.
5. Each integer coordinate is wrapped per axis before the texel is read: repeat i mod n;
   mirrored_repeat (n - 1) - mirror((i mod 2n) - n); clamp_to_edge clamp(i, 0, n - 1);
   clamp_to_border: outside [0, n) reads the border colour; mirror_clamp_to_edge
   clamp(mirror(i), 0, n - 1); with mirror(a) = a for a >= 0, else -(1 + a).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .color import srgb_to_linear

WRAPS = ("repeat", "mirrored_repeat", "clamp_to_edge", "clamp_to_border", "mirror_clamp_to_edge")


@dataclass(frozen=True)
class SamplerState:
    mag: str = "linear"
    min: str = "linear"
    mipmap: str = "linear"
    wrap_u: str = "repeat"
    wrap_v: str = "repeat"
    border: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    lod_bias: float = 0.0


def _mirror(a: NDArray[np.int64]) -> NDArray[np.int64]:
    return np.where(a >= 0, a, -(1 + a))


def wrap(i: NDArray[np.int64], n: int, mode: str) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """The wrapped coordinate and whether it reads the border (clamp_to_border only)."""
    outside = np.zeros(i.shape, dtype=bool)
    if mode == "repeat":
        w = np.mod(i, n)
    elif mode == "mirrored_repeat":
        w = (n - 1) - _mirror(np.mod(i, 2 * n) - n)
    elif mode == "clamp_to_edge":
        w = np.clip(i, 0, n - 1)
    elif mode == "clamp_to_border":
        outside = (i < 0) | (i >= n)
        w = np.clip(i, 0, n - 1)
    elif mode == "mirror_clamp_to_edge":
        w = np.clip(_mirror(i), 0, n - 1)
    else:
        raise ValueError(mode)
    return w, outside


def _fetch(
    level: NDArray[np.float64], i: NDArray[np.int64], j: NDArray[np.int64], s: SamplerState
) -> NDArray[np.float64]:
    h, w = level.shape[:2]
    wi, out_i = wrap(i, w, s.wrap_u)
    wj, out_j = wrap(j, h, s.wrap_v)
    texels = level[wj, wi]
    return np.where((out_i | out_j)[:, None], np.asarray(s.border, dtype=np.float64), texels)


def _filter_level(
    level: NDArray[np.float64], st: NDArray[np.float64], linear: NDArray[np.bool_], s: SamplerState
) -> NDArray[np.float64]:
    h, w = level.shape[:2]
    u, v = st[:, 0] * w, st[:, 1] * h
    nearest = _fetch(level, np.floor(u).astype(np.int64), np.floor(v).astype(np.int64), s)
    i0 = np.floor(u - 0.5).astype(np.int64)
    j0 = np.floor(v - 0.5).astype(np.int64)
    a = ((u - 0.5) - np.floor(u - 0.5))[:, None]
    b = ((v - 0.5) - np.floor(v - 0.5))[:, None]

    bilinear = (
        (1 - a) * (1 - b) * _fetch(level, i0, j0, s)
        + a * (1 - b) * _fetch(level, i0 + 1, j0, s)
        + (1 - a) * b * _fetch(level, i0, j0 + 1, s)
        + a * b * _fetch(level, i0 + 1, j0 + 1, s)
    )
    return np.where(linear[:, None], bilinear, nearest)


def sample(
    levels: list[NDArray[np.float64]],
    st: NDArray[np.float64],
    lod: NDArray[np.float64],
    s: SamplerState,
) -> NDArray[np.float64]:
    """(N, 4): textureLod at each (s, t) with its own lod; ``levels`` hold linear RGBA."""
    st = np.asarray(st, dtype=np.float64)
    lam = np.broadcast_to(np.asarray(lod, dtype=np.float64), (st.shape[0],)) + s.lod_bias
    max_lod = 0.25 if s.mipmap == "none" else np.inf
    lam = np.clip(lam, 0.0, max_lod)
    linear = np.where(lam <= 0.0, s.mag == "linear", s.min == "linear")
    q = len(levels) - 1
    d = np.clip(lam, 0.0, q)
    per_level = [_filter_level(lv, st, linear, s) for lv in levels]
    stack = np.stack(per_level)  # (levels, N, 4)
    n = np.arange(st.shape[0])
    if s.mipmap in ("none", "nearest"):
        level = (np.ceil(d + 0.5) - 1).astype(np.int64)
        return stack[level, n]
    hi = np.floor(d).astype(np.int64)
    lo = np.minimum(hi + 1, q)
    delta = (d - hi)[:, None]
    return (1 - delta) * stack[hi, n] + delta * stack[lo, n]


def mip_footprint(n: int, m: int) -> NDArray[np.float64]:
    """(m, n) weights: destination texel x of an axis of m texels averages source texels
    i of an axis of n over its footprint [x n/m, (x+1) n/m), weighted by overlap."""
    s = n / m
    weights = np.zeros((m, n))
    for x in range(m):
        lo, hi = x * s, (x + 1) * s
        for i in range(int(np.floor(lo)), int(np.ceil(hi))):
            weights[x, i] = (min(hi, i + 1) - max(lo, i)) / s
    return weights


def box_filter(level: NDArray[np.float64]) -> NDArray[np.float64]:
    """The next mip level of ``level`` (H, W, C): each axis to max(1, n // 2), by area
    weights (2×2 means for even sizes)."""
    h, w = level.shape[:2]
    wy = mip_footprint(h, max(1, h // 2))
    wx = mip_footprint(w, max(1, w // 2))
    return np.einsum("yj,xi,jic->yxc", wy, wx, level)


def decode(texels: NDArray, fmt: str) -> NDArray[np.float64]:
    """Device texels (H, W, 4) as the linear values a sampler reads."""
    t = np.asarray(texels)
    if fmt in ("rgba8", "rgba8_srgb"):
        v = t.astype(np.float64) / 255.0
    elif fmt == "rgba16":
        v = t.astype(np.float64) / 65535.0
    else:
        v = t.astype(np.float64)
    if fmt == "rgba8_srgb":
        v = np.concatenate([srgb_to_linear(v[..., :3]), v[..., 3:]], axis=-1)
    return v
