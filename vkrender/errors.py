"""The errors vkrender raises: each names the input and the problem, so a user can act on it."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, TypeVar

V = TypeVar("V")


class VkRenderError(Exception):
    """Base class of every error vkrender raises on purpose."""


class NoDeviceError(VkRenderError):
    """No usable Vulkan loader or device; the message says which Debian package to install."""


class ShaderError(VkRenderError):
    """A GLSL source failed to compile, or its SPIR-V is missing or stale.

    The message carries glslang's own ``file:line: message`` lines.
    """


class FormatError(VkRenderError):
    """An image format is not supported for the requested use on this device."""


class GraphError(VkRenderError):
    """A frame's passes do not fit together: a read of what no earlier pass wrote, formats
    that disagree, a use a resource does not allow. Raised before anything is recorded."""


class ValidationError(VkRenderError):
    """The Khronos validation layer reported a message while strict validation was on."""


def choose(table: Mapping[Any, V], name: object, what: str) -> V:
    """``table[name]``, or a ValueError that names the bad ``what`` and the valid choices."""
    try:
        return table[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown {what} {name!r}; choose one of {', '.join(map(str, table))}"
        ) from None
