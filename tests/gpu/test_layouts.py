"""GPU layouts have one source, the GLSL: reflected struct layouts follow std140/std430, the
numpy dtypes that mirror them are checked against the SPIR-V (a GLSL edit the Python side
missed fails at pipeline build, naming struct and member), descriptors are written by GLSL
name, and specialisation-constant ids come from one registry (glsl/lib/spec_ids.glsl)."""

from __future__ import annotations

import re
import shutil
from collections import defaultdict
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from vkrender.brdf import DATA_DTYPE, PUSH_DTYPE, RESULT_DTYPE
from vkrender.errors import ShaderError
from vkrender.gpu import layouts, shaders
from vkrender.gpu.device import Device
from vkrender.gpu.memory import Buffer
from vkrender.gpu.pipelines import ComputePipeline, DescriptorSet, PipelineLayout
from vkrender.gpu.shaders import Array, Matrix, Struct
from vkrender.gpu_scene import scene_buffers
from vkrender.gpu_scene.scene_buffers import FRAME_DTYPE, INSTANCE_DTYPE, LIGHT_DTYPE
from vkrender.gpu_scene.view import VIEW_DTYPE
from vkrender.techniques.gbuffer import GBUFFER_TARGETS

STAGES = sorted(
    p.name for p in shaders.GLSL_DIR.iterdir() if p.suffix in (".vert", ".frag", ".geom", ".comp")
)

# Every member kind whose placement differs between the rules, with the offsets and strides
# the GLSL spec gives (std140: arrays and structs round their alignment up to 16 bytes;
# std430 does not; both align a vec3 to 16 and let a scalar fill its tail).
LAYOUT_TEST = """#version 460
layout(local_size_x = 1) in;
struct One { float x; };
layout(set = 0, binding = 0, std140) uniform U {
    float f; vec3 v3; float after_v3; vec2 v2; mat3 m3; float fa[3]; vec3 va[2]; One s[2];
    layout(row_major) mat2x3 rm; int i;
} u;
layout(set = 0, binding = 1, std430) buffer B {
    float f; vec3 v3; float after_v3; vec2 v2; mat3 m3; float fa[3]; vec3 va[2]; One s[2];
    layout(row_major) mat2x3 rm; int i; uint tail[];
} b;
layout(push_constant) uniform P { uint a; vec3 c; } pc;
void main() { b.tail[0] = uint(u.f + b.f + pc.c.x); }
"""
STD140 = {
    "f": 0,
    "v3": 16,
    "after_v3": 28,
    "v2": 32,
    "m3": 48,
    "fa": 96,
    "va": 144,
    "s": 176,
    "rm": 208,
    "i": 256,
}
STD430 = {
    "f": 0,
    "v3": 16,
    "after_v3": 28,
    "v2": 32,
    "m3": 48,
    "fa": 96,
    "va": 112,
    "s": 144,
    "rm": 152,
    "i": 176,
    "tail": 180,
}


@pytest.fixture(scope="module")
def layout_test(tmp_path_factory: pytest.TempPathFactory) -> shaders.Reflection:
    src = tmp_path_factory.mktemp("layout") / "layout_test.comp"
    src.write_text(LAYOUT_TEST)
    return shaders.reflect(shaders.compile_glsl(src))


def test_std140_offsets_and_strides(layout_test: shaders.Reflection) -> None:
    s = layout_test.block("u").struct
    assert {m.name: m.offset for m in s.members} == STD140
    m3, fa, va, one, rm = (s.member(n).type for n in ("m3", "fa", "va", "s", "rm"))
    assert isinstance(m3, Matrix) and m3.stride == 16 and m3.size == 48
    assert isinstance(fa, Array) and fa.stride == 16 and fa.length == 3
    assert isinstance(va, Array) and va.stride == 16
    assert isinstance(one, Array) and one.stride == 16 and isinstance(one.element, Struct)
    assert isinstance(rm, Matrix) and rm.row_major and rm.stride == 16 and rm.size == 48
    assert layout_test.block("U").storage == "uniform" and s.size == 260


