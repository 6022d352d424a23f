"""Samplers: filtering, mipmapping and wrapping, the Vulkan side of OpenGL's texture
parameters. The settings are any `SamplerSettings` (such as the scene's pure-data
`vkrender.scene.texture.Sampler`, which this layer does not import); this module
makes the VkSampler and checks what the device must support."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from ..errors import FormatError
from ..options import FILTERS, MIPMAP_MODES, WRAP_MODES
from ._vk import vk
from .device import Device


class SamplerSettings(Protocol):
    """What a VkSampler is made from (`vkrender.scene.texture.Sampler` is one)."""

    @property
    def mag(self) -> str: ...
    @property
    def min(self) -> str: ...
    @property
    def mipmap(self) -> str: ...
    @property
    def wrap_u(self) -> str: ...
    @property
    def wrap_v(self) -> str: ...
    @property
    def anisotropy(self) -> float: ...
    @property
    def lod_bias(self) -> float: ...
    @property
    def border(self) -> tuple[float, float, float, float]: ...


@dataclass(frozen=True)
class _Shorthand:
    """A filter name's sampler: that filter, no mipmaps, clamped to the edge."""

    mag: str
    min: str
    mipmap: str = "none"
    wrap_u: str = "clamp_to_edge"
    wrap_v: str = "clamp_to_edge"
    anisotropy: float = 1.0
    lod_bias: float = 0.0
    border: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)


VK_FILTERS = {"nearest": vk.VK_FILTER_NEAREST, "linear": vk.VK_FILTER_LINEAR}
VK_MIPMAP = {
    "none": vk.VK_SAMPLER_MIPMAP_MODE_NEAREST,
    "nearest": vk.VK_SAMPLER_MIPMAP_MODE_NEAREST,
    "linear": vk.VK_SAMPLER_MIPMAP_MODE_LINEAR,
}
VK_WRAPS = {
    "repeat": vk.VK_SAMPLER_ADDRESS_MODE_REPEAT,
    "mirrored_repeat": vk.VK_SAMPLER_ADDRESS_MODE_MIRRORED_REPEAT,
    "clamp_to_edge": vk.VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE,
    "clamp_to_border": vk.VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_BORDER,
    "mirror_clamp_to_edge": vk.VK_SAMPLER_ADDRESS_MODE_MIRROR_CLAMP_TO_EDGE,
}
assert set(VK_FILTERS) == set(FILTERS)
assert set(VK_MIPMAP) == set(MIPMAP_MODES) and set(VK_WRAPS) == set(WRAP_MODES)
# Vulkan's built-in border colours; any other needs VK_EXT_custom_border_color.
_BORDERS = {
    (0.0, 0.0, 0.0, 0.0): vk.VK_BORDER_COLOR_FLOAT_TRANSPARENT_BLACK,
    (0.0, 0.0, 0.0, 1.0): vk.VK_BORDER_COLOR_FLOAT_OPAQUE_BLACK,
    (1.0, 1.0, 1.0, 1.0): vk.VK_BORDER_COLOR_FLOAT_OPAQUE_WHITE,
}
_CUSTOM_BORDER = 1000287003  # VK_BORDER_COLOR_FLOAT_CUSTOM_EXT
# mipmap "none": the spec's way to sample level 0 only (maxLod 0.25, mipmapMode nearest).
_LEVEL_ZERO_MAX_LOD = 0.25
_ALL_LEVELS = 1000.0  # VK_LOD_CLAMP_NONE


class Sampler:
    """A VkSampler. ``settings``: a `vkrender.Sampler`, or a filter name as shorthand for
    that filter, no mipmaps and ``clamp_to_edge`` (what the passes' G-buffer reads use)."""

    def __init__(self, device: Device, settings: SamplerSettings | str = "nearest") -> None:
        device.check_open()
        if isinstance(settings, str):
            settings = _Shorthand(mag=settings, min=settings)
        s = self.settings = settings
        self.device = device
        self.handle = None
        wraps = (s.wrap_u, s.wrap_v)
        if "mirror_clamp_to_edge" in wraps and not device.features["samplerMirrorClampToEdge"]:
            raise FormatError(
                f"sampler wrap mode mirror_clamp_to_edge needs the feature "
                f"samplerMirrorClampToEdge, which {device.info.name} lacks"
            )
        if s.anisotropy > 1.0 and not device.features["samplerAnisotropy"]:
            raise FormatError(
                f"sampler anisotropy {s.anisotropy} needs the feature samplerAnisotropy, "
                f"which {device.info.name} lacks; use anisotropy=1"
            )
        max_aniso = float(device.limits.maxSamplerAnisotropy)
        if s.anisotropy > max_aniso:
            raise ValueError(
                f"sampler anisotropy {s.anisotropy} exceeds {device.info.name}'s "
                f"maxSamplerAnisotropy {max_aniso:g}"
            )
        border = _BORDERS.get(s.border)
        custom = None
        if border is None and "clamp_to_border" in wraps:
            if not device.features["customBorderColor"]:
                raise FormatError(
                    f"sampler border {s.border} is not one of Vulkan's built-in colours "
                    f"and {device.info.name} lacks VK_EXT_custom_border_color"
                )
            border = _CUSTOM_BORDER
            custom = vk.VkSamplerCustomBorderColorCreateInfoEXT(
                customBorderColor=vk.VkClearColorValue(float32=list(s.border)),
                format=vk.VK_FORMAT_UNDEFINED,
            )
        info = vk.VkSamplerCreateInfo(
            pNext=custom,
            magFilter=VK_FILTERS[s.mag],
            minFilter=VK_FILTERS[s.min],
            mipmapMode=VK_MIPMAP[s.mipmap],
            addressModeU=VK_WRAPS[s.wrap_u],
            addressModeV=VK_WRAPS[s.wrap_v],
            addressModeW=VK_WRAPS[s.wrap_u],
            mipLodBias=s.lod_bias,
            anisotropyEnable=s.anisotropy > 1.0,
            maxAnisotropy=s.anisotropy,
            minLod=0.0,
            maxLod=_LEVEL_ZERO_MAX_LOD if s.mipmap == "none" else _ALL_LEVELS,
            borderColor=vk.VK_BORDER_COLOR_FLOAT_TRANSPARENT_BLACK if border is None else border,
        )
        self.handle = vk.vkCreateSampler(device.device, info, None)
        del info, custom

    def close(self) -> None:
        if self.handle is not None:
            vk.vkDestroySampler(self.device.device, self.handle, None)
            self.handle = None

    def __enter__(self) -> Sampler:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
