"""Colour (SPEC §1): the sRGB curves, the hardware `_SRGB` path against the shader's encode,
every output format against the linear result, and the lecture's F0 table (SPEC §2).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from reference import color as ref_color
from vkrender import Camera, Material, PointLight, Scene, uv_sphere
from vkrender.color import decode_srgb8, encode_srgb8, linear_to_srgb, srgb_to_linear
from vkrender.errors import FormatError
from vkrender.gpu._vk import vk
from vkrender.gpu.device import Device
from vkrender.gpu.graph import Use, run_once
from vkrender.gpu.memory import Buffer, Image
from vkrender.gpu.passes import ComputePass, FullscreenPass, LeavePass, UploadPass
from vkrender.gpu.pipelines import ComputePipeline, DescriptorSet, GraphicsPipeline, GraphicsState
from vkrender.gpu.readback import Readback
from vkrender.gpu.renderpass import Attachment, Framebuffer, RenderPass, check_formats
from vkrender.gpu.samplers import Sampler
from vkrender.scene import plane
from vkrender.scene.materials import F0_PRESETS
from vkrender.scene.transforms import translate

STORAGE = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
KERNELS = Path(__file__).resolve().parents[1] / "glsl"  # test-only shaders


@pytest.fixture(scope="module")
def device() -> Iterator[Device]:
    with Device(validation=True) as dev:
        yield dev


# ----------------------------------------------------------------------------- numpy curves


def test_numpy_curves_match_reference() -> None:
    x = np.linspace(0.0, 1.0, 100001)
    np.testing.assert_allclose(linear_to_srgb(x), ref_color.linear_to_srgb(x), rtol=0, atol=1e-15)
    np.testing.assert_allclose(srgb_to_linear(x), ref_color.srgb_to_linear(x), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(encode_srgb8(x), ref_color.encode_srgb8(x))
    codes = np.arange(256)
    np.testing.assert_array_equal(encode_srgb8(decode_srgb8(codes)), codes)


# ----------------------------------------------------------------------------- hardware sRGB


def encode_on_gpu(device: Device, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Draw ``values`` (H×W linear) through tests/glsl/srgb_encode.*: (manual, hardware)
    8-bit codes — linear_to_srgb in the shader into RGBA8_UNORM, and the RGBA8_SRGB
    attachment's encode."""
    h, w = values.shape
    rp = RenderPass(
        device,
        colors=[
            Attachment("manual", vk.VK_FORMAT_R8G8B8A8_UNORM),
            Attachment("hardware", vk.VK_FORMAT_R8G8B8A8_SRGB),
        ],
    )
    fb = Framebuffer(rp, w, h)
    pipe = GraphicsPipeline(
        device,
        [KERNELS / "srgb_encode.vert", KERNELS / "srgb_encode.frag"],
        rp.handle,
        GraphicsState(cull_back=False, depth_test=False, depth_write=False, color_count=2),
    )
    data = Buffer.from_array(device, values.astype(np.float32), STORAGE, name="values")
    ds = DescriptorSet(pipe.layout)
    ds.write_buffer("values", data)
    rb = Readback(device, [fb.images["manual"], fb.images["hardware"]])
    try:
        draw = FullscreenPass(
            "encode", fb, pipe, ds, [Use(data, "storage_read")], push=np.uint32([w]).tobytes()
        )
        run_once(device, [draw, *rb.passes()], inputs=[data])
        return rb.view("manual")[..., 0].copy(), rb.view("hardware")[..., 0].copy()
    finally:
        for obj in (rb, ds, data, pipe, fb, rp):
            obj.close()