def test_std430_offsets_and_strides(layout_test: shaders.Reflection) -> None:
    block = layout_test.block("b")
    s = block.struct
    assert {m.name: m.offset for m in s.members} == STD430
    fa, one, rm, tail = (s.member(n).type for n in ("fa", "s", "rm", "tail"))
    assert isinstance(fa, Array) and fa.stride == 4
    assert isinstance(one, Array) and one.stride == 4
    assert isinstance(rm, Matrix) and rm.stride == 8 and rm.size == 24
    assert isinstance(tail, Array) and tail.length is None and tail.stride == 4
    assert block.storage == "storage" and s.size == 180  # a runtime array counts as empty


def test_push_constants_are_std430(layout_test: shaders.Reflection) -> None:
    pc = layout_test.push_constants
    assert pc is not None and pc.name == "pc" and pc.struct.name == "P"
    assert [(m.name, m.offset, m.type.glsl()) for m in pc.struct.members] == [
        ("a", 0, "uint"),
        ("c", 16, "vec3"),
    ]
    assert layout_test.push_constant_size == 28


def test_generated_dtypes_have_the_reflected_layout(layout_test: shaders.Reflection) -> None:
    for name in ("u", "b", "pc"):
        block = layout_test.block(name)
        d = layouts.dtype_of(block.struct)
        expected = {
            m.name: m.offset
            for m in block.struct.members
            if not (isinstance(m.type, Array) and m.type.length is None)
        }
        assert {n: d.fields[n][1] for n in d.names} == expected
        assert layouts.check("layout_test.comp", layout_test, name, d) == 1
    u = layouts.dtype_of(layout_test.block("u").struct)
    assert u.fields["fa"][0].base.itemsize == 16  # padded to the std140 stride
    assert u.fields["m3"][0].shape == (3, 4)  # columns keep their padding float
    assert layouts.dtype_of(layout_test.block("b").struct.member("tail").type.element) == "<u4"


def test_generated_dtypes_equal_the_hand_written_ones() -> None:
    r = shaders.reflect(shaders.load_spirv("deferred_light.comp"))
    for name, hand in (("frame", FRAME_DTYPE), ("view", VIEW_DTYPE)):
        gen = layouts.dtype_of(r.block(name).struct)
        assert gen.itemsize == hand.itemsize
        assert [gen.fields[n][1] for n in gen.names] == [hand.fields[n][1] for n in hand.names]
    light = r.block("lights").struct.members[0].type
    assert isinstance(light, Array)
    assert layouts.dtype_of(light.element).itemsize == LIGHT_DTYPE.itemsize == light.stride


@pytest.mark.parametrize(
    "dtype, words",
    [
        (np.dtype([("f", "<f4"), ("v3", "<f4", 3)]), ["'after_v3'", "missing"]),
        (
            np.dtype(
                {
                    "names": ["f", "v3", "after_v3", "v2", "extra"],
                    "formats": ["<f4", ("<f4", 3), "<f4", ("<f4", 2), "<f4"],
                    "offsets": [0, 16, 28, 32, 40],
                }
            ),
            ["no member 'extra'"],
        ),
        (
            np.dtype(
                {
                    "names": ["f", "v3", "after_v3"],
                    "formats": ["<f4", ("<f4", 3), "<f4"],
                    "offsets": [0, 12, 24],
                }
            ),
            ["'v3'", "offset 16 in GLSL, 12"],
        ),
        (
            np.dtype({"names": ["v3"], "formats": [("<f4", 4)], "offsets": [16]}),
            ["'v3' is vec3", "4 components"],
        ),
        (
            np.dtype({"names": ["v3"], "formats": [("<i4", 3)], "offsets": [16]}),
            ["'v3' is vec3 (float"],
        ),
        (
            np.dtype({"names": ["fa"], "formats": [("<f4", 3)], "offsets": [96]}),
            ["'fa' is float[3] with array stride 16"],
        ),
        (
            np.dtype({"names": ["m3"], "formats": [("<f4", 9)], "offsets": [48]}),
            ["'m3' is mat3 with matrix stride 16"],
        ),
        (
            np.dtype(
                {"names": ["s"], "formats": [(np.dtype([("x", "<f4")]), 2)], "offsets": [176]}
            ),
            ["'s' is One[2] with array stride 16", "elements are 4 bytes"],
        ),
    ],
)
def test_mismatches_name_the_struct_and_member(
    layout_test: shaders.Reflection, dtype: np.dtype, words: list[str]
) -> None:
    with pytest.raises(ShaderError) as err:
        layouts.check("layout_test.comp", layout_test, "U", dtype, "TEST_DTYPE")
    text = str(err.value)
    assert "layout_test.comp" in text and "struct U" in text and "TEST_DTYPE" in text
    for w in words:
        assert w in text


