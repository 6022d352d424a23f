"""Environment images from files: equirectangular radiance as ``.npy`` (a float array,
H × W × 3 or 4), ``.exr`` (OpenEXR: its RGB or RGBA channels, half or float, as vkrender
itself writes them) or ``.hdr`` (Radiance RGBE, flat or run-length encoded scanlines),
row 0 at the top. Every problem raises `SceneFileError` naming the file. The file is read
as `vkrender.io.resources` reads untrusted files (regular files only, never blocking on a
FIFO), and the size its header declares is checked before pixels are allocated: at most
`MAX_ENVIRONMENT_SIDE` a side (an RLE .hdr of a few MB may declare 10^10 pixels)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..errors import SceneFileError
from ..scene.texture import MAX_TEXTURE_SIDE
from .resources import MAX_FILE_BYTES, read_npy, read_regular

ENVIRONMENT_SUFFIXES = (".npy", ".exr", ".hdr")
MAX_ENVIRONMENT_SIDE = MAX_TEXTURE_SIDE  # pixels along a side (lavapipe's image limit)


def read_environment_image(path: str | Path) -> np.ndarray:
    """The H × W × 3 float32 linear radiance of an environment file (see the module)."""
    file = Path(path)
    suffix = file.suffix.lower()
    if suffix not in ENVIRONMENT_SUFFIXES:
        raise SceneFileError(
            file, f"an environment image is {', '.join(ENVIRONMENT_SUFFIXES)}, not {suffix!r}"
        )
    if not file.is_file():
        raise SceneFileError(file, "file not found" if not file.exists() else "not a file")
    try:
        if suffix == ".npy":
            image = read_npy(file, file, "the file", file.name)
        elif suffix == ".exr":
            image = _read_exr(file)
        else:
            image = _read_hdr(read_regular(file, file, "the file", file.name, MAX_FILE_BYTES))
    except SceneFileError:
        raise
    except (OSError, ValueError, KeyError, RuntimeError) as exc:
        raise SceneFileError(file, f"not a readable environment image ({exc})") from None
    if image.ndim != 3 or image.shape[2] not in (3, 4) or image.dtype.kind != "f":
        raise SceneFileError(
            file, f"an environment image is a float H × W × 3 or 4 array, got {image.shape}"
        )
    rgb = np.ascontiguousarray(image[..., :3], dtype=np.float32)
    if not np.all(np.isfinite(rgb)) or rgb.min() < 0:
        raise SceneFileError(file, "environment radiance must be finite and >= 0")
    return rgb


def _read_exr(file: Path) -> np.ndarray:
    import OpenEXR

    with OpenEXR.File(str(file), header_only=True) as head:
        low, high = head.header()["dataWindow"]
        _check_side(int(high[1]) - int(low[1]) + 1, int(high[0]) - int(low[0]) + 1)
    with OpenEXR.File(str(file)) as exr:
        channels = exr.channels()
        for name in ("RGBA", "RGB"):
            if name in channels:
                return np.array(channels[name].pixels, dtype=np.float32)
        if all(c in channels for c in "RGB"):
            return np.stack([np.array(channels[c].pixels, np.float32) for c in "RGB"], axis=2)
    raise ValueError(f"no R, G, B channels (has {', '.join(channels)})")


def _check_side(height: int, width: int) -> None:
    """A ValueError for a declared size beyond `MAX_ENVIRONMENT_SIDE` (before allocating)."""
    if not (0 < height <= MAX_ENVIRONMENT_SIDE and 0 < width <= MAX_ENVIRONMENT_SIDE):
        raise ValueError(
            f"it declares {width}x{height} pixels; environment images are read up to "
            f"{MAX_ENVIRONMENT_SIDE} pixels a side"
        )


def _read_hdr(data: bytes) -> np.ndarray:
    """Radiance RGBE: a text header, ``-Y H +X W``, then scanlines (flat, or the new
    run-length encoding: per row 2 2 W>>8 W&255, then four channel runs)."""
    head_end = data.find(b"\n\n")
    if not data.startswith((b"#?RADIANCE", b"#?RGBE")) or head_end < 0:
        raise ValueError("not a Radiance .hdr file (no #?RADIANCE header)")
    header = data[:head_end].decode("ascii", "replace")
    if "FORMAT=" in header and "32-bit_rle_rgbe" not in header:
        raise ValueError("only the 32-bit_rle_rgbe format is read")
    line_end = data.index(b"\n", head_end + 2)
    size = re.fullmatch(rb"-Y (\d+) \+X (\d+)", data[head_end + 2 : line_end].strip())
    if size is None:
        raise ValueError("only -Y H +X W (top-down) images are read")
    h, w = int(size.group(1)), int(size.group(2))
    _check_side(h, w)
    body = memoryview(data)[line_end + 1 :]
    out = np.empty((h, w, 4), np.uint8)
    pos = 0
    for y in range(h):
        if 8 <= w < 32768 and bytes(body[pos : pos + 2]) == b"\x02\x02":
            pos = _rle_row(body, pos + 4, w, out[y])
        else:
            out[y] = np.frombuffer(body[pos : pos + 4 * w], np.uint8).reshape(w, 4)
            pos += 4 * w
    e = out[..., 3].astype(np.int32)
    scale = np.where(e > 0, np.ldexp(1.0, e - 136), 0.0)  # 2^(e - 128) / 256
    return (out[..., :3].astype(np.float64) + 0.5) * scale[..., None] * (e[..., None] > 0)


def _rle_row(body: memoryview, pos: int, w: int, row: np.ndarray) -> int:
    for c in range(4):
        x = 0
        while x < w:
            count = body[pos]
            pos += 1
            if count > 128:
                row[x : x + count - 128, c] = body[pos]
                pos += 1
                x += count - 128
            else:
                row[x : x + count, c] = np.frombuffer(body[pos : pos + count], np.uint8)
                pos += count
                x += count
    return pos
