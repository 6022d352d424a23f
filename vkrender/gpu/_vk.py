"""Imports the `vulkan` bindings and turns a missing loader into a clear NoDeviceError."""

from __future__ import annotations

from ..errors import NoDeviceError

try:
    import vulkan as vk
except OSError as exc:  # the bindings dlopen libvulkan.so.1 at import time
    raise NoDeviceError(
        "cannot load the Vulkan loader libvulkan.so.1: install the Debian packages "
        "libvulkan1 and mesa-vulkan-drivers (lavapipe, the CPU Vulkan driver)"
    ) from exc

ffi = vk.ffi
API_VERSION = vk.VK_MAKE_VERSION(1, 3, 0)
# Core bits the bindings lack (promoted from extensions); values from the Vulkan headers.
FORMAT_FEATURE_TRANSFER_SRC_BIT = 0x00004000

__all__ = ["vk", "ffi", "API_VERSION", "FORMAT_FEATURE_TRANSFER_SRC_BIT"]