def test_an_unknown_layout_name_lists_the_blocks(layout_test: shaders.Reflection) -> None:
    with pytest.raises(ShaderError, match=r"no block or struct 'V'.*\bU\b.*\bpc\b"):
        layouts.check("layout_test.comp", layout_test, "V", np.float32)
    with pytest.raises(ShaderError, match="block b has no member 'nope'; its members: f, v3"):
        layouts.check("layout_test.comp", layout_test, "b.nope", np.float32)


# -- every dtype of the package, against the package's SPIR-V --------------------------------
def test_every_registered_dtype_is_checked_by_some_stage() -> None:
    checked: set[str] = set()
    for stage in STAGES:
        checked |= set(layouts.check_registered(stage, shaders.reflect(shaders.load_spirv(stage))))
    assert checked == set(layouts.registered()) | {
        f"{s} push constants" for s in layouts.registered_push()
    }
    assert checked >= {"FrameBlock", "Instance", "Material", "Light", "ViewBlock", "DrawMaps"}


def test_the_passes_own_dtypes_match_their_shaders() -> None:
    for stage in ("deferred_light.comp", "deferred_tiles.comp"):
        r = shaders.reflect(shaders.load_spirv(stage))
        assert layouts.check(stage, r, "view", VIEW_DTYPE, "VIEW_DTYPE") == 1
        assert layouts.check(stage, r, "TileBlock.tiles", np.uint32) == 1
    r = shaders.reflect(shaders.load_spirv("brdf_eval.comp"))
    layouts.check("brdf_eval.comp", r, "pc", PUSH_DTYPE)
    layouts.check("brdf_eval.comp", r, "data", DATA_DTYPE)
    layouts.check("brdf_eval.comp", r, "result", RESULT_DTYPE)
    r = shaders.reflect(shaders.load_spirv("forward.frag"))
    assert layouts.check("forward.frag", r, "instances", INSTANCE_DTYPE) == 1
    assert layouts.check("forward.frag", r, "lights", LIGHT_DTYPE) == 1


# -- a GLSL edit the Python side missed --------------------------------------------------------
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


def registered_mismatch(copy: Path, stage: str) -> str:
    code = shaders.compile_glsl(copy / stage)
    with pytest.raises(ShaderError) as err:
        layouts.check_registered(stage, shaders.reflect(code))
    return str(err.value)


def test_a_renamed_light_member_is_reported(glsl_copy: Path) -> None:
    for path in (glsl_copy / "lib").glob("*.glsl"):
        text = path.read_text()
        path.write_text(text.replace("cos_inner_pad", "cos_inner"))
    text = registered_mismatch(glsl_copy, "forward.frag")
    assert "forward.frag" in text and "LIGHT_DTYPE" in text
    assert "struct Light member 'cos_inner' (vec4 at offset 48) is missing" in text
    assert "struct Light has no member 'cos_inner_pad'" in text


def test_reordered_instance_members_are_reported(glsl_copy: Path) -> None:
    edit(
        glsl_copy / "lib" / "scene.glsl",
        "    mat4 model;          // object → world\n"
        "    mat4 normal_matrix;  // (M^T)^-1 of the model's upper 3×3, in a mat4 for "
        "alignment\n",
        "    mat4 normal_matrix;\n    mat4 model;\n",
    )
    text = registered_mismatch(glsl_copy, "deferred_light.comp")
    assert "INSTANCE_DTYPE" in text
    assert "struct Instance member 'model' (mat4) is at offset 64 in GLSL, 0" in text
    assert "struct Instance member 'normal_matrix' (mat4) is at offset 0 in GLSL, 64" in text