def test_manual_and_hardware_srgb_agree_on_all_256_levels(device: Device) -> None:
    """Row 0: the linear value of every code k (exact encode = k); rows 1..16: 4096 values
    evenly spaced in sRGB, between the codes. The shader's encode (then UNORM rounding) and
    the hardware `_SRGB` encode agree within 1 LSB everywhere; the shader's is exact on the
    levels and within 1 LSB of numpy's exact encode between them."""
    levels = srgb_to_linear(np.arange(256) / 255.0)
    between = srgb_to_linear(np.linspace(0.0, 1.0, 16 * 256)).reshape(16, 256)
    manual, hardware = encode_on_gpu(device, np.vstack([levels[None, :], between]))
    m, hw = manual.astype(int), hardware.astype(int)
    codes = np.arange(256)
    assert np.array_equal(m[0], codes)
    assert np.abs(hw[0] - codes).max() <= 1
    assert np.abs(m - hw).max() <= 1
    exact = encode_srgb8(between.astype(np.float32).astype(np.float64)).astype(int)
    assert np.abs(m[1:] - exact).max() <= 1
    assert np.abs(hw[1:] - exact).max() <= 1


def upload_row(device: Device, fmt: int, texels: np.ndarray) -> Image:
    """A 1-row sampled image holding ``texels`` (W×4 uint8), left ready to be sampled."""
    img = Image(
        device,
        texels.shape[0],
        1,
        fmt,
        vk.VK_IMAGE_USAGE_SAMPLED_BIT | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT,
        name="row",
    )
    with Buffer.from_array(
        device, texels, vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT, name="staging"
    ) as staging:
        run_once(
            device,
            [UploadPass("upload", staging, img), LeavePass("to_shaders", [Use(img, "sampled")])],
            inputs=[staging],
        )
    return img


def test_sampling_an_srgb_texture_decodes(device: Device) -> None:
    """The same bytes 0..255 sampled through an `_SRGB` texture come back decoded to linear:
    srgb_to_linear(k/255) within 0.4 of the code's step (lavapipe's decode is approximate:
    1.2e-3 absolute, 0.34 step at worst), so each re-encodes exactly to k; through a UNORM
    texture they come back as k/255 (no decode)."""
    codes = np.arange(256, dtype=np.uint8)
    texels = np.stack([codes, codes, codes, np.full(256, 255, np.uint8)], axis=-1)
    srgb_img = upload_row(device, vk.VK_FORMAT_R8G8B8A8_SRGB, texels)
    unorm_img = upload_row(device, vk.VK_FORMAT_R8G8B8A8_UNORM, texels)
    sampler = Sampler(device, "nearest")
    pipe = ComputePipeline(device, KERNELS / "srgb_decode.comp")
    out = Buffer(device, 256 * 8, STORAGE, name="decoded")
    ds = DescriptorSet(pipe.layout)
    try:
        layout = vk.VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL
        ds.write_image("srgb_texture", srgb_img.view, layout, sampler.handle)
        ds.write_image("unorm_texture", unorm_img.view, layout, sampler.handle)
        ds.write_buffer("decoded", out)
        decode = ComputePass(
            "decode",
            pipe,
            ds,
            [Use(srgb_img, "sampled"), Use(unorm_img, "sampled"), Use(out, "storage_write")],
            groups=(4, 1, 1),
        )
        run_once(
            device,
            [decode, LeavePass("to_host", [Use(out, "host_read")])],
            inputs=[srgb_img, unorm_img],
        )
        decoded = out.view(np.float32, (256, 2)).astype(np.float64)
    finally:
        for obj in (ds, out, pipe, sampler, unorm_img, srgb_img):
            obj.close()
    step = np.diff(decode_srgb8(np.arange(257)))  # linear width from code k to k + 1
    assert np.max(np.abs(decoded[:, 0] - decode_srgb8(codes)) / step) < 0.4
    assert np.array_equal(encode_srgb8(decoded[:, 0]), codes)
    assert np.abs(decoded[:, 1] - codes / 255.0).max() < 1e-6
    assert decoded[128, 0] < 0.22 < decoded[128, 1]  # 128 decodes to 0.216 linear, not 0.502


# ----------------------------------------------------------------------------- output formats

