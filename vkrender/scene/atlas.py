"""A texture atlas (SPEC §5): several images in one texture, so many materials share one
binding (one group of draws, `vkrender.gpu_scene.material_maps`) instead of switching.

Packing is shelf packing (next-fit, decreasing height: Coffman et al. 1980, the "shelf"
family surveyed in Jylänki, "A Thousand Ways to Pack the Bin", 2010): images sorted by
height fill rows left to right, a new row (shelf) starting where one is full.

Filtering must not bleed between neighbours. Each image gets a gutter of ``padding``
texels on every side, filled by repeating its edge texels (what ``clamp_to_edge`` reads
beyond an image of its own). Mip level k averages 2^k × 2^k texels, so every slot's origin
and size are rounded up to multiples of 2^(L-1) for L levels: each image's texels then map
to whole texels of every level, as in a texture of its own (for sizes divisible by 2^(L-1)).
The chain is limited to L = 1 + floor(log2(padding)) levels, so that at the coarsest level
the gutter is still one texel wide: bilinear filtering there reads the image's own edge.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .geometry import Mesh
from .texture import Texture

UVRect = tuple[float, float, float, float]


def _rgba(image: np.ndarray) -> np.ndarray:
    """(H, W[, C]) as (H, W, 4) by vkrender's channel rule (grey, grey+alpha, RGB, RGBA)."""
    a = np.asarray(image)
    if a.ndim == 2:
        a = a[:, :, None]
    one = np.iinfo(a.dtype).max if a.dtype.kind == "u" else 1.0
    alpha = np.full(a.shape[:2] + (1,), one, a.dtype)
    c = a.shape[2]
    if c == 1:
        return np.concatenate([a, a, a, alpha], axis=2)
    if c == 2:
        return np.concatenate([a[..., :1]] * 3 + [a[..., 1:]], axis=2)
    if c == 3:
        return np.concatenate([a, alpha], axis=2)
    return a


@dataclass(frozen=True, eq=False)
class Atlas:
    """The packed texture, and per image its texel rectangle (x, y, w, h) in the atlas
    array (rows top first) and its UV rectangle (u0, v0, u1, v1) in the mesh convention
    (OpenGL: v up), which `remap` maps a mesh's [0, 1]² coordinates into."""

    texture: Texture
    texel_rects: tuple[tuple[int, int, int, int], ...]
    uv_rects: tuple[UVRect, ...]
    padding: int

    @classmethod
    def pack(
        cls,
        images: Sequence[np.ndarray],
        padding: int = 8,
        srgb: bool = True,
        format: str = "",
        name: str = "atlas",
    ) -> Atlas:
        """Pack ``images`` ((H, W[, C]) arrays of one dtype) with ``padding`` texels of
        gutter; ``srgb``/``format`` as `Texture.from_array`. The atlas is as wide as the
        next power of two that fits the images' total area (at least the widest)."""
        if not images:
            raise ValueError("atlas: no images to pack")
        if int(padding) != padding or padding < 0:
            raise ValueError(f"atlas: padding must be an integer >= 0, got {padding!r}")
        padding = int(padding)
        rgba = [_rgba(im) for im in images]
        dtypes = {im.dtype for im in rgba}
        if len(dtypes) != 1:
            raise ValueError(f"atlas: images must share one dtype, got {sorted(map(str, dtypes))}")
        levels = 1 + int(math.floor(math.log2(padding))) if padding >= 1 else 1
        align = 1 << (levels - 1)

        def up(n: int) -> int:
            return -(-n // align) * align

        slots = [(up(im.shape[1] + 2 * padding), up(im.shape[0] + 2 * padding)) for im in rgba]
        area = sum(w * h for w, h in slots)
        width = max(max(w for w, _ in slots), 1 << math.ceil(math.log2(math.sqrt(area))))
        order = sorted(range(len(rgba)), key=lambda i: -slots[i][1])
        origins: dict[int, tuple[int, int]] = {}
        x = y = shelf = 0
        for i in order:
            w, h = slots[i]
            if x + w > width:
                x, y, shelf = 0, y + shelf, 0
            origins[i] = (x, y)
            x += w
            shelf = max(shelf, h)
        height = up(y + shelf)
        atlas = np.zeros((height, width, 4), rgba[0].dtype)
        texel_rects, uv_rects = [], []
        for i, im in enumerate(rgba):
            (ox, oy), (w, h) = origins[i], slots[i]
            ih, iw = im.shape[:2]
            pad = ((padding, h - ih - padding), (padding, w - iw - padding), (0, 0))
            atlas[oy : oy + h, ox : ox + w] = np.pad(im, pad, mode="edge")
            x0, y0 = ox + padding, oy + padding
            texel_rects.append((x0, y0, iw, ih))
            # Mesh convention: v = 1 is the atlas's top row.
            uv_rects.append(
                (x0 / width, 1.0 - (y0 + ih) / height, (x0 + iw) / width, 1.0 - y0 / height)
            )
        texture = Texture(atlas, format, srgb, True, max_levels=levels, name=name)
        return cls(texture, tuple(texel_rects), tuple(uv_rects), padding)

    def remap(self, mesh: Mesh, index: int) -> Mesh:
        """``mesh`` with its UVs in [0, 1]² mapped into image ``index``'s rectangle (UVs
        outside [0, 1] would read the gutter and the neighbours: an atlas does not repeat)."""
        u0, v0, u1, v1 = self.uv_rects[index]
        uv = mesh.uvs.astype(np.float64)
        uvs = np.stack([u0 + uv[:, 0] * (u1 - u0), v0 + uv[:, 1] * (v1 - v0)], axis=1).astype(
            np.float32
        )
        return Mesh(mesh.positions, mesh.normals, uvs, mesh.indices, f"{mesh.name} (atlas {index})")
