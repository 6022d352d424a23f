"""The display colour every technique writes, and the background it clears to.

Display colour = tonemap(2^EV · L) in [0, 1] (`vkrender.tonemap`; the default curve,
``clamp``, is clamp(L, 0, 1)), sRGB-encoded by the shader when the target is a UNORM format
(``ENCODE_SRGB``, lib/color.glsl), else stored linear (float targets, or an _SRGB format
that the hardware encodes). The linear-radiance target holds L as shaded, before exposure.
`Display` holds these choices for one output; its specialisation constants go to every
pipeline that writes the display colour (lib/display.glsl).
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import tonemap as tone
from ..color import linear_to_srgb
from ..gpu.formats import FormatInfo
from ..options import Tonemap


def encodes_srgb(output: FormatInfo) -> bool:
    """True when the shader must encode sRGB itself: an integer, non-_SRGB output format."""
    return not output.srgb and output.dtype.kind == "u"


@dataclass(frozen=True)
class Display:
    """How radiance becomes the display colour of one output: encoded by the shader or
    not, the tone curve and the exposure (EV); ``transparent``: the background is alpha 0
    (straight alpha: where no surface is, every channel clears to 0, and surfaces write
    alpha 1, so a multisampled pixel's mean alpha is its coverage)."""

    encode_srgb: bool
    tonemap: Tonemap = "clamp"
    exposure: float = 0.0
    transparent: bool = False

    def __post_init__(self) -> None:
        tone.check(self.tonemap, self.exposure)

    @classmethod
    def of(
        cls,
        output: FormatInfo,
        tonemap: Tonemap = "clamp",
        exposure: float = 0.0,
        transparent: bool = False,
    ) -> Display:
        return cls(encodes_srgb(output), tonemap, float(exposure), transparent)

    def spec(self) -> dict[str, int | float]:
        """The specialisation constants of lib/display.glsl."""
        return {
            "ENCODE_SRGB": int(self.encode_srgb),
            "TONEMAP": tone.TONEMAPS[self.tonemap],
            "EXPOSURE_SCALE": 2.0**self.exposure,
        }

    def clears(
        self, background: tuple[float, float, float]
    ) -> dict[str, tuple[float, float, float, float]]:
        """RGBA clear values of the ``color`` (display) and ``linear`` targets for a
        background given as linear radiance: what a pixel that shows no surface holds
        (all zero with a transparent background)."""
        if self.transparent:
            return {"color": (0.0, 0.0, 0.0, 0.0), "linear": (0.0, 0.0, 0.0, 0.0)}
        r, g, b = (float(c) for c in background)
        shown = tone.apply((r, g, b), self.tonemap, self.exposure)
        if self.encode_srgb:
            shown = linear_to_srgb(shown)
        sr, sg, sb = (float(c) for c in shown)
        return {"color": (sr, sg, sb, 1.0), "linear": (r, g, b, 1.0)}
