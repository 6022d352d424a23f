"""numpy dtypes of GPU structs, generated from or checked against SPIR-V reflection.

A uniform/storage block or push-constant block is laid out by GLSL (std140/std430); the
Python side fills it through a numpy structured dtype. That dtype is either generated from
the reflected struct (`dtype_of`) or written by hand and checked against it (`check`):
member names, offsets, types, array and matrix strides and sizes. A mismatch raises
`ShaderError` naming the shader, the struct, the member and the fix.

Hand-written dtypes that mirror structs shared by many pipelines are `register`-ed by the
module that owns them; `PipelineLayout` checks every registered name a shader declares when
it is created (`check_registered`), so a GLSL edit that the Python side missed fails at
pipeline build, not as a wrong image. Push constants are `register_push`-ed by stage
(the kernel or shader file) and filled with `push_bytes`, which wants every field.

Naming a layout (for `check`, `register`, `PipelineLayout.check_block`):

* a struct type name (``"Light"``, ``"FrameBlock"``): every place the shader's blocks hold
  that struct, at any depth; as an array element its ArrayStride must equal the itemsize;
* a block's name as GLSL reads it (``"frame"``, ``"lights"``, ``"pc"``): that block. For a
  block whose only member is an array (``LightBlock { Light lights[MAX_LIGHTS]; }``,
  ``Inputs { float data[]; }``) the dtype may describe one element, as the buffer is an
  array of it;
* ``"<block>.<member>"``: one member; for an array member the dtype describes an element.

No Vulkan here: this runs on the reflection of SPIR-V bytes.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ShaderError
from .shaders import Array, Matrix, Reflection, Scalar, Struct, Type, Vector

_KINDS = {"f": "float", "u": "uint", "i": "int", "b": "bool"}


# -- generate -----------------------------------------------------------------------------
def gl_matrix(m: np.ndarray) -> np.ndarray:
    """A 4×4 numpy matrix (column-vector convention) as GLSL's column-major floats."""
    return np.asarray(m, dtype=np.float32).T.reshape(16)


def _scalar_dtype(s: Scalar) -> np.dtype:
    code = {"float": "f", "int": "i", "uint": "u", "bool": "u"}[s.kind]
    return np.dtype(f"<{code}{s.width}")


