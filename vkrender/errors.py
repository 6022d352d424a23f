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


class ClosedError(VkRenderError, RuntimeError):
    """A call on an object after its ``close()`` (or its owner's): refused before it could
    reach Vulkan with a destroyed handle."""


class LimitError(VkRenderError):
    """A request beyond what the device or the host can hold: an image larger than the
    device's dimension limit, or a render needing more memory than the heap (or the host)
    has. Raised before anything is allocated; the message names the size, the need and
    the limit."""


class AllocationError(VkRenderError):
    """Vulkan refused to allocate or bind memory that the checks before allocation allowed;
    the message names what was being allocated and how many bytes."""


class InputTypeError(VkRenderError, TypeError):
    """An argument of the wrong type (``render(None, camera)``); also a ``TypeError``."""


class SceneFileError(VkRenderError, ValueError):
    """A scene file (glTF, glb) that cannot be loaded: missing, truncated, or referring to
    what is not there (a buffer, an image, an accessor), or holding no geometry. The message
    starts with the file and names the problem; ``path`` and ``problem`` hold them apart."""

    def __init__(self, path: object, problem: str) -> None:
        super().__init__(f"{path}: {problem}")
        self.path = path
        self.problem = problem


class OptionError(VkRenderError, ValueError):
    """An option out of the range its pass supports, or one the chosen technique cannot
    honour (ambient occlusion without a normal target); raised before any GPU work."""
