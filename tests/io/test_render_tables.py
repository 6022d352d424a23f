"""One vocabulary: a scene file's [render] table and a batch job file both produce the
`RenderOptions` and `RendererSettings` a frame is rendered with, checked by the same
`Literal` vocabularies (vkrender.options) that the shaders' ids are checked against."""

from __future__ import annotations

from pathlib import Path

import pytest

from vkrender import options as opts
from vkrender.batch import JobFileError, jobs
from vkrender.errors import SceneFileError
from vkrender.glsl_constants import checked_ids, glsl_ids
from vkrender.io import scene_file
from vkrender.options import RendererSettings, RenderOptions

BASE = """
[[objects]]
shape = "sphere"
"""


def load(text: str) -> scene_file.SceneFile:
    return scene_file.loads(text + BASE, "scene.toml")


# -- scene files ------------------------------------------------------------------------------
def test_a_render_table_gives_options_and_settings() -> None:
    loaded = load(
        """
        [render]
        technique = "deferred"
        culling = "none"
        depth_pyramid = "single"
        size = [320, 200]
        output_format = "rgba16f"
        tonemap = "aces"
        exposure = -1.5
        """
    )
    assert loaded.options == RenderOptions(
        technique="deferred", culling="none", depth_pyramid="single"
    )
    assert loaded.settings == RendererSettings(320, 200, "rgba16f", "aces", -1.5, 1)
    assert (loaded.technique, loaded.shading) == ("deferred", "phong")


def test_without_a_render_table_the_defaults_and_top_level_keys_hold() -> None:
    assert load("").options == RenderOptions()
    assert load("").settings == RendererSettings()
    loaded = load('technique = "forward"\nshading = "flat"\n[render]\nmsaa = 4\n')
    assert loaded.options == RenderOptions(shading="flat")
    assert loaded.settings == RendererSettings(msaa=4)


def test_a_render_table_asks_for_ambient_occlusion_in_deferred_frames() -> None:
    loaded = load('[render]\ntechnique = "deferred"\nambient_occlusion = "ssao"\n')
    assert loaded.settings == RendererSettings(ambient_occlusion="ssao")


@pytest.mark.parametrize(
    "text, problem",
    [
        ('[render]\ntonemap = "filmic"', "render.tonemap: expected one of clamp, reinhard, aces"),
        ("[render]\nmsaa = 3", "render.msaa: expected one of 1, 2, 4, 8, 16, 32, 64, got 3"),
        ("[render]\nmsaa = true", "render.msaa: expected one of 1, 2, 4"),
        ('[render]\noutput_format = "rgb8"', "render.output_format: expected one of rgba8,"),
        ('[render]\ndepth_pyramid = "spd"', "render.depth_pyramid: expected true or false or"),
        ("[render]\nsize = [64]", "render.size: expected [width, height], got [64]"),
        ("[render]\nsize = [0, 64]", "render: width must be an integer in 1..16384, got 0"),
        ('[render]\nculling = "all"', "render.culling: expected one of tiled, none"),
        (
            'technique = "forward"\n[render]\ntechnique = "deferred"',
            "technique: given at the top level and in [render]; keep one",
        ),
        (
            '[render]\ntechnique = "deferred"\nshading = "flat"',
            "render: deferred shading lights every pixel; shading='flat'",
        ),
        (
            '[render]\ntechnique = "deferred"\nmsaa = 4',
            "render.msaa = 4 anti-aliases the forward technique only",
        ),
        ("[render]\nreadback = false", "render.readback: unknown key"),
        (
            '[render]\nambient_occlusion = "hbao"',
            "render.ambient_occlusion: expected one of ssao, gtao",
        ),
        (
            '[render]\nambient_occlusion = "gtao"',
            "render.ambient_occlusion = 'gtao' needs technique 'deferred'",
        ),
    ],
)
def test_a_bad_render_table_names_the_key(text: str, problem: str) -> None:
    with pytest.raises(SceneFileError) as err:
        load(text)
    assert str(err.value).startswith("scene.toml")
    assert problem in str(err.value)