def test_a_vec4_made_vec3_is_reported(glsl_copy: Path) -> None:
    edit(glsl_copy / "lib" / "scene.glsl", "    vec4 ambient;", "    vec3 ambient;")
    text = registered_mismatch(glsl_copy, "forward.frag")
    assert "FRAME_DTYPE" in text
    assert "struct FrameBlock member 'ambient' is vec3 (3 components, 12 bytes)" in text


def test_a_nested_material_member_is_reported(glsl_copy: Path) -> None:
    material = glsl_copy / "lib" / "material.glsl"
    edit(material, "    vec4 f0_shininess;", "    vec4 f0_shininess;\n    vec4 sheen;")
    edit(
        material,
        "vec4(shared_f0_r, shared_f0_g, shared_f0_b, shared_shininess),",
        "vec4(shared_f0_r, shared_f0_g, shared_f0_b, shared_shininess), vec4(0.0),",
    )
    text = registered_mismatch(glsl_copy, "deferred_light.comp")
    assert "struct Material member 'sheen' (vec4 at offset 32) is missing from" in text
    assert "struct Material member 'params' (vec4) is at offset 48 in GLSL, 32" in text
    assert "InstanceBlock.instances[]: array stride 192 in GLSL, INSTANCE_DTYPE" in text
    assert "from INSTANCE_DTYPE (vkrender.gpu_scene.scene_buffers)['material']" in text


def test_a_push_constant_edit_is_reported(glsl_copy: Path) -> None:
    edit(glsl_copy / "brdf_eval.comp", "    uint count;", "    uint count;\n    uint flags;")
    r = shaders.reflect(shaders.compile_glsl(glsl_copy / "brdf_eval.comp"))
    with pytest.raises(ShaderError) as err:
        layouts.check("brdf_eval.comp", r, "pc", PUSH_DTYPE, "PUSH_DTYPE")
    text = str(err.value)
    assert "struct Push member 'flags' (uint at offset 8) is missing from PUSH_DTYPE" in text
    assert "struct Push member 'model' (int) is at offset 12 in GLSL, 8" in text


@pytest.fixture(scope="module")
def device() -> Iterator[Device]:
    dev = Device()
    yield dev
    dev.close()


def test_a_pipeline_layout_refuses_a_mismatched_shader(glsl_copy: Path, device: Device) -> None:
    edit(
        glsl_copy / "lib" / "lights.glsl",
        "    vec4 position_type;        // xyz position (world), w = LIGHT_* type\n"
        "    vec4 radiance_range;       // rgb radiance L_i, w = range (0: unbounded)\n",
        "    vec4 radiance_range;\n    vec4 position_type;\n",
    )
    code = shaders.compile_glsl(glsl_copy / "deferred_tiles.comp")
    module = shaders.ShaderModule(device, "deferred_tiles.comp", code)
    try:
        PipelineLayout(device, [module]).close()  # the tile listing holds no Light: fine
    finally:
        module.close()
    code = shaders.compile_glsl(glsl_copy / "forward.frag")
    module = shaders.ShaderModule(device, "forward.frag", code)
    try:
        with pytest.raises(ShaderError) as err:
            PipelineLayout(device, [module])
        assert str(err.value).startswith("forward.frag: LIGHT_DTYPE")
        assert "struct Light member 'position_type' (vec4) is at offset 16 in GLSL, 0" in str(
            err.value
        )
    finally:
        module.close()


# -- descriptors by name -----------------------------------------------------------------------
def binding_names(stage: str) -> dict[str, int]:
    return {b.name: b.binding for b in shaders.reflect(shaders.load_spirv(stage)).bindings}


