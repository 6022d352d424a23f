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

from .errors import InputTypeError, OptionError
from .glsl_constants import glsl_ids
from .options import AO_METHODS, AoMethod

Method = AoMethod
METHODS: tuple[AoMethod, ...] = AO_METHODS
_LIMITS = glsl_ids("lib/ao.glsl", "AO_")
MIN_SAMPLES, MAX_SAMPLES = _LIMITS["min_samples"], _LIMITS["max_samples"]
GTAO_SLICES = _LIMITS["gtao_slices"]  # GTAO's slices a pixel, each marched both ways
GTAO_SAMPLE_STEP = 2 * GTAO_SLICES  # GTAO's samples come in multiples of this
MAX_DOWNSAMPLE = _LIMITS["max_downsample"]
DOWNSAMPLES = tuple(f for f in (1, 2, 4, 8) if f <= MAX_DOWNSAMPLE)
# downsample=None picks the largest divisor that leaves the AO images this many rows: the
# radius then spans enough of their pixels for the accuracy measured at 160×90-320×180.
AUTO_MIN_ROWS = 270


@dataclass(frozen=True)
class AO:
    """Screen-space ambient occlusion from the G-buffer's depth and normals.

    ``method``: ``"gtao"`` (horizon-based, cosine-weighted, Jimenez et al. 2016) or
    ``"ssao"`` (the classic normal-oriented hemisphere kernel); ``radius``: world units
    within which geometry occludes; ``samples``: depth taps a pixel, MIN_SAMPLES..
    MAX_SAMPLES (GTAO: a multiple of GTAO_SAMPLE_STEP, split over its slices and their two
    sides; 8 by default: 12 measured the same accuracy against ray-cast AO, within 0.006 of
    correlation on the test scenes, for ~1 ms more a 1080p frame); ``intensity``: the
    visibility is raised to this power (1: as measured); ``multi_bounce``: apply GTAO's
    multi-bounce fit with the surface's albedo in the lighting (``frame.ao`` holds the
    visibility before it); ``downsample``: the method and its blur run at 1/downsample of
    the frame's width and height (one of DOWNSAMPLES) and a depth-aware upsample brings the
    result to the frame's; None: the largest that leaves at least AUTO_MIN_ROWS rows (1 up
    to 539 rows, 2 up to 1079, 4 from 1080p).
    """

    method: Method = "gtao"
    radius: float = 0.5
    samples: int = 8
    intensity: float = 1.0
    multi_bounce: bool = True
    downsample: int | None = None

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

        if self.downsample is not None and (
            isinstance(self.downsample, bool) or self.downsample not in DOWNSAMPLES
        ):
            raise OptionError(
                f"AO downsample={self.downsample!r} is not one the passes support: choose "
                f"one of {', '.join(map(str, DOWNSAMPLES))}, or None to pick by the frame's "
                "height"
            )

    def divisor(self, height: int) -> int:
        """The resolution divisor of the AO passes for frames ``height`` rows high."""
        if self.downsample is not None:
            return self.downsample
        return max(f for f in DOWNSAMPLES if f == 1 or height // f >= AUTO_MIN_ROWS)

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
