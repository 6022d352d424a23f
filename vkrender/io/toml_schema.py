"""TOML files checked key by key against dataclasses: the schema machinery that scene files
(`vkrender.io.scene_file`) and batch job files (`vkrender.batch.jobs`) share.

A schema is a dataclass per table, its fields' types what the file must hold: ``bool``,
``int``, ``float`` (finite), ``str``, `Vec3`, a ``Literal`` of the allowed choices (the
vocabularies of `vkrender.options`), ``X | None``, unions, ``list[...]``,
``dict[str, Table]`` and nested tables. `Checker` turns a parsed document into those
dataclasses, every failure naming the key path (``objects[2].material``); `read_toml` reads
the document, failing clearly on a missing file, bad UTF-8 or bad TOML.
"""

from __future__ import annotations

import math
import sys
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any, Literal

from ..errors import SceneFileError
from .resources import read_regular

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - the project's Python 3.10 installs tomli (pyproject.toml)
    import tomli as tomllib

Vec3 = tuple[float, float, float]
MAX_TOML_BYTES = 16 << 20  # a scene or job file is text: 16 MiB is far beyond a hand-written one


def read_toml(path: Path, fail: Any, text: str | None = None) -> dict[str, Any]:
    """The TOML document of ``path`` (or of ``text``, named ``path``); ``fail(problem)``
    makes the error to raise, naming the file. The file is read as an untrusted one
    (`vkrender.io.resources.read_regular`: a regular file of at most `MAX_TOML_BYTES`)."""
    if text is None:
        if not path.exists():
            raise fail("file not found")
        try:
            data = read_regular(path, path, "the file", path.name, MAX_TOML_BYTES)
        except SceneFileError as exc:  # as the caller's error (a job file's, say)
            raise fail(exc.problem) from None
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise fail(f"cannot be read as UTF-8 text: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise fail(f"not valid TOML: {exc}") from None
    except RecursionError:  # arrays or inline tables nested thousands deep
        raise fail("not valid TOML: nested deeper than the parser's recursion limit") from None
    except ValueError as exc:  # an integer of more digits than Python converts
        raise fail(f"not valid TOML: {exc}") from None


# -- checking a parsed TOML document against the schema -----------------------------------

_TYPE_NAMES = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}


def _describe(tp: Any) -> str:
    """What a value of schema type ``tp`` looks like, for an error."""
    if tp == Vec3:
        return "an array of 3 numbers"
    args = getattr(tp, "__args__", None)
    origin = getattr(tp, "__origin__", None)
    if origin is Literal and args:
        return f"one of {', '.join(map(str, args))}"
    if origin is dict:
        return "a table of named tables"
    if origin is list and args:
        element = args[0]
        if isinstance(element, type) and hasattr(element, "__dataclass_fields__"):
            return "an array of tables ([[...]])"
        return f"an array, each element {_describe(element)}"
    if args and type(None) in args:
        return " or ".join(_describe(a) for a in args if a is not type(None))
    if args:
        return " or ".join(_describe(a) for a in args)
    if isinstance(tp, type) and hasattr(tp, "__dataclass_fields__"):
        return "a table"
    return _TYPE_NAMES.get(tp, str(tp))


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _is_choice(value: object, choices: tuple[Any, ...]) -> bool:
    """``value`` is one of ``choices``, true / false not counting as 1 / 0 (nor the
    reverse)."""
    return any(type(value) is type(c) and value == c for c in choices)


class Checker:
    """Turns TOML values into schema dataclasses; every failure names the key path.
    ``fail(problem)`` makes the error to raise (one naming the file). Scene files and batch
    job files (`vkrender.batch.jobs`) are read with it."""

    def __init__(self, fail: Any) -> None:
        self.fail = fail

    def value(self, tp: Any, value: Any, where: str) -> Any:
        if tp == Vec3:
            if (
                isinstance(value, list)
                and len(value) == 3
                and all(_is_number(v) and math.isfinite(v) for v in value)
            ):
                return tuple(float(v) for v in value)
            raise self.fail(f"{where}: expected an array of 3 finite numbers, got {value!r}")
        origin = getattr(tp, "__origin__", None)
        args: tuple[Any, ...] = getattr(tp, "__args__", ())
        if origin is dict:
            if not isinstance(value, dict):
                raise self.fail(f"{where}: expected a table of named tables, got {value!r}")
            return {k: self.value(args[1], v, f"{where}.{k}") for k, v in value.items()}
        if origin is list:
            if not isinstance(value, list):
                raise self.fail(f"{where}: expected {_describe(tp)}, got {value!r}")
            return [self.value(args[0], v, f"{where}[{i}]") for i, v in enumerate(value)]
        if origin is Literal:
            if _is_choice(value, args):
                return value
            raise self.fail(f"{where}: expected {_describe(tp)}, got {value!r}")
        if args:  # a union (X | None, float | Vec3)
            options = [a for a in args if a is not type(None)]
            if len(options) == 1:  # X | None: X's own error, which says more
                return self.value(options[0], value, where)
            for option in options:
                try:
                    return self.value(option, value, where)
                except SceneFileError:
                    continue
            raise self.fail(f"{where}: expected {_describe(tp)}, got {value!r}")
        if isinstance(tp, type) and hasattr(tp, "__dataclass_fields__"):
            return self.table(tp, value, where)
        if tp is float:
            if _is_number(value) and math.isfinite(value):
                return float(value)
        elif tp is int:
            if isinstance(value, int) and not isinstance(value, bool):
                return value
        elif isinstance(value, tp):
            return value
        raise self.fail(f"{where}: expected {_describe(tp)}, got {value!r}")

    def table(self, cls: Any, value: Any, where: str) -> Any:
        if not isinstance(value, dict):
            raise self.fail(f"{where}: expected a table, got {value!r}")
        known = {f.name: f for f in fields(cls)}
        for key in value:
            if key not in known:
                raise self.fail(
                    f"{_join(where, key)}: unknown key; expected one of {', '.join(known)}"
                )
        hints = _hints(cls)
        out = {}
        for name, f in known.items():
            if name in value:
                out[name] = self.value(hints[name], value[name], _join(where, name))
            elif f.default is MISSING and f.default_factory is MISSING:
                raise self.fail(f"{_join(where, name)}: missing; expected {_describe(hints[name])}")
        return cls(**out)


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _hints(cls: Any) -> dict[str, Any]:
    import typing

    module = vars(sys.modules[cls.__module__])  # a schema may live in another module
    return typing.get_type_hints(cls, globalns={**module, "Vec3": Vec3})
