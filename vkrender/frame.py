"""A rendered frame as numpy arrays, and writing it to PNG."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image as PILImage
from PIL import ImageDraw, ImageFont

from .hiz import DepthPyramid


@dataclass
class Frame:
    """What one render produced.

    ``color``: H×W×C display image in the output format's numpy type (uint8 sRGB for the
    default ``rgba8``); ``linear``: H×W×4 float32 linear radiance before clamping;
    ``depth``: H×W float32 depth in [0,1] (Vulkan convention, 1 = far plane / background);
    ``gpu_ms``: GPU time per pass from timestamp queries; ``depth_pyramid``: the levels of
    the hierarchical depth buffer (`vkrender.hiz.DepthPyramid`) when rendered with one;
    ``culling``: instances drawn and culled by occlusion culling, when on.
    """

    color: np.ndarray
    linear: np.ndarray | None = None
    depth: np.ndarray | None = None
    gbuffer: dict[str, np.ndarray] = field(default_factory=dict)
    gpu_ms: dict[str, float] = field(default_factory=dict)
    depth_pyramid: DepthPyramid | None = None
    culling: dict[str, int] = field(default_factory=dict)

    @property
    def width(self) -> int:
        return int(self.color.shape[1])

    @property
    def height(self) -> int:
        return int(self.color.shape[0])

    def save_png(self, path: str | Path) -> Path:
        """Write ``color`` as an 8-bit RGBA PNG (creating parent folders)."""
        return save_png(self.color, path)


def to_rgba8(image: np.ndarray) -> np.ndarray:
    """An image of any supported output layout as 8-bit RGBA, for PNG and viewing."""
    img = np.asarray(image)
    if img.ndim == 2:
        img = img[:, :, None]
    if img.dtype == np.uint8 and img.shape[2] == 4:
        return img
    if img.dtype == np.uint8:
        channels = [img[:, :, min(i, img.shape[2] - 1)] for i in range(3)]
        return np.dstack(channels + [np.full(img.shape[:2], 255, np.uint8)])
    if img.dtype == np.uint16 and img.shape[2] == 4:
        return ((img.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)
    if img.dtype.kind == "f":
        rgb = np.clip(np.nan_to_num(img[:, :, :3].astype(np.float64)), 0, 1)
        out = np.dstack([rgb[:, :, min(i, rgb.shape[2] - 1)] for i in range(3)])
        return np.dstack(
            [np.floor(out * 255 + 0.5).astype(np.uint8), np.full(img.shape[:2], 255, np.uint8)]
        )
    raise ValueError(f"cannot convert an image of dtype {img.dtype} and shape {img.shape} to RGBA8")


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write ``image`` (any output layout, see `to_rgba8`) as an 8-bit RGBA PNG."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    PILImage.fromarray(to_rgba8(image), "RGBA").save(path)
    return path


def label_font(size: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    """Pillow's default font at ``size`` pixels (its fixed bitmap font before Pillow 10.1)."""
    try:
        return ImageFont.load_default(size=size)
    except TypeError:
        return ImageFont.load_default()


# Where each face (FACES order: +X, −X, +Y, −Y, +Z, −Z) sits in the cross, (row, column):
# −X +Z +X −Z across the middle, +Y above and −Y below +Z, so every seam joins the edges
# that meet on the cube (in the face convention of vkrender.scene.cubemap).
CROSS_CELLS = ((1, 2), (1, 0), (0, 1), (2, 1), (1, 1), (1, 3))


def cube_cross(faces: np.ndarray, labels: bool = True) -> np.ndarray:
    """(3S, 4S, 4) RGBA8: the six (6, S, S, …) faces of a cube map unfolded into a cross,
    each labelled with its name unless ``labels`` is False; the rest transparent."""
    from .scene.cubemap import FACES

    faces = np.asarray(faces)
    if faces.ndim < 3 or faces.shape[0] != 6 or faces.shape[1] != faces.shape[2]:
        raise ValueError(f"cube_cross needs (6, S, S[, C]) faces, got shape {faces.shape}")
    size = faces.shape[1]
    sheet = np.zeros((3 * size, 4 * size, 4), np.uint8)
    for face, (row, col) in zip(faces, CROSS_CELLS, strict=True):
        sheet[row * size : (row + 1) * size, col * size : (col + 1) * size] = to_rgba8(face)
    if not labels:
        return sheet
    img = PILImage.fromarray(sheet, "RGBA")
    draw = ImageDraw.Draw(img)
    font = label_font(max(10, size // 10))
    for name, (row, col) in zip(FACES, CROSS_CELLS, strict=True):
        draw.text((col * size + 4, row * size + 2), name, fill=(255, 255, 255, 255), font=font)
    return np.asarray(img)
