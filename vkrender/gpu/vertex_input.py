"""Vertex attributes checked against the vertex shader's reflected inputs.

A `VertexLayout` (`vkrender.gpu.pipelines`) says, by hand, which buffer bytes feed which
input location in which VkFormat; the vertex shader declares the locations and their GLSL
types (``glsl/lib/vertex_input.glsl``). `check_vertex_input` compares the two when a
graphics pipeline is built: every location the shader reads must be fed by exactly one
attribute whose format has the input's component type (float, int or uint) and component
count. A matrix input takes one location per column, an array one per element. An
attribute the shader does not read is allowed (one layout serves the variants of a pass).
A mismatch raises `ShaderError` naming the stage, the location and the difference: so a
vertex attribute added on one side only (a glTF colour, skin joints) fails at build, not
as garbage on screen.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from functools import cache

from ..errors import ShaderError
from ._vk import vk
from .shaders import Array, Matrix, Reflection, Scalar, Type, Vector

Attribute = tuple[int, int, int]
"""(location, VkFormat, byte offset) of one vertex attribute."""

_CHANNELS = re.compile(r"[RGBA]\d+")


@cache
def _format_names() -> dict[int, str]:
    return {
        getattr(vk, n): n
        for n in dir(vk)
        if n.startswith("VK_FORMAT_") and isinstance(getattr(vk, n), int) and "_BLOCK" not in n
    }


def attribute_format(fmt: int) -> tuple[str, int, str]:
    """(component kind, component count, name) of VkFormat ``fmt`` as a vertex shader
    reads it: UNORM, SNORM, SCALED, SRGB and FLOAT formats read as ``float``, SINT as
    ``int``, UINT as ``uint``."""
    name = _format_names().get(fmt)
    if name is None:
        raise ShaderError(f"VkFormat {fmt} is not a format vertex attributes can have")
    body = name.removeprefix("VK_FORMAT_")
    numeric = body.split("_")[1] if "_" in body else ""
    kind = {"SINT": "int", "UINT": "uint"}.get(numeric, "float")
    return kind, len(_CHANNELS.findall(body.split("_")[0])), name


def _locations(t: Type) -> list[tuple[str, int]]:
    """(component kind, component count) of each location a vertex input of type ``t``
    takes, in order."""
    if isinstance(t, Scalar):
        return [(t.kind, 1)]
    if isinstance(t, Vector):
        return [(t.component.kind, t.count)]
    if isinstance(t, Matrix):
        return [(t.column.component.kind, t.column.count)] * t.columns
    if isinstance(t, Array):
        return _locations(t.element) * (t.length or 0)
    raise ShaderError(f"a vertex input cannot be a {t.glsl()}")


def shader_locations(reflection: Reflection) -> dict[int, tuple[str, str, int]]:
    """``{location: (what, kind, count)}`` of every location the stage's inputs take;
    ``what`` names the input as GLSL declares it (``vec2 in_uv``, ``mat4 in_model column
    1``)."""
    out: dict[int, tuple[str, str, int]] = {}
    for name, (first, t) in reflection.inputs.items():
        parts = _locations(t)
        for k, (kind, count) in enumerate(parts):
            if isinstance(t, Array):
                per = len(parts) // max(1, t.length or 0)
                what = f"{t.element.glsl()} {name}[{k // per}]"
                what += f" location +{k % per}" if per > 1 else ""
            elif isinstance(t, Matrix):
                what = f"{t.glsl()} {name} column {k}"
            else:
                what = f"{t.glsl()} {name}"
            out[first + k] = (what, kind, count)
    return out


def check_vertex_input(
    stage: str,
    reflection: Reflection,
    attributes: Iterable[Attribute],
    label: str = "the VertexLayout",
) -> None:
    """Check ``attributes`` (a layout's per-vertex and per-instance ones together)
    against ``reflection``'s inputs; ShaderError naming ``stage`` and every location
    that is not fed, fed twice, or fed with the wrong component type or count."""
    given: dict[int, list[int]] = {}
    for location, fmt, _ in attributes:
        given.setdefault(location, []).append(fmt)
    problems = [
        f"location {loc}: {label} has {len(fmts)} attributes there"
        for loc, fmts in sorted(given.items())
        if len(fmts) > 1
    ]
    for loc, (what, kind, count) in sorted(shader_locations(reflection).items()):
        if loc not in given:
            fed = ", ".join(map(str, sorted(given))) or "none"
            problems.append(
                f"location {loc} ({what}) has no attribute in {label} (its locations: {fed})"
            )
            continue
        got_kind, got_count, fmt_name = attribute_format(given[loc][0])
        if (got_kind, got_count) != (kind, count):
            problems.append(
                f"location {loc} ({what}) reads {count} {kind} component(s); {label} "
                f"feeds {fmt_name} ({got_count} {got_kind})"
            )
    if problems:
        raise ShaderError(
            f"{stage}: vertex input does not match {label}:\n  "
            + "\n  ".join(problems)
            + f"\nchange {label} (or the shader's inputs) so that both agree"
        )