def dtype_of(t: Type) -> np.dtype:
    """The numpy dtype with the layout of reflected type ``t``.

    Vectors are ``(n,)`` subarrays; a column-major matrix is ``(columns, stride / 4)``
    (``m[c][r]`` as in GLSL; a padded std140 mat3 keeps its padding float); arrays are
    subarrays, with each element padded to the ArrayStride where that exceeds its size
    (a std140 ``float x[4]`` becomes four 16-byte records with one field ``value``).
    Structs are records at the reflected offsets; a runtime-sized array member is left out
    (describe its elements with ``dtype_of(member.type.element)``).
    """
    if isinstance(t, Scalar):
        return _scalar_dtype(t)
    if isinstance(t, Vector):
        return np.dtype((_scalar_dtype(t.component), (t.count,)))
    if isinstance(t, Matrix):
        w = t.column.component.width
        outer = t.column.count if t.row_major else t.columns
        return np.dtype((_scalar_dtype(t.column.component), (outer, t.stride // w)))
    if isinstance(t, Array):
        if t.length is None:
            raise ShaderError(
                f"a runtime-sized array ({t.glsl()}) has no fixed dtype; "
                "use dtype_of() of its element"
            )
        element = dtype_of(t.element)
        if element.itemsize != t.stride:
            if isinstance(t.element, Struct):
                fields = _record_fields(element)
                names = list(element.names or ())
                element = np.dtype(
                    {
                        "names": names,
                        "formats": [fields[n][0] for n in names],
                        "offsets": [fields[n][1] for n in names],
                        "itemsize": t.stride,
                    }
                )
            else:
                element = np.dtype(
                    {"names": ["value"], "formats": [element], "offsets": [0], "itemsize": t.stride}
                )
        return np.dtype((element, (t.length,)))
    members = [m for m in t.members if not (isinstance(m.type, Array) and m.type.length is None)]
    return np.dtype(
        {
            "names": [m.name for m in members],
            "formats": [dtype_of(m.type) for m in members],
            "offsets": [m.offset for m in members],
            "itemsize": max(t.size, 1),
        }
    )


def _record_fields(d: np.dtype) -> Mapping[str, tuple[Any, ...]]:
    """The fields of record dtype ``d`` (one that `dtype_of` made of a struct), in order."""
    fields = d.fields
    assert fields is not None, f"{d} is not a record dtype"
    return fields


def field_offset(d: np.dtype, name: str) -> int:
    """The byte offset of field ``name`` in record dtype ``d``."""
    return int(_record_fields(d)[name][1])


# -- check --------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Context:
    shader: str
    label: str


def _leaves(t: Type, base: int = 0) -> list[tuple[int, str, int]]:
    """(byte offset, kind, width) of every scalar of a non-struct type, in memory order."""
    if isinstance(t, Scalar):
        return [(base, "uint" if t.kind == "bool" else t.kind, t.width)]
    if isinstance(t, Vector):
        w = t.component.width
        return [(base + i * w, *_leaves(t.component)[0][1:]) for i in range(t.count)]
    if isinstance(t, Matrix):
        outer = t.column.count if t.row_major else t.columns
        inner = t.columns if t.row_major else t.column.count
        vec = Vector(t.column.component, inner)
        return sorted(x for k in range(outer) for x in _leaves(vec, base + k * t.stride))
    if isinstance(t, Array):
        return [x for k in range(t.length or 0) for x in _leaves(t.element, base + k * t.stride)]
    raise TypeError(t)


def _dtype_leaves(d: np.dtype) -> list[tuple[int, str, int]] | None:
    """(offset, kind, width) of a plain (non-record) dtype's scalars; None for records."""
    base = d.base
    if base.names is not None:
        return None
    kind = _KINDS.get(base.kind, base.kind)
    count = int(np.prod(d.shape)) if d.shape else 1
    return [(i * base.itemsize, kind, base.itemsize) for i in range(count)]


def _describe(d: np.dtype) -> str:
    if d.names is not None:
        return f"a record of {d.itemsize} bytes"
    shape = f" {d.shape}" if d.shape else ""
    return f"{d.base.name}{shape} ({d.itemsize} bytes)"


def _check_member(
    fd: np.dtype, t: Type, ctx: _Context, struct: str, member: str, problems: list[str]
) -> None:
    """Compare dtype ``fd`` of one field with GLSL member type ``t``."""
    where = f"struct {struct} member {member!r}"
    if fd.base.byteorder == ">":
        problems.append(
            f"{where}: {ctx.label} stores it big-endian ({fd}); GPUs read little-endian"
        )
        return
    if isinstance(t, Struct):
        if fd.names is None:
            problems.append(
                f"{where} is struct {t.name} in GLSL; {ctx.label} has "
                f"{_describe(fd)}: make it a record"
            )
            return
        _check_struct(fd, t, _Context(ctx.shader, f"{ctx.label}[{member!r}]"), problems)
        return
    record_elements = isinstance(t, Array) and (
        isinstance(t.element, Struct) or fd.base.names is not None
    )
    if record_elements:
        assert isinstance(t, Array)
        if not fd.shape or fd.shape[0] != t.length:
            problems.append(
                f"{where} is {t.glsl()} in GLSL; {ctx.label} has shape "
                f"{fd.shape or '()'}: make it ({t.length},)"
            )
            return
        element = np.dtype((fd.base, fd.shape[1:])) if len(fd.shape) > 1 else fd.base
        _check_element(element, t, ctx, struct, member, problems)
        return
    expected, actual = _leaves(t), _dtype_leaves(fd)
    if actual is None:
        problems.append(f"{where} is {t.glsl()} in GLSL; {ctx.label} has {_describe(fd)}")
        return
    kinds = {(k, w) for _, k, w in expected}
    if {(k, w) for _, k, w in actual} != kinds:
        ((kind, width),) = kinds
        problems.append(
            f"{where} is {t.glsl()} ({kind}, {width} bytes a component) in GLSL; "
            f"{ctx.label} has {_describe(fd)}"
        )
        return
    offsets = [o for o, _, _ in expected]
    if isinstance(t, Matrix):  # dtype_of's padded columns (outer × stride / w) match too
        w = t.column.component.width
        outer = t.column.count if t.row_major else t.columns
        if len(actual) == outer * t.stride // w:
            offsets = [i * w for i in range(len(actual))]
    if len(actual) != len(offsets):
        size = t.size if not isinstance(t, Array) else len(offsets) * expected[0][2]
        problems.append(
            f"{where} is {t.glsl()} ({len(offsets)} components, {size} bytes) in "
            f"GLSL; {ctx.label} has {_describe(fd)}: "
            f"{len(actual)} components"
        )
        return
    if [o for o, _, _ in actual] != offsets:
        if isinstance(t, Array):
            packed = fd.itemsize // max(1, fd.shape[0]) if fd.shape else fd.itemsize
            problems.append(
                f"{where} is {t.glsl()} with array stride {t.stride} in GLSL; "
                f"{ctx.label} packs its elements {packed} bytes apart"
            )
        elif isinstance(t, Matrix):
            problems.append(
                f"{where} is {t.glsl()} with matrix stride {t.stride} in GLSL; "
                f"{ctx.label} packs it tightly ({_describe(fd)})"
            )
        else:
            problems.append(f"{where} is {t.glsl()} in GLSL; {ctx.label} has {_describe(fd)}")


def _check_element(
    element: np.dtype, t: Array, ctx: _Context, struct: str, member: str, problems: list[str]
) -> None:
    """One element of array member ``t`` against ``element`` (whose itemsize is the stride)."""
    if element.itemsize != t.stride:
        problems.append(
            f"struct {struct} member {member!r} is {t.glsl()} with array stride "
            f"{t.stride} in GLSL; {ctx.label} elements are {element.itemsize} "
            "bytes"
        )
        return
    if not isinstance(t.element, Struct) and element.names == ("value",):
        element = _record_fields(element)["value"][0]  # dtype_of's padded element
    if isinstance(t.element, Struct):
        if element.names is None:
            problems.append(
                f"struct {struct} member {member!r} holds struct {t.element.name} "
                f"in GLSL; {ctx.label} has {_describe(element)}: make it a record"
            )
            return
        _check_struct(
            element, t.element, _Context(ctx.shader, f"{ctx.label}[{member!r}][k]"), problems
        )
    else:
        _check_member(element, t.element, ctx, struct, f"{member}[]", problems)


def _check_struct(d: np.dtype, s: Struct, ctx: _Context, problems: list[str]) -> None:
    """Compare record dtype ``d`` with struct ``s``, appending each difference to
    ``problems``."""
    fields = d.fields
    if d.names is None or fields is None:
        problems.append(
            f"struct {s.name} is a struct in GLSL; {ctx.label} is {_describe(d)}: "
            "make it a record with the struct's members"
        )
        return
    runtime = {m.name for m in s.members if isinstance(m.type, Array) and m.type.length is None}
    glsl = [m.name for m in s.members]
    for m in s.members:
        if m.name not in fields and m.name not in runtime:
            problems.append(
                f"struct {s.name} member {m.name!r} ({m.type.glsl()} at offset "
                f"{m.offset}) is missing from {ctx.label}"
            )
    for name in d.names:
        if name in runtime:
            problems.append(
                f"struct {s.name} member {name!r} is a runtime-sized array; "
                f"{ctx.label} cannot hold it: describe its elements with "
                f"'{s.name}.{name}'"
            )
        elif name not in glsl:
            problems.append(
                f"struct {s.name} has no member {name!r} that {ctx.label} has; "
                f"its members: {', '.join(glsl)}"
            )
    for m in s.members:
        if m.name not in fields or m.name in runtime:
            continue
        fd, offset = fields[m.name][:2]
        if offset != m.offset:
            problems.append(
                f"struct {s.name} member {m.name!r} ({m.type.glsl()}) is at offset "
                f"{m.offset} in GLSL, {offset} in {ctx.label}"
            )
            continue
        _check_member(fd, m.type, ctx, s.name, m.name, problems)
    if d.itemsize < s.size:
        problems.append(f"struct {s.name} is {s.size} bytes in GLSL; {ctx.label} is {d.itemsize}")


def _targets(
    reflection: Reflection, name: str, dtype: np.dtype
) -> Iterator[tuple[str, Type, int | None]]:
    """(where, type, array stride or None) of every layout ``name`` denotes in a shader."""
    blocks = reflection.blocks + ([reflection.push_constants] if reflection.push_constants else [])
    head, _, rest = name.partition(".")
    if rest:
        for b in blocks:
            if head in (b.name, b.struct.name):
                try:
                    m = b.struct.member(rest)
                except KeyError:
                    raise ShaderError(
                        f"block {head} has no member {rest!r}; its members: "
                        f"{', '.join(x.name for x in b.struct.members)}"
                    ) from None
                yield from _element_or_type(f"{b.struct.name}.{m.name}", m.type)
        return
    named = [b for b in blocks if b.name == name]
    for b in named:
        only = b.struct.members[0] if len(b.struct.members) == 1 else None
        if (
            only is not None
            and isinstance(only.type, Array)
            and (dtype.names is None or only.name not in dtype.names)
        ):
            yield from _element_or_type(f"{b.struct.name}.{only.name}", only.type)
        else:
            yield b.struct.name, b.struct, None
    if named:
        return
    seen: set[int] = set()

    def walk(t: Type, where: str, stride: int | None) -> Iterator[tuple[str, Type, int | None]]:
        if isinstance(t, Array):
            yield from walk(t.element, where + "[]", t.stride)
        elif isinstance(t, Struct):
            if t.name == name and id(t) not in seen:
                seen.add(id(t))
                yield where, t, stride
            for m in t.members:
                yield from walk(m.type, f"{where}.{m.name}", None)

    for b in blocks:
        yield from walk(b.struct, b.struct.name, None)


def _element_or_type(where: str, t: Type) -> Iterator[tuple[str, Type, int | None]]:
    if isinstance(t, Array):
        yield where + "[]", t.element, t.stride
    else:
        yield where, t, None


def check(
    shader: str,
    reflection: Reflection,
    name: str,
    dtype: np.dtype | type | str,
    label: str | None = None,
) -> int:
    """Check ``dtype`` against the layout ``name`` (see the module doc) in ``shader``'s
    reflection; returns how many places were checked. ShaderError naming the shader, the
    struct and every differing member; also if ``shader`` declares no such layout."""
    dtype = np.dtype(dtype)
    label = label or f"the numpy dtype of {name}"
    ctx = _Context(shader, label)
    problems: list[str] = []
    found = 0
    for where, t, stride in _targets(reflection, name, dtype):
        found += 1
        if stride is not None and dtype.itemsize != stride:
            problems.append(
                f"{where}: array stride {stride} in GLSL, {label} itemsize {dtype.itemsize}"
            )
        if isinstance(t, Struct):
            _check_struct(dtype, t, ctx, problems)
        else:
            _check_member(
                dtype, t, ctx, where.rsplit(".", 1)[0], where.rsplit(".", 1)[-1], problems
            )
    if not found:
        known = sorted(
            {b.name for b in reflection.blocks}
            | {b.struct.name for b in reflection.blocks}
            | (
                {reflection.push_constants.name, reflection.push_constants.struct.name}
                if reflection.push_constants
                else set()
            )
        )
        raise ShaderError(
            f"{shader}: declares no block or struct {name!r} to check "
            f"{label} against; its blocks: {', '.join(known) or 'none'}"
        )
    if problems:
        unique = list(dict.fromkeys(problems))
        raise ShaderError(
            f"{shader}: {label} does not match the GLSL:\n  "
            + "\n  ".join(unique)
            + f"\nchange {label} (or the GLSL) so that both agree"
        )
    return found


# -- registry -----------------------------------------------------------------------------
_REGISTRY: dict[str, tuple[np.dtype, str]] = {}
_PUSH: dict[str, tuple[np.dtype, str]] = {}


def register(name: str, dtype: np.dtype, label: str) -> np.dtype:
    """Have every pipeline whose shaders declare layout ``name`` (a struct type name, see
    the module doc) check ``dtype`` against it when built; returns ``dtype``. ``label``
    names the dtype in errors, e.g. ``"LIGHT_DTYPE (vkrender.gpu_scene.scene_buffers)"``."""
    dtype = np.dtype(dtype)
    old = _REGISTRY.get(name)
    if old is not None and old[0] != dtype:
        raise ShaderError(
            f"layout {name!r} is registered twice with different dtypes: {old[1]} and {label}"
        )
    _REGISTRY[name] = (dtype, label)
    return dtype


def registered() -> dict[str, tuple[np.dtype, str]]:
    """``{name: (dtype, label)}`` of every registered layout."""
    return dict(_REGISTRY)


def declares(reflection: Reflection, name: str) -> bool:
    """Whether the shader declares layout ``name`` (a block, struct or ``Block.member``)."""
    return any(True for _ in _targets(reflection, name, np.dtype("u1")))


def register_push(shader: str, dtype: np.dtype | list[Any], label: str) -> np.dtype:
    """Have every pipeline with stage ``shader`` (``"texture_mip.comp"``) check ``dtype``
    against that stage's push-constant block when built; returns ``dtype``. Push blocks are
    keyed by stage, not by struct name: small blocks (``Level``) are named alike in
    different kernels."""
    dtype = np.dtype(dtype)
    old = _PUSH.get(shader)
    if old is not None and old[0] != dtype:
        raise ShaderError(
            f"push constants of {shader} are registered twice with different dtypes: "
            f"{old[1]} and {label}"
        )
    _PUSH[shader] = (dtype, label)
    return dtype


def registered_push() -> dict[str, tuple[np.dtype, str]]:
    """``{shader: (dtype, label)}`` of every registered push-constant layout."""
    return dict(_PUSH)


def check_push(shader: str, reflection: Reflection, dtype: np.dtype, label: str) -> None:
    """Check ``dtype`` against ``shader``'s push-constant block: every GLSL member present
    at its offset with its type, nothing extra, and no byte beyond the block. ShaderError
    naming the shader and each differing member."""
    block = reflection.push_constants
    if block is None:
        raise ShaderError(f"{shader}: declares no push-constant block, but {label} describes one")
    check(shader, reflection, block.name, dtype, label)
    if dtype.itemsize > block.size:
        raise ShaderError(
            f"{shader}: {label} is {dtype.itemsize} bytes; the push-constant block "
            f"{block.struct.name} is {block.size}: it would push past its end"
        )


def push_bytes(dtype: np.dtype, **values: Any) -> bytes:
    """The push constants of record ``dtype`` with every field set from ``values``, as the
    bytes to push. TypeError naming any field not given or not in ``dtype``: a member
    added to the GLSL (and so to the checked dtype) cannot be left at zero unnoticed."""
    names = tuple(dtype.names or ())
    missing = [n for n in names if n not in values]
    unknown = [n for n in values if n not in names]
    if missing or unknown:
        parts = [f"missing {', '.join(missing)}"] if missing else []
        parts += [f"unknown {', '.join(unknown)}"] if unknown else []
        raise TypeError(f"push constants ({', '.join(names)}): {'; '.join(parts)} field(s)")
    block = np.zeros((), dtype)
    for name, value in values.items():
        block[name] = value
    return block.tobytes()


def check_registered(shader: str, reflection: Reflection) -> list[str]:
    """Check every registered dtype whose struct ``shader`` declares, and its registered
    push constants; returns the names checked. One ShaderError reports every mismatch."""
    checked, errors = [], []
    push = _PUSH.get(shader)
    if push is not None:
        try:
            check_push(shader, reflection, *push)
        except ShaderError as exc:
            errors.append(str(exc))
        checked.append(f"{shader} push constants")
    for name, (dtype, label) in list(_REGISTRY.items()):
        if declares(reflection, name):
            try:
                check(shader, reflection, name, dtype, label)
            except ShaderError as exc:
                errors.append(str(exc))
            checked.append(name)
    if errors:
        raise ShaderError("\n".join(errors))
    return checked
