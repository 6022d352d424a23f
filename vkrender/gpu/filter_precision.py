"""Texture filtering precision on lavapipe: ask for its float sampling path.

llvmpipe (lavapipe's shader compiler) samples 8-bit UNORM textures with repeat or
clamp-to-edge wrapping on a fixed-point "AoS" path: the texel coordinate keeps 8 fractional
bits and each of the bilinear and mip lerps truncates to 8 bits. Against the Vulkan
specification's filtering formulas (tests/reference/sampler.py) that path is off by up to
1.3 LSB; the float path used for every other format and wrap mode stays within 0.001 LSB.
Measured on ``spheres-1080p-textured`` the float path costs nothing that shows (forward
215 → 219 ms, deferred within noise; its albedo maps are sRGB, which never took the 8-bit
path), so vkrender asks for it.

The switch is Mesa's ``GALLIVM_PERF=no_aos_sampling``, read once per process when the
driver's compiler starts, i.e. before the first lavapipe device is enumerated; `Device`
calls `prefer_float_filtering` before it creates its instance. A ``GALLIVM_PERF`` the user
has set is left as it is, and ``VKRENDER_FLOAT_FILTERING=0`` keeps the driver's default.
Other drivers ignore the variable.
"""

from __future__ import annotations

import os

ENV = "VKRENDER_FLOAT_FILTERING"
DRIVER_ENV = "GALLIVM_PERF"
FLOAT_PATH = "no_aos_sampling"


def wanted() -> bool:
    """Whether the environment allows the switch (``VKRENDER_FLOAT_FILTERING``, default on)."""
    return os.environ.get(ENV, "1").strip().lower() not in ("0", "false", "no", "off")


def prefer_float_filtering() -> bool:
    """Set ``GALLIVM_PERF=no_aos_sampling`` unless the user set ``GALLIVM_PERF`` or turned the
    switch off; True if the float path is what the variable now asks for."""
    if DRIVER_ENV not in os.environ and wanted():
        os.environ[DRIVER_ENV] = FLOAT_PATH
    return FLOAT_PATH in os.environ.get(DRIVER_ENV, "").split(",")
