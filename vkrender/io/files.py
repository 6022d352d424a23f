"""Output files: which extensions vkrender writes, and writing a file atomically.

A file is written to a temporary file beside its target, flushed to disk and renamed over
it once complete, so a failed write (a full disk, a permission error) leaves no truncated
file behind and the old one, if any, as it was.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

IMAGE_TYPES = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG"}
"""File extensions `save_image` writes, and their Pillow format (JPEG has no alpha)."""
LINEAR_TYPES = {".exr": "EXR", ".npy": "NPY"}
"""File extensions that hold the frame's linear radiance (`vkrender.io.linear_files`)."""
OUTPUT_TYPES = {**IMAGE_TYPES, **LINEAR_TYPES}
"""Every extension `Frame.save` writes."""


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


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
