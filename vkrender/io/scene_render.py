"""The [render] table of a scene file (`vkrender.io.scene_file`): how the scene asks to be
rendered, as the `RenderOptions` and `RendererSettings` of `vkrender.options`, checked by
those classes so that a scene file, `Renderer.prepare` and a batch job file refuse the
same values with the same words.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..options import (
    AoMethod,
    Background,
    Culling,
    OutputFormat,
    PyramidMethod,
    RendererSettings,
    RenderOptions,
    SampleCount,
    Shading,
    Technique,
    Tonemap,
)


@dataclass
class RenderTable:
    """How the scene is rendered: the `RenderOptions` (but ``readback`` and ``aovs``, what
    the caller reads back) and the `RendererSettings` (``size`` = [width, height])."""

    technique: Technique | None = None
    shading: Shading | None = None
    culling: Culling = "tiled"
    bake_lights: bool = True
    depth_pyramid: bool | PyramidMethod = False
    occlusion_culling: bool = False
    size: list[int] | None = None
    output_format: OutputFormat = "rgba8"
    tonemap: Tonemap = "clamp"
    exposure: float = 0.0
    msaa: SampleCount = 1
    background: Background = "scene"
    ambient_occlusion: AoMethod | None = None


def render_table(
    table: RenderTable | None,
    technique: Technique | None,
    shading: Shading | None,
    fail: Any,
) -> tuple[RenderOptions, RendererSettings]:
    """The [render] ``table`` (and the top-level ``technique`` and ``shading`` a file may
    give instead) as options and renderer settings, checked together; ``fail(problem)``
    makes the error naming the file."""
    r = table or RenderTable()
    for key, value in (("technique", technique), ("shading", shading)):
        if value is not None and getattr(r, key) is not None:
            raise fail(f"{key}: given at the top level and in [render]; keep one")
    if r.size is not None and len(r.size) != 2:
        raise fail(f"render.size: expected [width, height], got {r.size!r}")
    size = {} if r.size is None else {"width": r.size[0], "height": r.size[1]}
    try:
        options = RenderOptions(
            technique=technique or r.technique or RenderOptions.technique,
            shading=shading or r.shading or RenderOptions.shading,
            culling=r.culling,
            bake_lights=r.bake_lights,
            depth_pyramid=r.depth_pyramid,
            occlusion_culling=r.occlusion_culling,
        )
        settings = RendererSettings(
            **size,
            output_format=r.output_format,
            tonemap=r.tonemap,
            exposure=r.exposure,
            msaa=r.msaa,
            background=r.background,
            ambient_occlusion=r.ambient_occlusion,
        )
    except ValueError as exc:
        raise fail(f"render: {exc}") from None
    if settings.ambient_occlusion is not None and options.technique != "deferred":
        raise fail(
            f"render.ambient_occlusion = {settings.ambient_occlusion!r} needs technique "
            f"'deferred' (AO reads the G-buffer's normals; {options.technique!r} frames shade "
            "before any normal target exists)"
        )
    if settings.msaa > 1 and options.technique != "forward":
        raise fail(
            f"render.msaa = {settings.msaa} anti-aliases the forward technique only; "
            f"technique {options.technique!r} cannot be multisampled"
        )
    return options, settings