# -- job files --------------------------------------------------------------------------------
def test_a_job_file_gives_each_shot_its_options_and_settings(tmp_path: Path) -> None:
    path = tmp_path / "job.toml"
    path.write_text(
        'scenes = ["default"]\nsize = [[64, 48], [32, 32]]\ntechnique = ["forward", "deferred"]\n'
        'format = ["png", "exr"]\nculling = "none"\ntonemap = "reinhard"\nexposure = 1.0\n'
    )
    job = jobs.load(path)
    got = {(s.settings, s.options) for s in job.shots}
    want = {
        (
            RendererSettings(w, h, "rgba8", "reinhard", 1.0, 1),
            RenderOptions(technique=t, culling="none", readback=True),  # exr: linear image
        )
        for w, h in ((64, 48), (32, 32))
        for t in ("forward", "deferred")
    }
    assert got == want
    assert jobs.Settings is RendererSettings


def test_a_bad_job_choice_names_the_key(tmp_path: Path) -> None:
    path = tmp_path / "job.toml"
    for text, problem in (
        ('technique = ["forward", "raytraced"]', "technique: expected one of forward, deferred"),
        ('tonemap = "filmic"', "tonemap: expected one of clamp, reinhard, aces"),
        ("exposure = nan", "exposure: expected a number"),
        ('culling = "some"', "culling: expected one of tiled, none"),
    ):
        path.write_text(f'scenes = ["default"]\n{text}\n')
        with pytest.raises(JobFileError, match=problem):
            jobs.load(path)


# -- the vocabularies and the GLSL ------------------------------------------------------------
def test_every_vocabulary_with_glsl_ids_names_the_same_choices() -> None:
    from vkrender.gpu_scene.environment import _KINDS
    from vkrender.scene.environment import KINDS

    assert tuple(glsl_ids("lib/tonemap.glsl", "TONEMAP_")) == opts.TONEMAPS
    assert set(glsl_ids("lib/shading.glsl", "SHADING_")) == set(opts.SHADING_MODES)
    assert set(_KINDS) == set(KINDS) - {"cube"}  # a cube environment is uploaded, not made


def test_every_literal_has_its_tuple() -> None:
    from typing import get_args

    pairs = {
        opts.Technique: opts.TECHNIQUES,
        opts.Shading: opts.SHADING_MODES,
        opts.Culling: opts.CULLING_MODES,
        opts.PyramidMethod: opts.PYRAMID_METHODS,
        opts.CubeMethod: opts.CUBE_METHODS,
        opts.OutputFormat: opts.OUTPUT_FORMATS,
        opts.Tonemap: opts.TONEMAPS,
        opts.SampleCount: opts.SAMPLE_COUNTS,
        opts.Filter: opts.FILTERS,
        opts.MipmapMode: opts.MIPMAP_MODES,
        opts.WrapMode: opts.WRAP_MODES,
        opts.PoseConvention: opts.POSE_CONVENTIONS,
        opts.AOV: opts.AOVS,
        opts.Background: opts.BACKGROUNDS,
        opts.AoMethod: opts.AO_METHODS,
    }
    for literal, values in pairs.items():
        assert get_args(literal) == values


def test_ids_that_differ_from_the_vocabulary_fail_naming_both_sides() -> None:
    with pytest.raises(ValueError) as err:
        checked_ids("lib/tonemap.glsl", "TONEMAP_", ("clamp", "reinhard", "filmic"), "tone maps")
    text = str(err.value)
    assert "tonemap.glsl" in text
    assert "only in GLSL: aces; only in Python: filmic" in text
    with pytest.raises(ValueError, match="in the order albedo, occlusion, normal"):
        checked_ids(
            "lib/material_maps.glsl",
            "MAP_",
            ("albedo", "occlusion", "normal", "roughness_metallic", "emissive"),
            "slots",
            ordered=True,
        )
