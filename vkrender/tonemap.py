"""Tone mapping and exposure: scene radiance → display values in [0, 1] (numpy twin).

The shaders apply it in ``glsl/lib/tonemap.glsl`` just before the sRGB encode of the display
colour; this module gives the same curves on the host, for the background clear values
(`vkrender.techniques.display`) and for users who post-process a frame's linear radiance.
The frame's ``linear`` image is the radiance before exposure and tone mapping.

x = 2^EV · L, then per channel:
- ``clamp`` (default): min(max(x, 0), 1), today's behaviour: radiance above 1 saturates;
- ``reinhard``: x / (1 + x) (Reinhard, Stark, Shirley, Ferwerda 2002, "Photographic Tone
  Reproduction for Digital Images", eq. 3);
- ``aces``: x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), clamped to [0, 1]
  (K. Narkowicz 2015, "ACES Filmic Tone Mapping Curve", a fit of the ACES reference
  rendering and output transforms for an sRGB display).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from .glsl_constants import checked_ids
from .options import MAX_EXPOSURE_EV, Tonemap
from .options import TONEMAPS as TONEMAP_NAMES

TONEMAPS: dict[str, int] = checked_ids(
    "lib/tonemap.glsl", "TONEMAP_", TONEMAP_NAMES, "tone maps (vkrender.options.Tonemap)"
)


def check(tonemap: str, exposure: float) -> tuple[Tonemap, float]:
    """``(tonemap, exposure)`` validated: a curve name of `TONEMAPS` and a finite EV."""
    if tonemap not in TONEMAPS:
        raise ValueError(f"tonemap must be one of {', '.join(TONEMAPS)}, got {tonemap!r}")
    ev = float(exposure)
    if not (math.isfinite(ev) and abs(ev) <= MAX_EXPOSURE_EV):
        raise ValueError(f"exposure must be a finite EV in ±{MAX_EXPOSURE_EV:g}, got {exposure!r}")
    return tonemap, ev  # type: ignore[return-value]  # one of TONEMAPS, checked above


def apply(radiance: ArrayLike, tonemap: Tonemap = "clamp", exposure: float = 0.0) -> np.ndarray:
    """Display values in [0, 1] of linear ``radiance`` (any shape) exposed by ``exposure``
    EV and mapped by ``tonemap``."""
    tonemap, ev = check(tonemap, exposure)
    x = np.maximum(np.asarray(radiance, dtype=np.float64) * 2.0**ev, 0.0)
    if tonemap == "reinhard":
        return x / (1.0 + x)
    if tonemap == "aces":
        return np.clip(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)
    return np.minimum(x, 1.0)
