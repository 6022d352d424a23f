"""Samplers: filtering and wrapping, the Vulkan side of OpenGL's texture parameters."""

from __future__ import annotations

from ._vk import vk
from .device import Device

FILTERS = {"nearest": vk.VK_FILTER_NEAREST, "linear": vk.VK_FILTER_LINEAR}
WRAPS = {
    "clamp": vk.VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE,
    "repeat": vk.VK_SAMPLER_ADDRESS_MODE_REPEAT,
    "mirror": vk.VK_SAMPLER_ADDRESS_MODE_MIRRORED_REPEAT,
}


class Sampler:
    """A VkSampler: ``filter`` nearest/linear, ``wrap_u``/``wrap_v`` clamp/repeat/mirror,
    ``mipmaps`` linear mip interpolation up to ``max_lod``."""

    def __init__(
        self,
        device: Device,
        filter: str = "nearest",
        wrap_u: str = "clamp",
        wrap_v: str | None = None,
        mipmaps: bool = False,
        max_lod: float = 0.0,
    ) -> None:
        device.check_open()
        for what, value, table in (
            ("filter", filter, FILTERS),
            ("wrap_u", wrap_u, WRAPS),
            ("wrap_v", wrap_v or wrap_u, WRAPS),
        ):
            if value not in table:
                raise ValueError(
                    f"sampler {what} {value!r} unknown; choose one of {', '.join(table)}"
                )
        self.device = device
        f = FILTERS[filter]
        self.handle = vk.vkCreateSampler(
            device.device,
            vk.VkSamplerCreateInfo(
                magFilter=f,
                minFilter=f,
                mipmapMode=(
                    vk.VK_SAMPLER_MIPMAP_MODE_LINEAR
                    if mipmaps
                    else vk.VK_SAMPLER_MIPMAP_MODE_NEAREST
                ),
                addressModeU=WRAPS[wrap_u],
                addressModeV=WRAPS[wrap_v or wrap_u],
                addressModeW=WRAPS[wrap_u],
                maxLod=max_lod if mipmaps else 0.0,
                borderColor=vk.VK_BORDER_COLOR_FLOAT_TRANSPARENT_BLACK,
            ),
            None,
        )

    def close(self) -> None:
        if self.handle is not None:
            vk.vkDestroySampler(self.device.device, self.handle, None)
            self.handle = None
