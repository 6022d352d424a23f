"""Every GLSL stage has SPIR-V that is newer than the stage and all its includes."""

from __future__ import annotations

from vkrender.gpu import shaders

STAGE_SUFFIXES = (".vert", ".frag", ".geom", ".comp")


def stages() -> list[str]:
    return sorted(p.name for p in shaders.GLSL_DIR.iterdir() if p.suffix in STAGE_SUFFIXES)


def test_every_stage_is_built_and_fresh():
    names = stages()
    assert "forward.vert" in names and "forward.frag" in names
    for name in names:
        spv = shaders.SPIRV_DIR / f"{name}.spv"
        assert spv.is_file(), f"{spv} missing: run 'make shaders'"
        assert shaders._depfile_sources(spv), f"{spv} has no depfile"
        stale = shaders.stale_sources(name)
        assert not stale, f"{spv} is older than {stale}: run 'make shaders'"


def test_includes_are_tracked():
    deps = {p.name for p in shaders._depfile_sources(shaders.SPIRV_DIR / "forward.frag.spv")}
    assert {"forward.frag", "shading.glsl", "brdf.glsl", "color.glsl"} <= deps
