"""The batch manifest: ``manifest.jsonl`` in the output folder, one JSON object per line
for each file a batch finished writing: ``file`` (relative to the folder), ``sha256``,
``bytes``, and the ``job``, ``scene``, ``view`` and ``worker`` (the rendering process's
pid) it came from.

A line is appended only after its file has been renamed into place, and the manifest is
flushed and synced to disk before the next shot's files are written, so every line names a
complete file. A line cut short by a crash (the last one) or any line that is not a
manifest entry is ignored; a file named twice (a frame rendered again after its file was
lost) counts by its last line. A file is *done* when it is in the manifest and its bytes
on disk still have the recorded SHA-256: a rerun skips exactly those.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path
from typing import Any

FILE_NAME = "manifest.jsonl"


def sha256_of(path: Path) -> str | None:
    """The SHA-256 of the file at ``path``, or None if it cannot be read."""
    digest = hashlib.sha256()
    try:
        with path.open("rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
    except OSError:
        return None
    return digest.hexdigest()


class Manifest:
    """The manifest of output folder ``folder``: read at open, appended to by `record`."""

    def __init__(self, folder: str | os.PathLike[str]) -> None:
        self.folder = Path(folder)
        self.path = self.folder / FILE_NAME
        self.entries: dict[str, dict[str, Any]] = {}
        self.ignored = 0
        check_regular(self.path)
        if self.path.is_file():
            for line in self.path.read_text(encoding="utf-8", errors="replace").splitlines():
                entry = _entry(line)
                if entry is None:
                    self.ignored += line.strip() != ""
                else:
                    self.entries[entry["file"]] = entry
        self._handle: Any = None

    def done(self, file: str) -> bool:
        """Whether ``file`` (relative to the folder) is recorded and its bytes match."""
        entry = self.entries.get(file)
        return entry is not None and sha256_of(self.folder / file) == entry["sha256"]

    def record(self, entries: list[dict[str, Any]]) -> None:
        """Append ``entries`` (each with ``file`` and ``sha256``) and sync them to disk."""
        if self._handle is None:
            self.folder.mkdir(parents=True, exist_ok=True)
            flags = os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
            try:
                fd = os.open(self.path, flags, 0o666)
            except OSError as exc:
                check_regular(self.path)  # a link made since the manifest was read
                raise OSError(exc.errno, exc.strerror, str(self.path)) from exc
            self._handle = os.fdopen(fd, "a", encoding="utf-8")
            if self._handle.tell() and not self._ends_with_newline():
                self._handle.write("\n")  # after a line a crash cut short
        for entry in entries:
            entry = {**entry, "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
            self._handle.write(json.dumps(entry, sort_keys=True) + "\n")
            self.entries[entry["file"]] = entry
        self._handle.flush()
        os.fsync(self._handle.fileno())

    def _ends_with_newline(self) -> bool:
        with self.path.open("rb") as f:
            f.seek(-1, os.SEEK_END)
            return f.read(1) == b"\n"

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def __enter__(self) -> Manifest:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def check_regular(path: Path) -> None:
    """Refuse a manifest path that is a symbolic link (the batch's lines would go to
    wherever it points) or another non-regular file (a FIFO would block the batch)."""
    if path.is_symlink():
        raise ValueError(
            f"manifest {str(path)!r} is a symbolic link; the batch appends only to a "
            "regular file there: remove the link or choose another output folder"
        )
    if path.exists() and not path.is_file():
        raise ValueError(f"manifest {str(path)!r} is not a regular file; remove it")


def _entry(line: str) -> dict[str, Any] | None:
    try:
        entry = json.loads(line)
    except ValueError:
        return None
    if (
        isinstance(entry, dict)
        and isinstance(entry.get("file"), str)
        and isinstance(entry.get("sha256"), str)
    ):
        return entry
    return None