SIZE = 48
CAMERA = Camera(eye=(0.0, 1.2, 3.0), target=(0.0, 0.4, 0.0), fov_y_deg=45.0)


def format_scene() -> Scene:
    """A sphere and a floor, lit hard enough to span dark values and clipped highlights."""
    scene = Scene(ambient=(0.02, 0.02, 0.02), background=(0.2, 0.1, 0.05))
    scene.add(
        uv_sphere(0.6, 32, 16),
        Material(albedo=(0.8, 0.4, 0.1), f0=0.04, shininess=32),
        translate((0.0, 0.6, 0.0)),
    )
    scene.add(plane(4.0), Material(albedo=(0.3, 0.5, 0.7)))
    scene.add_light(PointLight((1.0, 2.0, 1.5), intensity=6.0))
    return scene


def unpack_565(v: np.ndarray) -> np.ndarray:
    """R5G6B5_UNORM_PACK16: R in bits 11..15, G in 5..10, B in 0..4."""
    v = v.astype(np.int64)
    return np.stack([(v >> 11) & 31, (v >> 5) & 63, v & 31], axis=-1)


@pytest.mark.parametrize("fmt", ["rgba8", "rgba8_srgb", "rgba16", "rgb565", "rgba16f", "rgba32f"])
def test_output_format_agrees_with_linear(renderer, fmt: str) -> None:
    """The display colour of each output format against clip(linear, 0, 1), encoded in numpy:
    8-bit sRGB (shader or hardware) within 1 LSB; 16-bit sRGB within 2 LSB (float32 pow);
    RGB565 sRGB within 1 LSB of 5/6 bits; RGBA16F within one half-float step (2^-10
    relative: Vulkan lets the conversion round or truncate); RGBA32F exactly."""
    frame = renderer(SIZE, SIZE, fmt).render(format_scene(), CAMERA)
    linear = np.clip(frame.linear[..., :3].astype(np.float64), 0.0, 1.0)
    assert linear.max() == 1.0 and linear.min() < 0.01  # both ends exercised
    srgb = ref_color.linear_to_srgb(linear)
    color = frame.color
    if fmt in ("rgba8", "rgba8_srgb"):
        assert color.dtype == np.uint8
        err = np.abs(color[..., :3].astype(int) - ref_color.encode_srgb8(linear).astype(int))
        assert err.max() <= 1
    elif fmt == "rgba16":
        assert color.dtype == np.uint16
        assert np.abs(color[..., :3] - srgb * 65535.0).max() <= 2
    elif fmt == "rgb565":
        assert color.shape == (SIZE, SIZE) and color.dtype == np.uint16
        assert np.abs(unpack_565(color) - srgb * [31, 63, 31]).max() <= 1
    elif fmt == "rgba16f":
        assert color.dtype == np.float16
        got = color[..., :3].astype(np.float64)
        assert np.all(np.abs(got - linear) <= np.maximum(linear, 2.0**-14) * 2.0**-10)
    else:
        assert np.array_equal(color[..., :3], linear.astype(np.float32))


def test_unsupported_output_format_fails_before_any_gpu_work(monkeypatch) -> None:
    import vkrender.renderer as renderer_module

    def no_gpu(*args: object, **kwargs: object) -> None:
        raise AssertionError("a Device was created for an invalid output format")

    monkeypatch.setattr(renderer_module, "Device", no_gpu)
    with pytest.raises(ValueError, match="bc1"):
        renderer_module.Renderer(16, 16, output_format="bc1")


