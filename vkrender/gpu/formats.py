"""Image formats vkrender knows: how a texel looks to numpy, and their user-facing names."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import FormatError
from ._vk import vk


@dataclass(frozen=True)
class FormatInfo:
    """A Vulkan format as numpy sees one texel of it."""

    name: str
    vk_format: int
    dtype: np.dtype
    channels: int
    srgb: bool = False

    @property
    def texel_bytes(self) -> int:
        return self.dtype.itemsize * self.channels


def _f(name: str, fmt: int, dtype: type, channels: int, srgb: bool = False) -> FormatInfo:
    return FormatInfo(name, fmt, np.dtype(dtype), channels, srgb)


FORMATS: dict[str, FormatInfo] = {
    f.name: f
    for f in [
        _f("rgba8", vk.VK_FORMAT_R8G8B8A8_UNORM, np.uint8, 4),
        _f("rgba8_srgb", vk.VK_FORMAT_R8G8B8A8_SRGB, np.uint8, 4, srgb=True),
        _f("rgba16", vk.VK_FORMAT_R16G16B16A16_UNORM, np.uint16, 4),
        _f("rgb565", vk.VK_FORMAT_R5G6B5_UNORM_PACK16, np.uint16, 1),
        _f("rgba16f", vk.VK_FORMAT_R16G16B16A16_SFLOAT, np.float16, 4),
        _f("rgba32f", vk.VK_FORMAT_R32G32B32A32_SFLOAT, np.float32, 4),
        _f("rg16f", vk.VK_FORMAT_R16G16_SFLOAT, np.float16, 2),
        _f("rg32f", vk.VK_FORMAT_R32G32_SFLOAT, np.float32, 2),
        _f("rg16_snorm", vk.VK_FORMAT_R16G16_SNORM, np.int16, 2),
        _f("rg16", vk.VK_FORMAT_R16G16_UNORM, np.uint16, 2),
        _f("r8", vk.VK_FORMAT_R8_UNORM, np.uint8, 1),
        _f("r16ui", vk.VK_FORMAT_R16_UINT, np.uint16, 1),
        _f("r32ui", vk.VK_FORMAT_R32_UINT, np.uint32, 1),
        _f("r32f", vk.VK_FORMAT_R32_SFLOAT, np.float32, 1),
        _f("rgb10a2", vk.VK_FORMAT_A2B10G10R10_UNORM_PACK32, np.uint32, 1),
        _f("rgb8", vk.VK_FORMAT_R8G8B8_UNORM, np.uint8, 3),
        _f("rgb16", vk.VK_FORMAT_R16G16B16_UNORM, np.uint16, 3),
        _f("d32f", vk.VK_FORMAT_D32_SFLOAT, np.float32, 1),
        _f("d32f_s8", vk.VK_FORMAT_D32_SFLOAT_S8_UINT, np.float32, 1),
        _f("d24_s8", vk.VK_FORMAT_D24_UNORM_S8_UINT, np.uint32, 1),
        _f("s8", vk.VK_FORMAT_S8_UINT, np.uint8, 1),
    ]
}
_BY_VK = {f.vk_format: f for f in FORMATS.values()}


def format_info(fmt: int | str) -> FormatInfo:
    """Look a format up by vkrender name (``"rgba8"``) or Vulkan enum value."""
    if isinstance(fmt, str):
        try:
            return FORMATS[fmt]
        except KeyError:
            raise FormatError(f"unknown format {fmt!r}; known: {', '.join(FORMATS)}") from None
    try:
        return _BY_VK[fmt]
    except KeyError:
        raise FormatError(f"Vulkan format {fmt} has no numpy layout in vkrender") from None


def format_name(fmt: int) -> str:
    info = _BY_VK.get(fmt)
    return f"{info.name} (VkFormat {fmt})" if info else f"VkFormat {fmt}"


STENCIL_FORMATS: tuple[str, ...] = ("d32f_s8", "d24_s8")
"""Depth-stencil formats a pass may ask for, in the order vkrender prefers them."""
STENCIL_TEXEL = np.dtype(np.uint8)
"""What a stencil aspect copies out as: one byte a texel, whatever the depth format."""


def has_stencil(fmt: int) -> bool:
    """Whether a Vulkan format has a stencil aspect."""
    return fmt in (
        vk.VK_FORMAT_D32_SFLOAT_S8_UINT,
        vk.VK_FORMAT_D24_UNORM_S8_UINT,
        vk.VK_FORMAT_D16_UNORM_S8_UINT,
        vk.VK_FORMAT_S8_UINT,
    )


def depth_stencil_format(
    supports: Callable[[int], bool], device_name: str, prefer: str | None = None
) -> int:
    """The depth-stencil format for an attachment: ``prefer`` (a name in STENCIL_FORMATS)
    or else the first of them that ``supports`` (VkFormat → can be a depth-stencil
    attachment) accepts. FormatError, before any image exists, where there is none."""
    if prefer is not None and prefer not in STENCIL_FORMATS:
        raise FormatError(
            f"stencil format {prefer!r} is not a depth-stencil format; known: "
            + ", ".join(STENCIL_FORMATS)
        )
    for name in (prefer,) if prefer is not None else STENCIL_FORMATS:
        assert name is not None
        fmt = FORMATS[name].vk_format
        if supports(fmt):
            return fmt
    asked = f"stencil format {prefer!r}" if prefer else "any of " + ", ".join(STENCIL_FORMATS)
    raise FormatError(f"{device_name} cannot use {asked} as a depth-stencil attachment")
