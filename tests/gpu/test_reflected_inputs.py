"""Push constants and vertex attributes have one source, the GLSL: every kernel's
push-constant dtype is checked against its SPIR-V when its pipeline is built, and a
graphics pipeline's vertex layout against its vertex shader's reflected inputs; an edit on
one side only fails naming the shader, the member or location, and the difference."""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import vkrender.figures.kernels
import vkrender.gpu_scene.environment
import vkrender.techniques.ambient_occlusion
import vkrender.techniques.cubemap
import vkrender.techniques.depth_pyramid
import vkrender.techniques.path_tracing  # noqa: F401  (their push constants register)
from vkrender.errors import ShaderError
from vkrender.gpu import layouts, pipelines, shaders
from vkrender.gpu._vk import vk
from vkrender.gpu.device import Device
from vkrender.gpu.pipelines import ComputePipeline, VertexLayout
from vkrender.gpu.vertex_input import attribute_format, check_vertex_input, shader_locations
from vkrender.gpu_scene import material_maps, scene_buffers
from vkrender.gpu_scene.scene_buffers import VERTEX_LAYOUT, textured_vertex_layout
from vkrender.techniques.strokes import STROKE_LAYOUT

STAGES = sorted(
    p.name for p in shaders.GLSL_DIR.iterdir() if p.suffix in (".vert", ".frag", ".geom", ".comp")
)
# Stages whose push constants are checked another way: the BRDF kernel by its evaluator
# (PipelineLayout.check_block), the shadow stages write at the offset their SPIR-V gives.
OTHERWISE_CHECKED = {"brdf_eval.comp", "shadow.vert", "shadow_cutout.vert"}


def reflection(stage: str) -> shaders.Reflection:
    return shaders.reflect(shaders.load_spirv(stage))


# -- push constants -------------------------------------------------------------------------
def test_every_stage_with_push_constants_has_a_checked_dtype() -> None:
    unchecked = []
    for stage in STAGES:
        r = reflection(stage)
        if r.push_constants is None or stage in OTHERWISE_CHECKED:
            continue
        checked = layouts.check_registered(stage, r)
        if f"{stage} push constants" not in checked and "DrawMaps" not in checked:
            unchecked.append(stage)
    assert unchecked == []
    assert set(layouts.registered_push()) >= {
        "environment_source.comp",
        "environment_specular.comp",
        "environment_irradiance.comp",
        "environment_brdf_lut.comp",
        "texture_convert.comp",
        "texture_mip.comp",
        "hiz_direct_rows.comp",
        "hiz_direct_cols.comp",
        "cube_layer.vert",
        "ao_ssao.comp",
        "ao_gtao.comp",
        "ao_position.comp",
        "ao_blur_x.comp",
        "ao_blur_y.comp",
        "ao_upsample.comp",
        "figure_spectrum.comp",
        "path_trace.comp",
    }


def test_push_bytes_lay_out_the_fields_at_the_glsl_offsets() -> None:
    """The environment kernel's block, packed by hand from the GLSL's std430 rules (ivec4
    then six vec4: 16 bytes each)."""
    dtype = layouts.registered_push()["environment_source.comp"][0]
    values = {name: np.arange(4) + 10 * k for k, name in enumerate(dtype.names or ())}
    data = layouts.push_bytes(dtype, **values)
    assert len(data) == 7 * 16
    words = np.frombuffer(data, "<i4")
    assert words[:4].tolist() == [0, 1, 2, 3]
    floats = np.frombuffer(data, "<f4").reshape(7, 4)
    assert floats[1:].tolist() == [[10 * k + i for i in range(4)] for k in range(1, 7)]


def test_push_bytes_want_every_field() -> None:
    dtype = layouts.registered_push()["hiz_direct_rows.comp"][0]
    with pytest.raises(TypeError, match="missing src_column, column; unknown colum"):
        layouts.push_bytes(dtype, width=1, src_width=2, colum=3)


