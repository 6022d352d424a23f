"""A rendered frame as numpy arrays, and writing it to PNG or JPEG (the display image) or
to OpenEXR or NumPy ``.npy`` (the linear radiance, `vkrender.linear_files`).

Files are written to a temporary file beside the target and renamed over it once complete,
so a failed write (a full disk, a permission error) leaves no truncated image behind.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import numpy as np
from PIL import Image as PILImage
from PIL import ImageDraw, ImageFont

from .color import encode_srgb8
from .hiz import DepthPyramid

IMAGE_TYPES = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG"}
"""File extensions `save_image` writes, and their Pillow format (JPEG has no alpha)."""
LINEAR_TYPES = {".exr": "EXR", ".npy": "NPY"}
"""File extensions that hold the frame's linear radiance (`vkrender.linear_files`)."""
OUTPUT_TYPES = {**IMAGE_TYPES, **LINEAR_TYPES}
"""Every extension `Frame.save` writes."""


@dataclass
class Frame:
    """What one render produced.

    ``color``: H×W×C display image in the output format's numpy type (uint8 sRGB for the
    default ``rgba8``); ``linear``: H×W×4 float32 linear radiance before clamping;
    ``depth``: H×W float32 depth in [0,1] (Vulkan convention, 1 = far plane / background);
    ``gbuffer`` (deferred, full readback): its targets decoded
    (`vkrender.gbuffer_views.decode_gbuffer`: albedo, normal, instance, light_count, depth,
    and roughness, metallic, emissive, occlusion where the scene's maps give the G-buffer
    those targets); ``gpu_ms``: GPU time per pass from timestamp queries;
    ``depth_pyramid``: the levels of the hierarchical depth buffer
    (`vkrender.hiz.DepthPyramid`) when rendered with one; ``culling``: instances drawn and
    culled by occlusion culling, when on; ``samples`` (path tracing): samples a pixel in
    ``linear``, the running mean, and ``variance`` (H×W×3) that mean's variance per channel.
    """

    color: np.ndarray
    linear: np.ndarray | None = None
    depth: np.ndarray | None = None
    gbuffer: dict[str, np.ndarray] = field(default_factory=dict)
    gpu_ms: dict[str, float] = field(default_factory=dict)
    depth_pyramid: DepthPyramid | None = None
    culling: dict[str, int] = field(default_factory=dict)
    samples: int = 0
    variance: np.ndarray | None = None

    @property
    def width(self) -> int:
        return int(self.color.shape[1])

    @property
    def height(self) -> int:
        return int(self.color.shape[0])

    def save_png(self, path: str | Path) -> Path:
        """Write ``color`` as an 8-bit RGBA PNG (creating parent folders)."""
        return save_png(self.color, path)

    def save(self, path: str | Path, output_format: str = "rgba8", exr_type: str = "half") -> Path:
        """Write the frame by the path's extension: ``.png`` / ``.jpg`` the display image
        ``color`` (rendered in ``output_format``) sRGB-encoded (see `display_rgba8`);
        ``.exr`` (``exr_type`` ``half`` or ``float``) and ``.npy`` (float32) the linear
        radiance ``linear``, RGBA as rendered, before clamping and encoding."""
        if output_type(path) in LINEAR_TYPES.values():
            from . import linear_files

            if self.linear is None:
                raise ValueError(f"output file {str(path)!r}: this frame has no linear image")
            return linear_files.save(self.linear, path, exr_type)
        return save_image(display_rgba8(self.color, output_format), path)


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


def display_rgba8(image: np.ndarray, output_format: str) -> np.ndarray:
    """The display image of a render in ``output_format`` as 8-bit sRGB RGBA: rgb565 texels
    unpacked (R in bits 15-11, G 10-5, B 4-0, each scaled to 0..255 rounded), float formats
    (which hold the clamped linear radiance) encoded with the exact sRGB curve."""
    img = np.asarray(image)
    if output_format == "rgb565":
        texel = (img[:, :, 0] if img.ndim == 3 else img).astype(np.uint32)
        channels = [(texel >> 11) & 31, (texel >> 5) & 63, texel & 31]
        rgb = [(c * 255 + m // 2) // m for c, m in zip(channels, (31, 63, 31), strict=True)]
        return np.dstack([*(c.astype(np.uint8) for c in rgb), np.full(texel.shape, 255, np.uint8)])
    if img.dtype.kind == "f":
        alpha = np.full(img.shape[:2], 255, np.uint8)
        return np.dstack([encode_srgb8(np.nan_to_num(img[:, :, :3].astype(np.float64))), alpha])
    return to_rgba8(img)


def image_type(path: str | Path) -> str:
    """The Pillow format `save_image` writes ``path`` as, or a ValueError naming the path:
    a folder, or an extension other than IMAGE_TYPES'."""
    return output_type(path, IMAGE_TYPES)


def output_type(path: str | Path, types: dict[str, str] = OUTPUT_TYPES) -> str:
    """The kind of file ``path`` names among ``types`` (default: every one `Frame.save`
    writes), or a ValueError naming the path: a folder, or another extension."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(
            f"output path {str(path)!r} is a folder; name a file such as "
            f"{str(path / 'render.png')!r}"
        )
    kind = types.get(path.suffix.lower())
    if kind is None:
        raise ValueError(
            f"output file {str(path)!r}: unsupported extension {path.suffix or '(none)'!r}; "
            f"use one of {', '.join(types)}"
        )
    return kind


def save_image(rgba8: np.ndarray, path: str | Path) -> Path:
    """Write an 8-bit RGBA image as PNG, or JPEG without alpha (quality 95), by extension."""
    from PIL import Image as PILImage

    kind = image_type(path)
    image = PILImage.fromarray(to_rgba8(rgba8), "RGBA")
    if kind == "JPEG":
        image = image.convert("RGB")
        return write_atomic(path, lambda f: image.save(f, format=kind, quality=95))
    return write_atomic(path, lambda f: image.save(f, format=kind))


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write ``image`` (any output layout, see `to_rgba8`) as an 8-bit RGBA PNG."""
    from PIL import Image as PILImage

    rgba = PILImage.fromarray(to_rgba8(image), "RGBA")
    return write_atomic(path, lambda f: rgba.save(f, format="PNG"))


def write_atomic(path: str | Path, write: Callable[[IO[bytes]], object]) -> Path:
    """Create ``path``'s folders, ``write`` a temporary file beside it, flush it to disk and
    rename it over ``path``; on any error the temporary file is removed and ``path`` is
    left as it was."""

    def fill(fd: int, tmp: str) -> None:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())

    return _replace_atomically(Path(path), fill)


def write_atomic_named(path: str | Path, write: Callable[[str], object]) -> Path:
    """`write_atomic` for writers that take a file name rather than a file object (the
    OpenEXR library's): ``write(name)`` fills the temporary file, which is then flushed to
    disk and renamed over ``path``."""

    def fill(fd: int, tmp: str) -> None:
        os.close(fd)
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())

    return _replace_atomically(Path(path), fill)


def _replace_atomically(path: Path, fill: Callable[[int, str], None]) -> Path:
    """Make a temporary file beside ``path`` (its folders created), ``fill(fd, name)`` it
    and rename it over ``path``; on any error remove it and name ``path`` in the OSError."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(path)) from exc
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would outlive the rename
        fill(fd, tmp)
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror, str(path)) from exc
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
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


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
