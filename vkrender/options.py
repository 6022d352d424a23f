"""Every option's vocabulary, declared once; `RenderOptions`, what a frame is rendered
with, and `RendererSettings`, what the `Renderer` that renders it is made with.

The `Literal` types are the choices a user may name; the tuples beside them are the same
choices as values (for argparse, scene files, job files and error messages), derived with
``get_args`` so the two never drift. Ids the shaders need are read from the GLSL that
declares them (`vkrender.glsl_constants`) and checked against these names where they are
used. Pure data: no Vulkan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from numbers import Integral
from typing import Literal, get_args

Technique = Literal["forward", "deferred", "path"]
RasterTechnique = Literal["forward", "deferred"]  # the techniques that rasterise
Shading = Literal["flat", "gouraud", "phong"]
Culling = Literal["tiled", "none"]
PyramidMethod = Literal["levels", "single"]
CubeMethod = Literal["vertex", "geometry", "multiview", "six_passes"]
OutputFormat = Literal["rgba8", "rgba8_srgb", "rgba16", "rgb565", "rgba16f", "rgba32f"]
Tonemap = Literal["clamp", "reinhard", "aces"]
SampleCount = Literal[1, 2, 4, 8, 16, 32, 64]
ReadbackMode = Literal[True, False, "color"]
Filter = Literal["nearest", "linear"]
MipmapMode = Literal["none", "nearest", "linear"]
PoseConvention = Literal["opencv", "opengl"]
AOV = Literal["z_depth", "normals", "instance_ids", "alpha"]
Background = Literal["scene", "transparent"]
AoMethod = Literal["ssao", "gtao"]
WrapMode = Literal[
    "repeat", "mirrored_repeat", "clamp_to_edge", "clamp_to_border", "mirror_clamp_to_edge"
]

TECHNIQUES: tuple[Technique, ...] = get_args(Technique)
RASTER_TECHNIQUES: tuple[RasterTechnique, ...] = get_args(RasterTechnique)
SHADING_MODES: tuple[Shading, ...] = get_args(Shading)
CULLING_MODES: tuple[Culling, ...] = get_args(Culling)
PYRAMID_METHODS: tuple[PyramidMethod, ...] = get_args(PyramidMethod)
CUBE_METHODS: tuple[CubeMethod, ...] = get_args(CubeMethod)
OUTPUT_FORMATS: tuple[OutputFormat, ...] = get_args(OutputFormat)
TONEMAPS: tuple[Tonemap, ...] = get_args(Tonemap)
SAMPLE_COUNTS: tuple[SampleCount, ...] = get_args(SampleCount)
FILTERS: tuple[Filter, ...] = get_args(Filter)
MIPMAP_MODES: tuple[MipmapMode, ...] = get_args(MipmapMode)
WRAP_MODES: tuple[WrapMode, ...] = get_args(WrapMode)
POSE_CONVENTIONS: tuple[PoseConvention, ...] = get_args(PoseConvention)
AOVS: tuple[AOV, ...] = get_args(AOV)
BACKGROUNDS: tuple[Background, ...] = get_args(Background)
AO_METHODS: tuple[AoMethod, ...] = get_args(AoMethod)
# The output formats the deferred lighting can write: it stores its colour as a storage
# image, and sRGB and packed 5-6-5 formats have no storage support (none on lavapipe).
DEFERRED_OUTPUT_FORMATS: tuple[OutputFormat, ...] = ("rgba8", "rgba16", "rgba16f", "rgba32f")

MAX_EXPOSURE_EV = 32.0
"""The largest exposure, in stops either way: 2^±32 stays a normal float32 factor for any
accepted radiance."""


MAX_SAMPLES_PER_RUN = 4096
"""Most path-tracing samples a pixel one run of a prepared path frame adds."""
MAX_BOUNCES = 1024
PATH_RANGES = {
    "samples": (1, MAX_SAMPLES_PER_RUN),
    "bounces": (1, MAX_BOUNCES),
    "seed": (0, 2**32 - 1),
}
"""The path-tracing options' ranges, inclusive."""


def check_choice(value: object, choices: tuple[object, ...], what: str) -> None:
    """ValueError naming ``what``, the bad value and the choices, unless ``value`` is one."""
    if isinstance(value, bool) and not any(isinstance(c, bool) for c in choices):
        ok = False
    else:
        try:
            ok = value in choices
        except TypeError:
            ok = False
    if not ok:
        raise ValueError(f"unknown {what} {value!r}; choose one of {', '.join(map(str, choices))}")