def test_bindings_carry_the_names_glsl_reads_them_by() -> None:
    scene = {"frame": 0, "instances": 1, "lights": 2, "view": 3, "light_count": 14}
    # Stages that shade also sample the shadow cubes and planes and the environment
    # (lib/shadows.glsl, lib/ibl.glsl); no two names share a binding.
    ibl = {"ibl_specular": 20, "ibl_brdf": 21, "ibl_irradiance": 22}
    shading = {**scene, "shadow_maps": 13, "shadow_planes": 19, **ibl}
    assert binding_names("forward.frag") == shading
    assert binding_names("gbuffer.vert") == scene
    assert binding_names("deferred_light.comp") == {
        **shading,
        "g_albedo": 4,
        "g_normal": 5,
        "g_instance": 6,
        "g_depth": 7,
        "g_roughness_metallic": 15,
        "g_emissive": 16,
        "g_occlusion": 17,
        "g_ao": 18,
        "out_color": 8,
        "out_linear": 9,
        "out_light_count": 10,
        "tile_list": 11,
    }
    assert binding_names("deferred_tiles.comp") == {"view": 3, "g_depth": 7, "tile_list": 11}
    ao = {"view": 3, "g_normal": 5, "g_depth": 7, "tile_list": 11, "ao_out": 23, "ao_position": 25}
    assert binding_names("ao_gtao.comp") == binding_names("ao_ssao.comp") == ao
    # The pass that writes the taps' positions has no binding to read them by.
    assert binding_names("ao_position.comp") == {k: v for k, v in ao.items() if k != "ao_position"}
    assert (
        binding_names("ao_blur_x.comp") == binding_names("ao_blur_y.comp") == {**ao, "ao_raw": 24}
    )
    # The frame-sized upsample reads the blurred AO by the lighting's binding (ao_upsample.glsl).
    assert binding_names("ao_upsample.comp") == {**ao, "g_ao": 18}
    assert binding_names("brdf_eval.comp") == {"data": 0, "result": 1}
    aliases = {
        b.name: b.aliases for b in shaders.reflect(shaders.load_spirv("forward.frag")).bindings
    }
    assert aliases == {
        "frame": ("FrameBlock",),
        "instances": ("InstanceBlock",),
        "lights": ("LightBlock",),
        "view": ("ViewBlock",),
        "shadow_maps": (),
        "shadow_planes": (),
        "light_count": ("LightCountBlock",),
        "ibl_specular": (),
        "ibl_brdf": (),
        "ibl_irradiance": ("IblIrradianceBlock",),
    }


def test_descriptor_writes_by_name_and_number(device: Device) -> None:
    pipe = ComputePipeline(device, "brdf_eval.comp")
    ds = DescriptorSet(pipe.layout)
    buf = Buffer(device, 64, scene_buffers.vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT)
    try:
        assert pipe.layout.binding_names() == {"Inputs": 0, "Outputs": 1, "data": 0, "result": 1}
        ds.write_buffer("data", buf)
        ds.write_buffer("Outputs", buf)
        ds.write_buffer(1, buf)
        with pytest.raises(
            ShaderError,
            match=r"brdf_eval.comp: no binding named 'inputs' in "
            r"set 0; known names: Inputs, Outputs, data, "
            r"result",
        ):
            ds.write_buffer("inputs", buf)
        with pytest.raises(ShaderError, match="no stage declares a block or struct 'Light'"):
            pipe.layout.check_block("Light", LIGHT_DTYPE)
    finally:
        buf.close()
        ds.close()
        pipe.close()


# -- specialisation-constant ids ---------------------------------------------------------------
CONSTANT_ID = re.compile(r"constant_id\s*=\s*([^)]*)\)")


def spec_registry() -> dict[str, int]:
    text = (shaders.GLSL_DIR / "lib" / "spec_ids.glsl").read_text()
    return {k: int(v) for k, v in re.findall(r"#define\s+(SPEC_\w+)\s+(\d+)", text)}


