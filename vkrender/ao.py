"""`AO`: the options of screen-space ambient occlusion (`vkrender.techniques.ambient_occlusion`).

``Renderer(..., ambient_occlusion=AO(method="gtao", radius=0.5))`` darkens the indirect
light (the ambient term and the environment's diffuse and specular light) by the visible
fraction of each surface point's hemisphere within ``radius`` (docs/ambient_occlusion.md);
direct lights are never touched. Checked here, when made, so a bad option fails before any
GPU work.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, get_args

from .errors import InputTypeError, OptionError
from .glsl_constants import glsl_ids

Method = Literal["ssao", "gtao"]
METHODS: tuple[str, ...] = get_args(Method)
_LIMITS = glsl_ids("lib/ao.glsl", "AO_")
MIN_SAMPLES, MAX_SAMPLES = _LIMITS["min_samples"], _LIMITS["max_samples"]
GTAO_SLICES = _LIMITS["gtao_slices"]  # GTAO's slices a pixel, each marched both ways
GTAO_SAMPLE_STEP = 2 * GTAO_SLICES  # GTAO's samples come in multiples of this


@dataclass(frozen=True)
class AO:
    """Screen-space ambient occlusion from the G-buffer's depth and normals.

    ``method``: ``"gtao"`` (horizon-based, cosine-weighted, Jimenez et al. 2016) or
    ``"ssao"`` (the classic normal-oriented hemisphere kernel); ``radius``: world units
    within which geometry occludes; ``samples``: depth taps a pixel, MIN_SAMPLES..
    MAX_SAMPLES (GTAO: a multiple of GTAO_SAMPLE_STEP, split over its slices and their two
    sides); ``intensity``: the visibility is raised to this power (1: as measured);
    ``multi_bounce``: apply GTAO's multi-bounce fit with the surface's albedo in the
    lighting (``frame.ao`` holds the visibility before it).
    """

    method: Method = "gtao"
    radius: float = 0.5
    samples: int = 16
    intensity: float = 1.0
    multi_bounce: bool = True

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise OptionError(
                f"ambient occlusion method {self.method!r} is unknown; choose one of "
                f"{', '.join(METHODS)}"
            )
        for name in ("radius", "intensity"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InputTypeError(f"AO {name} must be a number, got {type(value).__name__}")
            if not math.isfinite(value) or value <= 0:
                raise OptionError(f"AO {name} must be a finite number > 0, got {value!r}")
        if isinstance(self.samples, bool) or not isinstance(self.samples, int):
            raise InputTypeError(
                f"AO samples must be an integer, got {type(self.samples).__name__}"
            )
        if not MIN_SAMPLES <= self.samples <= MAX_SAMPLES:
            raise OptionError(
                f"AO samples={self.samples} is outside the range the shaders support "
                f"({MIN_SAMPLES}..{MAX_SAMPLES})"
            )
        if self.method == "gtao" and self.samples % GTAO_SAMPLE_STEP:
            raise OptionError(
                f"AO samples={self.samples}: GTAO takes a multiple of {GTAO_SAMPLE_STEP} "
                f"({GTAO_SLICES} slices a pixel, each marched both ways)"
            )

    @property
    def lighting_mode(self) -> int:
        """The lighting passes' AO constant (lib/gbuffer_read.glsl: AO_IMAGE, or
        AO_MULTI_BOUNCE)."""
        return _MODES["multi_bounce" if self.multi_bounce else "image"]


_MODES = glsl_ids("lib/gbuffer_read.glsl", "AO_")


def check_options(value: object) -> AO | None:
    """``value`` as the Renderer's AO option: None (off) or an `AO`."""
    if value is None or isinstance(value, AO):
        return value
    raise InputTypeError(
        f"ambient_occlusion must be a vkrender.AO or None, got {type(value).__name__}"
    )
