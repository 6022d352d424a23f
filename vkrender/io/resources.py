"""What a scene file may read, and how much: the policy for untrusted scene files.

A glTF or TOML scene file names other files (buffers, images, meshes, environments). Many
users render files they did not write, so a name is resolved under a `ResourcePolicy`:

- it may read only **regular files inside its own folder tree** (the folder of the scene
  file, and any folder the caller adds with ``allowed=[...]`` / ``--allow-path DIR``),
  after percent-escapes are decoded and symbolic links resolved;
- never a URL (``http:``, ``file:``, any scheme), never a special file (a FIFO, a device,
  ``/proc``), never more than `MAX_FILE_BYTES` from one file;
- a name outside the allowed tree is refused **before the filesystem is asked** whether
  it exists, so an error says nothing about files outside the tree.

`read_json` bounds the nesting depth of a JSON document before Python's parser recurses
into it. Every refusal is a `SceneFileError` naming the scene file, the item, the name it
gave and the rule.
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import stat
import urllib.parse
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SceneFileError

MAX_FILE_BYTES = 2 << 30  # one file a scene names: 2 GiB (a 16384² RGBA16F map is 2 GiB)
MAX_JSON_DEPTH = 64  # glTF nests a few levels; 64 leaves room and stops recursion bombs
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")


@dataclass(frozen=True)
class ResourcePolicy:
    """The folders a scene file may read from, and the size limit of one file.

    ``ResourcePolicy.for_file(path, allowed)``: the scene file's own folder plus the
    folders ``allowed``. Each folder is kept as written (absolute) and resolved, so a
    folder reached through a symbolic link holds its files under either spelling. A
    policy is passed down to included files: a glTF included from a TOML scene reads
    under the TOML file's policy.
    """

    roots: tuple[Path, ...]
    max_bytes: int = MAX_FILE_BYTES

    @classmethod
    def for_file(
        cls, path: str | os.PathLike[str], allowed: Iterable[str | os.PathLike[str]] = ()
    ) -> ResourcePolicy:
        """The policy of the scene file ``path``: its folder, and the folders ``allowed``."""
        folders = [_absolute(Path(path)).parent, *allowed_paths(list(allowed))]
        roots = [Path(os.path.normpath(f)) for f in folders] + [f.resolve() for f in folders]
        return cls(roots=tuple(dict.fromkeys(roots)))

    def widened(self, path: str | os.PathLike[str]) -> ResourcePolicy:
        """This policy with the folder of ``path`` (a file it allowed) added."""
        return ResourcePolicy.for_file(path, self.roots)

    def resolve(self, scene: object, name: str, what: str, base: Path, uri: bool) -> Path:
        """The file that ``name`` (a URI when ``uri``, else a path) names relative to
        ``base``, checked against the policy; a `SceneFileError` for ``scene`` naming
        ``what`` otherwise. Only a name inside the tree is looked up on disk."""
        text = name
        if uri:
            if _SCHEME.match(name):
                raise SceneFileError(
                    scene, f"{what}: {name!r} is a URL; a scene file reads only files in its folder"
                )
            text = urllib.parse.unquote(name)
        if "\x00" in text:
            raise SceneFileError(scene, f"{what}: {name!r} holds a NUL character")
        lexical = Path(os.path.normpath(_absolute(base) / text))
        if not self._inside(lexical):
            raise SceneFileError(scene, self._outside(what, name))
        resolved = lexical.resolve()
        if not self._inside(resolved):
            raise SceneFileError(scene, self._outside(what, name) + " (through a symbolic link)")
        return resolved

    def read(self, scene: object, name: str, what: str, base: Path, uri: bool = True) -> bytes:
        """The bytes of the file ``name`` names (see `resolve`): a regular file, at most
        ``max_bytes``, opened so that a FIFO cannot block."""
        path = self.resolve(scene, name, what, base, uri)
        return read_regular(scene, path, what, name, self.max_bytes)

    def check_file(self, scene: object, name: str, what: str, base: Path, uri: bool) -> Path:
        """`resolve`, then the file must exist and be a regular file within the limit
        (for readers that take a path: images, meshes)."""
        path = self.resolve(scene, name, what, base, uri)
        try:
            info = path.stat()
        except FileNotFoundError:
            raise SceneFileError(scene, f"{what}: file {name!r} not found") from None
        except OSError as exc:
            problem = f"{what}: file {name!r} cannot be read: {exc.strerror}"
            raise SceneFileError(scene, problem) from None
        _check_stat(scene, info, what, name, self.max_bytes)
        return path

    def _inside(self, path: Path) -> bool:
        return any(path == root or path.is_relative_to(root) for root in self.roots)

    def _outside(self, what: str, name: str) -> str:
        return (
            f"{what}: {name!r} is outside the scene file's folder; a scene file may read "
            "only files in its own folder tree (widen it with --allow-path DIR, or "
            "load(..., allowed=[DIR]))"
        )


def _absolute(path: Path) -> Path:
    return path if path.is_absolute() else Path.cwd() / path


def _check_stat(scene: object, info: os.stat_result, what: str, name: str, limit: int) -> None:
    if not stat.S_ISREG(info.st_mode):
        raise SceneFileError(
            scene, f"{what}: {name!r} is not a regular file (a folder, FIFO or device)"
        )
    if info.st_size > limit:
        raise SceneFileError(
            scene, f"{what}: {name!r} holds {info.st_size} bytes, over the limit of {limit}"
        )


def read_regular(scene: object, path: Path, what: str, name: str, limit: int) -> bytes:
    """Read the regular file ``path`` (at most ``limit`` bytes): opened non-blocking and
    checked with fstat on the open file, so a FIFO or device swapped in is refused, not
    waited on or read forever."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError:
        raise SceneFileError(scene, f"{what}: file {name!r} not found") from None
    except OSError as exc:
        problem = f"{what}: file {name!r} cannot be read: {exc.strerror}"
        raise SceneFileError(scene, problem) from None
    with os.fdopen(fd, "rb") as f:
        _check_stat(scene, os.fstat(f.fileno()), what, name, limit)
        data = f.read(limit + 1)
    if len(data) > limit:
        raise SceneFileError(scene, f"{what}: {name!r} grew past the limit of {limit} bytes")
    return data