def test_every_constant_id_uses_the_registry() -> None:
    registry = spec_registry()
    sources = [p for p in shaders.GLSL_DIR.rglob("*") if p.is_file()]
    uses = [
        (p, expr)
        for p in sources
        for expr in CONSTANT_ID.findall(re.sub(r"//[^\n]*", "", p.read_text()))
    ]
    assert len(uses) > 20
    for path, expr in uses:
        names = re.findall(r"[A-Za-z_]\w*", expr)
        assert names and names[0].startswith("SPEC_"), (
            f"{path.name}: constant_id = {expr}: name an id from lib/spec_ids.glsl"
        )
        assert all(n in registry or n == "i" for n in names), (
            f"{path.name}: constant_id = {expr} uses a name lib/spec_ids.glsl lacks"
        )
        assert 'spec_ids.glsl"' in path.read_text(), f"{path.name} must include spec_ids.glsl"


def test_no_two_constants_share_an_id_across_all_stages() -> None:
    by_id: dict[int, set[str]] = defaultdict(set)
    by_name: dict[str, set[int]] = defaultdict(set)
    for stage in STAGES:
        for name, spec_id in shaders.reflect(shaders.load_spirv(stage)).spec_ids.items():
            by_id[spec_id].add(name)
            by_name[name].add(spec_id)
    assert {i: n for i, n in by_id.items() if len(n) > 1} == {}
    assert {n: i for n, i in by_name.items() if len(i) > 1} == {}
    registry = spec_registry()
    baked = set(
        range(
            registry["SPEC_BAKED_LIGHT"],
            registry["SPEC_BAKED_LIGHT"]
            + registry["SPEC_BAKED_LIGHT_FLOATS"] * scene_buffers.max_baked_lights(),
        )
    )
    singles = [
        v for k, v in registry.items() if k not in ("SPEC_BAKED_LIGHT", "SPEC_BAKED_LIGHT_FLOATS")
    ]
    assert len(singles) == len(set(singles)) and not baked & set(singles)


def test_baked_lights_are_the_floats_of_the_light_struct() -> None:
    """One definition: GLSL's Light; LIGHT_DTYPE matches it, and the baked constants (ids
    SPEC_BAKED_LIGHT + floats * k + f) cover exactly its floats."""
    registry = spec_registry()
    r = shaders.reflect(shaders.load_spirv("forward.frag"))
    light = r.block("lights").struct.members[0].type
    assert isinstance(light, Array) and isinstance(light.element, Struct)
    floats = light.element.size // 4
    assert floats == LIGHT_DTYPE.itemsize // 4 == registry["SPEC_BAKED_LIGHT_FLOATS"]
    baked = {n: i for n, i in r.spec_ids.items() if n.startswith("baked_")}
    assert len(baked) == floats * scene_buffers.max_baked_lights()
    for name, spec_id in baked.items():
        k, f = map(int, name.split("_")[1:])
        assert spec_id == registry["SPEC_BAKED_LIGHT"] + floats * k + f
    packed = scene_buffers.pack_lights([])[:2]
    assert len(scene_buffers.baked_light_constants(packed)) == 1 + 2 * floats


@pytest.mark.parametrize(
    "stage",
    [
        "gbuffer.frag",
        "gbuffer_textured.frag",
        "gbuffer_normal_mapped.frag",
        "gbuffer_textured_material.frag",
        "gbuffer_normal_mapped_material.frag",
    ],
)
def test_gbuffer_stages_write_the_targets_at_their_table_locations(stage) -> None:
    """The G-buffer is declared once (gbuffer.GBUFFER_TARGETS): each fragment stage writes
    ``out_<target>`` at the target's place in the table, the three every scene has and, in
    the *_material stages, the material targets too."""
    outputs = shaders.reflect(shaders.load_spirv(stage)).outputs
    targets = GBUFFER_TARGETS if stage.endswith("_material.frag") else GBUFFER_TARGETS[:3]
    assert outputs == {f"out_{t.attachment.name}": k for k, t in enumerate(targets)}


def test_both_lighting_passes_read_every_gbuffer_target() -> None:
    """The G-buffer is declared once (gbuffer.GBUFFER_TARGETS): each target's sampler is
    bound by the fragment and compute lighting passes alike (lib/gbuffer_read.glsl)."""
    for stage in ("deferred_light.comp", "deferred_light.frag", "deferred_light_extras.frag"):
        names = binding_names(stage)
        assert {t.sampler for t in GBUFFER_TARGETS} <= set(names), stage
