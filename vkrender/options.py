"""Every option's vocabulary, declared once, and `RenderOptions`: what a frame is rendered
with.

The `Literal` types are the choices a user may name; the tuples beside them are the same
choices as values (for argparse, scene files, job files and error messages), derived with
``get_args`` so the two never drift. Ids the shaders need are read from the GLSL that
declares them (`vkrender.glsl_constants`) and checked against these names where they are
used. Pure data: no Vulkan.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Literal, get_args

Technique = Literal["forward", "deferred"]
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
WrapMode = Literal[
    "repeat", "mirrored_repeat", "clamp_to_edge", "clamp_to_border", "mirror_clamp_to_edge"
]

TECHNIQUES: tuple[Technique, ...] = get_args(Technique)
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
    ``occlusion_culling``: two-phase culling of the forward pass.
    """

    technique: Technique = "forward"
    shading: Shading = "phong"
    culling: Culling = "tiled"
    readback: ReadbackMode = True
    bake_lights: bool = True
    depth_pyramid: bool | PyramidMethod = False
    occlusion_culling: bool = False

    def __post_init__(self) -> None:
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