def test_check_formats_rejects_what_the_device_cannot_render_to(device: Device) -> None:
    """RGB8 (the lecture's 'most common' framebuffer) has no colour-attachment support on
    lavapipe, nor a shared-exponent float format: FormatError names attachment and format, and
    RenderPass checks before it creates anything."""
    check_formats(device, [Attachment("fine", vk.VK_FORMAT_R8G8B8A8_SRGB)])
    with pytest.raises(FormatError, match=r"attachment 'color'.*rgb8 .*colour attachment"):
        check_formats(device, [Attachment("color", vk.VK_FORMAT_R8G8B8_UNORM)])
    with pytest.raises(FormatError, match=r"attachment 'hdr'.*VkFormat 123"):
        RenderPass(device, colors=[Attachment("hdr", vk.VK_FORMAT_E5B9G9R9_UFLOAT_PACK32)])


# ----------------------------------------------------------------------------- F0 table

# The lecture's table "Fresnel reflectance", transcribed from the slide (seed text):
# material: (F(0°) linear, F(0°) sRGB), each RGB at two decimals.
LECTURE_F0_TABLE: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = {
    "Water": ((0.02, 0.02, 0.02), (0.15, 0.15, 0.15)),
    "Plastic/Glass(Low)": ((0.03, 0.03, 0.03), (0.21, 0.21, 0.21)),
    "PlasticHigh": ((0.05, 0.05, 0.05), (0.24, 0.24, 0.24)),
    "Glass(High)/Ruby": ((0.08, 0.08, 0.08), (0.31, 0.31, 0.31)),
    "Diamond": ((0.17, 0.17, 0.17), (0.45, 0.45, 0.45)),
    "Iron": ((0.56, 0.57, 0.58), (0.77, 0.78, 0.78)),
    "Copper": ((0.95, 0.64, 0.54), (0.98, 0.82, 0.76)),
    "Gold": ((1.00, 0.71, 0.29), (1.00, 0.86, 0.57)),
    "Aluminum": ((0.91, 0.92, 0.92), (0.96, 0.96, 0.97)),
    "Silver": ((0.95, 0.93, 0.88), (0.98, 0.97, 0.95)),
}
PRESET_KEYS = {
    "Water": ("water",),
    "Plastic/Glass(Low)": ("plastic", "glass"),
    "PlasticHigh": ("plastic_high",),
    "Glass(High)/Ruby": ("glass_high", "ruby"),
    "Diamond": ("diamond",),
    "Iron": ("iron",),
    "Copper": ("copper",),
    "Gold": ("gold",),
    "Aluminum": ("aluminium",),
    "Silver": ("silver",),
}


def test_f0_presets_are_the_lecture_table() -> None:
    """Every preset equals the slide's linear column, and every preset comes from the slide."""
    for entry, (linear, _) in LECTURE_F0_TABLE.items():
        for key in PRESET_KEYS[entry]:
            assert F0_PRESETS[key] == linear, key
    assert sorted(k for keys in PRESET_KEYS.values() for k in keys) == sorted(F0_PRESETS)


def test_lecture_srgb_column_against_the_exact_curve() -> None:
    """linear_to_srgb of each linear value, rounded to two decimals, against the slide's sRGB
    column. The slide's column is a transcription and disagrees in exactly these channels
    (exact value → slide): Plastic/Glass(Low) 0.1897 → 0.21 (all three), PlasticHigh
    0.2478 → 0.24 (all three), Iron blue 0.7858 → 0.78, Aluminum blue 0.9640 → 0.97. Every
    other channel matches; the curve is not bent to fit."""
    disagree = set()
    for entry, (linear, slide) in LECTURE_F0_TABLE.items():
        exact = linear_to_srgb(np.array(linear))
        for channel, e, s in zip("rgb", exact, slide, strict=True):
            if round(float(e), 2) != s:
                disagree.add((entry, channel))
                assert abs(e - s) > 0.005  # beyond the column's own rounding
    assert disagree == {
        ("Plastic/Glass(Low)", "r"),
        ("Plastic/Glass(Low)", "g"),
        ("Plastic/Glass(Low)", "b"),
        ("PlasticHigh", "r"),
        ("PlasticHigh", "g"),
        ("PlasticHigh", "b"),
        ("Iron", "b"),
        ("Aluminum", "b"),
    }