@pytest.fixture
def glsl_copy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A copy of glsl/ that compile_glsl includes from."""
    copy = tmp_path / "glsl"
    shutil.copytree(shaders.GLSL_DIR, copy)
    monkeypatch.setattr(shaders, "GLSL_DIR", copy)
    return copy


def edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, f"{path} no longer contains {old!r}: update this test"
    path.write_text(text.replace(old, new))


def test_a_push_member_added_in_glsl_only_is_reported(glsl_copy: Path) -> None:
    edit(glsl_copy / "texture_mip.comp", "    int srgb;", "    int srgb;\n    int flags;")
    r = shaders.reflect(shaders.compile_glsl(glsl_copy / "texture_mip.comp"))
    with pytest.raises(ShaderError) as err:
        layouts.check_registered("texture_mip.comp", r)
    text = str(err.value)
    assert text.startswith("texture_mip.comp: _MIP_PUSH (vkrender.gpu_scene.textures)")
    assert "struct Mip member 'flags' (int at offset 4) is missing from _MIP_PUSH" in text


def test_a_push_member_of_another_type_is_reported(glsl_copy: Path) -> None:
    edit(glsl_copy / "environment_irradiance.comp", "    float lod;", "    int lod;")
    r = shaders.reflect(shaders.compile_glsl(glsl_copy / "environment_irradiance.comp"))
    with pytest.raises(ShaderError) as err:
        layouts.check_registered("environment_irradiance.comp", r)
    assert "struct Projection member 'lod' is int (int, 4 bytes a component) in GLSL" in str(
        err.value
    )


@pytest.fixture(scope="module")
def device() -> Iterator[Device]:
    dev = Device()
    yield dev
    dev.close()


def test_a_pipeline_refuses_a_kernel_whose_push_constants_grew(
    glsl_copy: Path, device: Device
) -> None:
    ComputePipeline(device, glsl_copy / "hiz_direct_cols.comp").close()  # as shipped: fine
    edit(
        glsl_copy / "hiz_direct_cols.comp",
        "    int column;  // the level's first column in `rows`",
        "    int column;\n    int row;",
    )
    with pytest.raises(ShaderError) as err:
        ComputePipeline(device, glsl_copy / "hiz_direct_cols.comp")
    text = str(err.value)
    assert "hiz_direct_cols.comp: _COLS_PUSH (vkrender.techniques.depth_pyramid)" in text
    assert "struct Level member 'row' (int at offset 4) is missing" in text


# -- vertex input ---------------------------------------------------------------------------
def test_reflected_vertex_inputs_take_the_locations_glsl_gives() -> None:
    """lib/vertex_input.glsl: vec3 position 0, vec3 normal 1, vec2 uv 2, mat4 model 3..6
    (a column each), vec4 normal_matrix[3] 7..9; the normal-mapped stages add a vec4
    tangent (11) and the vertex colour (12, lib/vertex_color.glsl)."""
    locs = shader_locations(reflection("forward.vert"))
    assert {k: (kind, n) for k, (_, kind, n) in locs.items()} == {
        0: ("float", 3),
        1: ("float", 3),
        2: ("float", 2),
        **{k: ("float", 4) for k in range(3, 10)},
    }
    assert locs[4][0] == "mat4 in_model column 1"
    assert locs[8][0] == "vec4 in_normal_matrix[1]"
    assert set(shader_locations(reflection("forward_normal_mapped.vert"))) == {*range(10), 11, 12}
    assert shader_locations(reflection("fullscreen.vert")) == {}


def test_vk_formats_read_as_the_shader_sees_them() -> None:
    assert attribute_format(vk.VK_FORMAT_R32G32B32_SFLOAT)[:2] == ("float", 3)
    assert attribute_format(vk.VK_FORMAT_R8G8B8A8_UNORM)[:2] == ("float", 4)
    assert attribute_format(vk.VK_FORMAT_R16G16_SINT)[:2] == ("int", 2)
    assert attribute_format(vk.VK_FORMAT_R32_UINT)[:2] == ("uint", 1)


def test_the_scene_layouts_feed_every_vertex_stage_that_uses_them() -> None:
    pairs = [
        ("forward.vert", VERTEX_LAYOUT),
        ("cube_layer.vert", VERTEX_LAYOUT),
        ("forward_textured.vert", textured_vertex_layout(False, False)),
        ("forward_normal_mapped.vert", textured_vertex_layout(True, False)),
        ("forward_normal_mapped.vert", textured_vertex_layout(True, True)),
        ("gbuffer.vert", scene_buffers.VERTEX_LAYOUT_WITH_ALBEDO),
        ("gbuffer_textured.vert", textured_vertex_layout(False, True, albedo=True)),
        ("gbuffer_normal_mapped.vert", textured_vertex_layout(True, False, albedo=True)),
        ("strokes.vert", STROKE_LAYOUT),
    ]
    for stage, layout in pairs:
        check_vertex_input(stage, reflection(stage), layout.attributes + layout.instance_attributes)


def mismatch(stage: str, layout: VertexLayout) -> str:
    with pytest.raises(ShaderError) as err:
        check_vertex_input(
            stage, reflection(stage), layout.attributes + layout.instance_attributes, "LAYOUT"
        )
    return str(err.value)


def test_a_missing_attribute_is_reported() -> None:
    """The normal-mapped stage reads a tangent (location 11) the plain layout lacks, as a
    glTF attribute added to the GLSL only would."""
    text = mismatch("forward_normal_mapped.vert", VERTEX_LAYOUT)
    assert text.startswith("forward_normal_mapped.vert: vertex input does not match LAYOUT")
    assert "location 11 (vec4 in_tangent) has no attribute in LAYOUT" in text


def test_a_wrong_format_is_reported() -> None:
    attrs = dict((loc, (fmt, off)) for loc, fmt, off in VERTEX_LAYOUT.attributes)
    wrong = VertexLayout(
        VERTEX_LAYOUT.stride,
        (
            (0, vk.VK_FORMAT_R32G32B32_SINT, attrs[0][1]),
            (1, vk.VK_FORMAT_R32G32_SFLOAT, attrs[1][1]),
            (2, *attrs[2]),
            (2, *attrs[2]),
        ),
        VERTEX_LAYOUT.instance_stride,
        VERTEX_LAYOUT.instance_attributes,
    )
    text = mismatch("forward.vert", wrong)
    assert (
        "location 0 (vec3 in_position) reads 3 float component(s); LAYOUT feeds "
        "VK_FORMAT_R32G32B32_SINT (3 int)" in text
    )
    assert "location 1 (vec3 in_normal) reads 3 float component(s)" in text
    assert "VK_FORMAT_R32G32_SFLOAT (2 float)" in text
    assert "location 2: LAYOUT has 2 attributes there" in text


def test_a_graphics_pipeline_checks_its_vertex_stage(device: Device) -> None:
    """What `GraphicsPipeline` runs on its stages before building: the vertex stage's
    inputs against the state's layout, none when it has none."""
    modules = [shaders.ShaderModule(device, s) for s in ("forward.vert", "forward.frag")]
    try:
        pipelines._check_vertex(modules, VERTEX_LAYOUT)
        with pytest.raises(
            ShaderError, match=r"(?s)forward.vert: .*location 0 \(vec3 in_position\)"
        ):
            pipelines._check_vertex(modules, None)
    finally:
        for m in modules:
            m.close()


# -- ids read from GLSL -----------------------------------------------------------------------
def test_map_slots_are_the_material_texture_slots() -> None:
    from vkrender.scene.materials import TEXTURE_SLOTS

    assert material_maps.MAP_BINDINGS == tuple(s.replace("_texture", "_map") for s in TEXTURE_SLOTS)
    assert material_maps.NORMAL_MAP == 1 << TEXTURE_SLOTS.index("normal_texture")
    assert material_maps.OCCLUSION_MAP == 1 << TEXTURE_SLOTS.index("occlusion_texture")
    names = {b.name: b.binding for b in reflection("forward_textured.frag").bindings}
    for k, binding in enumerate(material_maps.MAP_BINDINGS):
        assert names[binding] == k
