"""Per-vertex colours (`Mesh.colors`): their RGBA form and range check, and the colours
an OBJ file gives trimesh (``v x y z r g b``)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    import trimesh


def rgba(values: ArrayLike) -> NDArray[np.generic]:
    """Per-vertex colours as an array, RGB rows given alpha 1 (RGBA and anything else
    unchanged, for the caller's shape check)."""
    array = np.asarray(values)
    if array.ndim == 2 and array.shape[1] == 3:
        array = np.concatenate([array, np.ones((array.shape[0], 1), array.dtype)], axis=1)
    return array


def check(
    colors: NDArray[np.float32], vertex_count: int, fail: Callable[[str], ValueError]
) -> None:
    """Per-vertex (V, 4) float32 colours: one row a vertex, linear RGBA in [0, 1]."""
    if colors.shape[0] != vertex_count:
        raise fail(f"colors has {colors.shape[0]} rows but positions has {vertex_count}")
    if colors.size and (colors.min() < 0.0 or colors.max() > 1.0):
        raise fail("colors must lie in [0, 1] (linear RGBA)")


def from_trimesh(geometry: trimesh.Trimesh) -> NDArray[np.float64] | None:
    """The vertex colours a file gave trimesh (``v x y z r g b``), sRGB bytes decoded to
    linear RGBA; None when it gave none (trimesh then reports a uniform default)."""
    from ..color import srgb_to_linear

    visual = geometry.visual
    if getattr(visual, "kind", None) != "vertex":
        return None
    rgba = np.asarray(getattr(visual, "vertex_colors", ()), dtype=np.float64) / 255.0
    if rgba.shape != (len(geometry.vertices), 4):
        return None
    return np.concatenate([srgb_to_linear(rgba[:, :3]), rgba[:, 3:]], axis=1)
