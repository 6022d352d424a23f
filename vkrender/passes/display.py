"""The display colour both techniques write, and the background they clear to.

Display colour = clamp(L, 0, 1), sRGB-encoded by the shader when the target is a UNORM
format (``ENCODE_SRGB``, lib/color.glsl), else stored linear (float targets, or an _SRGB
format that the hardware encodes). The linear-radiance target holds L unclamped.
"""

from __future__ import annotations

import numpy as np

from ..color import linear_to_srgb
from ..gpu.formats import FormatInfo


def encodes_srgb(output: FormatInfo) -> bool:
    """True when the shader must encode sRGB itself: an integer, non-_SRGB output format."""
    return not output.srgb and output.dtype.kind == "u"


def background_clears(
    background: tuple[float, float, float], output: FormatInfo
) -> dict[str, tuple[float, float, float, float]]:
    """RGBA clear values of the ``color`` (display) and ``linear`` targets for a background
    given as linear radiance: what a pixel that shows no surface holds."""
    r, g, b = (float(c) for c in background)
    shown = np.clip((r, g, b), 0.0, 1.0)
    if encodes_srgb(output):
        shown = linear_to_srgb(shown)
    sr, sg, sb = (float(c) for c in shown)
    return {"color": (sr, sg, sb, 1.0), "linear": (r, g, b, 1.0)}
