"""Output files: which extensions vkrender writes, and writing a file atomically.

Every file goes one way (`write_atomic`, `write_atomic_named`): to a temporary file beside
the target (``.NAME.PID.XXXXXXXX.tmp``), synced, checked on disk (its size, its first bytes)
and renamed over the target, the folder synced after; so a failed write (a full disk, a
permission error) leaves the old file and no truncated one, and its error names the target
and the system's reason. The temporary files of a writer killed mid-write are removed by the
next write into their folder (`remove_stale_tmp`).
"""

from __future__ import annotations

import errno
import io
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
    """Create ``path``'s folders, ``write`` the file's bytes (into memory: an encoder that
    writes to a file descriptor itself, as Pillow's JPEG encoder does, may drop a short
    write on a full disk unseen), write them to a temporary file beside ``path``, flush
    and sync it, check that the file on disk holds them and rename it over ``path``; on
    any error the temporary file is removed, ``path`` is left as it was and the OSError
    names ``path`` and the system's reason."""
    buffer = io.BytesIO()
    try:
        write(buffer)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
    data = buffer.getbuffer()

    def fill(fd: int, tmp: str) -> None:
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]  # a short write: the rest again
            os.fsync(fd)
        finally:
            os.close(fd)
        verify_written(tmp, len(data), bytes(data[:HEAD_BYTES]))

    return _replace_atomically(Path(path), fill)


def write_atomic_named(path: str | Path, write: Callable[[str], object]) -> Path:
    """`write_atomic` for writers that take a file name rather than a file object (the
    OpenEXR library's, ffmpeg): ``write(name)`` fills the temporary file, which is then
    synced, checked (not empty, and beginning as a file of its extension does, `MAGIC`)
    and renamed over ``path``. An error of the writer names ``path``, not the temporary
    file."""

    def fill(fd: int, tmp: str) -> None:
        os.close(fd)
        try:
            write(tmp)
        except OSError:
            raise
        except Exception as exc:  # the library's own error: with the reason it gives
            reason = str(exc).replace(tmp, str(path))
            raise OSError(_reason_errno(Path(tmp)), reason or type(exc).__name__) from exc
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        verify_written(tmp, None, MAGIC.get(Path(path).suffix.lower(), b""))

    return _replace_atomically(Path(path), fill)


HEAD_BYTES = 64
"""How much of a written file `verify_written` reads back and compares."""
MAGIC = {
    ".png": b"\x89PNG\r\n\x1a\n",
    ".jpg": b"\xff\xd8\xff",
    ".jpeg": b"\xff\xd8\xff",
    ".exr": b"\x76\x2f\x31\x01",
    ".npy": b"\x93NUMPY",
    ".gif": b"GIF8",
}
"""How a file of each extension begins, checked in files written by name."""


def verify_written(tmp: str, size: int | None, head: bytes) -> None:
    """Check that the file ``tmp`` on disk has ``size`` bytes (None: at least one) and
    begins with ``head``; an OSError (EIO) saying what differs if not."""
    actual = os.stat(tmp).st_size
    if (size is not None and actual != size) or actual == 0:
        expected = f"{size} bytes" if size is not None else "some bytes"
        raise OSError(errno.EIO, f"the file on disk holds {actual} bytes, not {expected}")
    with open(tmp, "rb") as f:
        if f.read(len(head)) != head:
            raise OSError(errno.EIO, "the file on disk does not begin as written")


def _reason_errno(tmp: Path) -> int | None:
    """The likely system reason a library's write of ``tmp`` failed without saying one:
    ENOSPC when its file system has no block left, else None."""
    try:
        return errno.ENOSPC if os.statvfs(tmp.parent).f_bavail == 0 else None
    except OSError:
        return None


TMP_SUFFIX = ".tmp"
_cleaned: set[Path] = set()
"""The folders whose stale temporary files this process removed already."""


def _tmp_prefix(path: Path) -> str:
    """The start of a temporary file's name for ``path``: hidden, the target's name and
    this process's id (`remove_stale_tmp` removes those of processes gone)."""
    return f".{path.name}.{os.getpid()}."


def remove_stale_tmp(folder: Path) -> list[Path]:
    """Remove the temporary files that vkrender processes no longer running (killed
    mid-write) left in ``folder``; the ones removed. Once per folder and process."""
    if folder in _cleaned:
        return []
    _cleaned.add(folder)
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return []
    for entry in entries:
        pid = _tmp_owner(entry.name)
        if pid is not None and pid != os.getpid() and not _running(pid):
            try:
                os.unlink(entry.path)
                removed.append(Path(entry.path))
            except OSError:
                pass  # removed meanwhile, or not ours to remove
    return removed


def _tmp_owner(name: str) -> int | None:
    """The pid in a temporary file name `_tmp_prefix` made (``.NAME.PID.XXXXXXXX.tmp``)."""
    if not (name.startswith(".") and name.endswith(TMP_SUFFIX)):
        return None
    parts = name[: -len(TMP_SUFFIX)].rsplit(".", 2)
    if len(parts) != 3 or not parts[1].isdigit() or len(parts[2]) != 8:
        return None
    return int(parts[1])


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True  # someone else's process: running
    return True


def _replace_atomically(path: Path, fill: Callable[[int, str], None]) -> Path:
    """Make a temporary file beside ``path`` (its folders created), ``fill(fd, name)`` it,
    rename it over ``path`` and sync the folder; on any error remove it and name ``path``
    in the OSError. The folder's stale temporary files are removed first."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_tmp(path.parent)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=_tmp_prefix(path), suffix=TMP_SUFFIX)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(path)) from exc
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would outlive the rename
        fill(fd, tmp)
        os.replace(tmp, path)
        _sync_folder(path.parent)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _sync_folder(folder: Path) -> None:
    """Sync ``folder``, so that a rename into it survives a crash."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError as exc:
        if exc.errno not in (errno.EINVAL, errno.EBADF):  # a file system without it
            raise
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