def json_depth(text: str, limit: int = MAX_JSON_DEPTH) -> int:
    """The nesting depth of the JSON ``text`` (brackets outside strings), counting only up
    to ``limit + 1``: linear, no recursion."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            if depth > deepest:
                deepest = depth
                if deepest > limit:
                    return deepest
        elif ch in "]}":
            depth -= 1
    return deepest


def read_json(scene: object, text: str, limit: int = MAX_JSON_DEPTH) -> Any:
    """``json.loads(text)`` after its nesting is checked against ``limit``; numbers with
    more digits than Python converts are refused as errors of ``scene``."""
    if json_depth(text, limit) > limit:
        raise SceneFileError(scene, f"JSON nested deeper than {limit} levels")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise SceneFileError(scene, f"not valid JSON: {exc.msg} at line {exc.lineno}") from None
    except (ValueError, RecursionError) as exc:  # a 5000-digit integer; nesting beyond
        raise SceneFileError(scene, f"not valid JSON: {exc}") from None


def allowed_paths(values: Sequence[str | os.PathLike[str]] | None) -> tuple[Path, ...]:
    """Allowed folders (``--allow-path``, ``allowed=``) as absolute paths; a ValueError
    names one that is not a folder."""
    out = tuple(_absolute(Path(v)) for v in values or ())
    for folder in out:
        if not folder.is_dir():
            raise ValueError(f"allowed path {str(folder)!r} is not a folder")
    return out


def read_npy(
    scene: object, path: Path, what: str, name: str, limit: int = MAX_FILE_BYTES
) -> np.ndarray:
    """A ``.npy`` array from a regular file, its header checked before anything is
    allocated: no pickled objects, and the shape × item size it declares must be what the
    file holds (a 200-byte header may declare 16 TiB)."""
    data = read_regular(scene, path, what, name, limit)
    stream = io.BytesIO(data)
    try:
        version = np.lib.format.read_magic(stream)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(stream)
        else:
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(stream)
    except (ValueError, OSError) as exc:
        raise SceneFileError(scene, f"{what}: {name!r} is not a .npy file: {exc}") from None
    if dtype.hasobject:
        raise SceneFileError(scene, f"{what}: {name!r} holds Python objects, not numbers")
    declared = math.prod(shape) * dtype.itemsize
    held = len(data) - stream.tell()
    if declared != held:
        raise SceneFileError(
            scene,
            f"{what}: {name!r} declares a {'x'.join(map(str, shape))} {dtype} array "
            f"({declared} bytes) but holds {held} bytes of data",
        )
    stream.seek(0)
    return np.load(stream, allow_pickle=False)