@dataclass(frozen=True)
class RenderOptions:
    """How one frame is rendered: what `Renderer.prepare` and `render` take as keywords,
    what a scene file's ``[render]`` table and a job file produce.

    ``technique``: ``forward`` or ``deferred``; ``shading``: ``flat``, ``gouraud`` or
    ``phong`` (forward; deferred lights every pixel, ``phong``); ``culling``: deferred
    light culling, ``tiled`` (ranged lights culled per tile) or ``none``; ``readback``:
    True copies every output to the host, ``"color"`` only the display colour, False
    nothing; ``bake_lights``: compile up to 32 lights into the pipelines;
    ``depth_pyramid``: False, True (the default method) or a method name;
    ``occlusion_culling``: two-phase culling of the forward pass; ``aovs``: the per-pixel
    outputs beside the colour (`vkrender.techniques.aovs`: ``z_depth``, ``normals``,
    ``instance_ids``, ``alpha``), each read back only when named. ``technique="path"``
    path-traces the scene (`vkrender.techniques.path_tracing`): each run adds ``samples``
    samples a pixel (1..MAX_SAMPLES_PER_RUN) with paths of up to ``bounces`` bounces (1:
    direct light only) from random streams keyed by ``seed`` (0..2³²−1); the other
    techniques ignore these three.
    """

    technique: Technique = "forward"
    shading: Shading = "phong"
    culling: Culling = "tiled"
    readback: ReadbackMode = True
    bake_lights: bool = True
    depth_pyramid: bool | PyramidMethod = False
    occlusion_culling: bool = False
    aovs: tuple[AOV, ...] = ()
    samples: int = 16
    bounces: int = 8
    seed: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.aovs, str) or not isinstance(self.aovs, (tuple, list)):
            raise ValueError(f"aovs must be a sequence of AOV names, got {self.aovs!r}")
        for aov in self.aovs:
            check_choice(aov, AOVS, "AOV")
        # One order, no repeats: the same outputs give the same prepared frame.
        object.__setattr__(self, "aovs", tuple(a for a in AOVS if a in self.aovs))
        if self.aovs and self.readback is False:
            raise ValueError(
                f"aovs {', '.join(self.aovs)} are read back to the host; readback=False reads "
                "nothing back (use readback=True or 'color')"
            )
        check_choice(self.technique, TECHNIQUES, "technique")
        check_choice(self.shading, SHADING_MODES, "shading mode")
        check_choice(self.culling, CULLING_MODES, "light culling")
        if self.readback not in (True, False, "color") or (
            not isinstance(self.readback, bool) and self.readback != "color"
        ):
            raise ValueError(f"readback must be True, False or 'color', got {self.readback!r}")
        if not isinstance(self.depth_pyramid, bool):
            check_choice(self.depth_pyramid, PYRAMID_METHODS, "depth pyramid method")
        for name in ("bake_lights", "occlusion_culling"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if self.technique == "deferred" and self.shading != "phong":
            raise ValueError(
                f"deferred shading lights every pixel; shading={self.shading!r} "
                "exists only with technique='forward'"
            )
        if self.occlusion_culling and self.technique != "forward":
            raise ValueError(
                f"occlusion_culling draws the forward pass in two phases; technique "
                f"{self.technique!r} has no culled variant (use technique='forward')"
            )
        self._check_path()

    def _check_path(self) -> None:
        """The path-tracing options: integers in their PATH_RANGES, and no depth pyramid of
        a path frame."""
        for name, (lo, hi) in PATH_RANGES.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, Integral):
                raise ValueError(f"path tracing {name} must be an integer, got {value!r}")
            if not lo <= int(value) <= hi:
                raise ValueError(f"path tracing {name} must be in {lo}..{hi}, got {value!r}")
            object.__setattr__(self, name, int(value))
        if self.technique == "path" and self.aovs:
            raise ValueError(
                f"technique 'path' writes colour and linear radiance only; aovs "
                f"{', '.join(self.aovs)} exist with technique='forward' or 'deferred'"
            )
        if self.technique == "path" and self.depth_pyramid is not False:
            raise ValueError(
                "technique 'path' writes no depth image: depth_pyramid exists only with "
                "technique='forward' or 'deferred'"
            )

    @property
    def full_readback(self) -> bool:
        """Every output (linear radiance, depth, G-buffer) comes back, not only colour."""
        return self.readback is True

    def with_(self, **changes: object) -> RenderOptions:
        """A copy with ``changes`` applied (and checked)."""
        names = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise TypeError(f"unknown render option(s) {', '.join(unknown)}")
        return replace(self, **changes)  # type: ignore[arg-type]


@dataclass(frozen=True)
class RendererSettings:
    """What one `Renderer` is made with: the frame size, ``output_format``, ``tonemap``,
    ``exposure`` (EV), ``msaa`` samples per pixel, ``background`` and
    ``ambient_occlusion`` (the method of `vkrender.AO` at its defaults, or None: off;
    documented on `Renderer`). Frames of equal settings can share a renderer (a batch worker
    keeps one per settings)."""

    width: int = 1280
    height: int = 720
    output_format: OutputFormat = "rgba8"
    tonemap: Tonemap = "clamp"
    exposure: float = 0.0
    msaa: SampleCount = 1
    background: Background = "scene"
    ambient_occlusion: AoMethod | None = None

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 < value <= 16384:
                raise ValueError(f"{name} must be an integer in 1..16384, got {value!r}")
        check_choice(self.output_format, OUTPUT_FORMATS, "output format")
        check_choice(self.tonemap, TONEMAPS, "tonemap")
        check_choice(self.msaa, SAMPLE_COUNTS, "msaa sample count")
        check_choice(self.background, BACKGROUNDS, "background")
        if self.ambient_occlusion is not None:
            check_choice(self.ambient_occlusion, AO_METHODS, "ambient occlusion method")
        if self.background == "transparent" and self.output_format == "rgb565":
            raise ValueError('background = "transparent" needs an alpha channel; rgb565 has none')
        exposure = self.exposure
        if isinstance(exposure, bool) or not isinstance(exposure, (int, float)):
            raise ValueError(f"exposure must be a number of stops, got {exposure!r}")
        if not (math.isfinite(exposure) and abs(exposure) <= MAX_EXPOSURE_EV):
            raise ValueError(
                f"exposure must be a finite EV in ±{MAX_EXPOSURE_EV:g}, got {exposure!r}"
            )
        object.__setattr__(self, "exposure", float(exposure))

    def with_(self, **changes: object) -> RendererSettings:
        """A copy with ``changes`` applied (and checked)."""
        names = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise TypeError(f"unknown renderer setting(s) {', '.join(unknown)}")
        return replace(self, **changes)  # type: ignore[arg-type]
