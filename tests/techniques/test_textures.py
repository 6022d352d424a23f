"""Textures (SPEC §5): upload with conversion on the GPU, samplers, GPU mipmaps, files.

GPU results are compared with tests/reference/sampler.py, a sampler written from the Vulkan
specification's formulas, and with a numpy box filter. The sampler is compared on the levels
the GPU holds (read back), so the sampling test does not depend on mip generation, which is
tested on its own.
"""

from __future__ import annotations

import itertools
import os
import struct
import subprocess
import sys
import zlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage

from reference import sampler as ref
from reference.color import linear_to_srgb, srgb_to_linear
from vkrender.errors import FormatError
from vkrender.gpu import filter_precision
from vkrender.gpu.device import Device
from vkrender.gpu.samplers import Sampler as VkSampler
from vkrender.gpu_scene.textures import LevelReadback
from vkrender.scene.texture import DEVICE_FORMATS, Sampler, Texture, TextureFileError, mip_count
from vkrender.textures import TextureProbe, sample

FILTERS = ("nearest", "linear")
MIPMAPS = ("none", "nearest", "linear")


@pytest.fixture(scope="module")
def device() -> Iterator[Device]:
    with Device(validation=True) as dev:
        yield dev


@pytest.fixture(scope="module")
def probe(device: Device) -> Iterator[TextureProbe]:
    with TextureProbe(device) as p:
        yield p


def gpu_levels(device: Device, gpu) -> list[np.ndarray]:
    rb = LevelReadback(device, gpu.image)
    try:
        return rb.read(device)
    finally:
        rb.close()


def random_pixels(rng: np.random.Generator, shape: tuple[int, ...], dtype) -> np.ndarray:
    dtype = np.dtype(dtype)
    if dtype.kind == "u":
        return rng.integers(0, np.iinfo(dtype).max + 1, shape, dtype=dtype)
    return rng.random(shape).astype(dtype)


# -- the sampler against the specification ----------------------------------------------------
SAMPLED = {
    # format: (host dtype, tolerance kind)
    "rgba8": np.uint8,
    "rgba8_srgb": np.uint8,
    "rgba16": np.uint16,
    "rgba16f": np.float16,
    "rgba32f": np.float32,
}


def tolerance(fmt: str) -> float:
    """Absolute tolerance on values in [0, 1]: 1 LSB for 8-bit formats (the device filters in
    float, `vkrender.gpu.filter_precision`; measured: 0.3 LSB, the sRGB decode's rounding),
    else 1e-5 relative to the texel range [0, 1] (float32 texture coordinates alone give
    ~2e-6)."""
    return 1.0 / 255.0 if fmt in ("rgba8", "rgba8_srgb") else 1e-5


@pytest.mark.parametrize("fmt", list(SAMPLED))
@pytest.mark.parametrize("shape", [(16, 16), (10, 12)], ids=["16x16", "12x10"])
def test_sampler_matches_the_specification(probe, device, fmt, shape) -> None:
    """Every filter × mipmap mode × wrap mode (per axis: u takes the mode, v another), at
    random coordinates in [-1.5, 2.5]² and levels of detail -1..5 (on the 1/16 grid that
    the device's mipmapPrecisionBits = 4 resolves exactly, and off the ties of nearest mip
    selection), against the spec's formulas on the levels the GPU holds."""
    # A seed fixed per format and size (not hash(), which changes with each process), so that
    # a failure replays.
    rng = np.random.default_rng(zlib.crc32(repr((fmt, shape)).encode()))
    tex = Texture.from_array(
        random_pixels(rng, (*shape, 4), SAMPLED[fmt]), format=fmt, srgb=fmt == "rgba8_srgb"
    )
    gpu = probe.upload(tex)
    try:
        levels = [ref.decode(level, fmt) for level in gpu_levels(device, gpu)]
        assert len(levels) == mip_count(shape[1], shape[0])
        n = 500
        for filt, mip, wrap_u in itertools.product(FILTERS, MIPMAPS, ref.WRAPS):
            wrap_v = ref.WRAPS[(ref.WRAPS.index(wrap_u) + 2) % len(ref.WRAPS)]
            st = rng.uniform(-1.5, 2.5, (n, 2))
            lod = rng.integers(-16, 16 * 5, n) / 16.0
            if mip == "nearest":  # ceil(d + 0.5) - 1 or floor(d + 0.5): the spec allows both
                lod = np.where(np.mod(lod, 1.0) == 0.5, lod + 1.0 / 16.0, lod)
            border = (0.25, 0.5, 0.75, 1.0)
            smp = Sampler(
                mag=filt, min=filt, mipmap=mip, wrap_u=wrap_u, wrap_v=wrap_v, border=border
            )
            got = probe.sample(gpu, st, smp, lod)
            want = ref.sample(
                levels, st, lod, ref.SamplerState(filt, filt, mip, wrap_u, wrap_v, border)
            )
            errs = np.abs(got - want).max(axis=1)
            k = int(np.argmax(errs))
            err = errs[k]
            worst = {"st": st[k].tolist(), "lod": float(lod[k]), "got": got[k], "want": want[k]}
            assert err <= tolerance(fmt), (fmt, filt, mip, wrap_u, wrap_v, err * 255, worst)
        # The test can fail: a wrong wrap (repeat read as clamp) is far off.
        wrong = ref.sample(
            levels, st, lod, ref.SamplerState(filt, filt, mip, "clamp_to_edge", wrap_v, border)
        )
        assert np.abs(got - wrong).max() > 0.1
    finally:
        gpu.close()


def test_magnification_and_minification_use_their_filters(probe) -> None:
    """λ <= 0 takes magFilter, λ > 0 minFilter (a 2×2 texture, sampled off the texel
    boundary: at exactly u = 0.5 lavapipe's nearest picks the left texel, floor(1.0) = 1
    the right one; such ties are avoided throughout)."""
    tex = Texture.from_array(np.array([[0.0, 1.0], [0.0, 1.0]], np.float32), mipmaps=False)
    smp = Sampler(mag="nearest", min="linear", mipmap="none", wrap_u="clamp_to_edge")
    got = probe.sample(tex, [[0.6, 0.5], [0.6, 0.5]], smp, lod=[0.0, 0.2])
    np.testing.assert_allclose(got[:, 0], [1.0, 0.7], atol=1e-6)


def test_lod_bias_shifts_the_level(probe, device) -> None:
    """lod_bias is added to the shader's lod (λ' = lod + bias): bias 1 at lod 0 reads level 1."""
    rng = np.random.default_rng(5)
    tex = Texture.from_array(rng.random((8, 8, 4)).astype(np.float32))
    gpu = probe.upload(tex)
    try:
        levels = [ref.decode(lv, "rgba32f") for lv in gpu_levels(device, gpu)]
        st = rng.uniform(0, 1, (64, 2))
        got = probe.sample(gpu, st, Sampler(mipmap="nearest", lod_bias=1.0), 0.0)
        want = ref.sample(levels, st, np.ones(64), ref.SamplerState(mipmap="nearest"))
        np.testing.assert_allclose(got, want, atol=1e-5)
    finally:
        gpu.close()


def test_sample_without_a_device_argument_opens_one() -> None:
    """The convenience form: a texture, coordinates, a sampler; Vulkan's (0, 0) is the first
    texel of the first row (the array's top-left)."""
    pixels = np.zeros((4, 4), np.float32)
    pixels[0, 0] = 1.0
    got = sample(
        Texture.from_array(pixels, mipmaps=False),
        [[0.1, 0.1], [0.9, 0.9]],
        Sampler(mag="nearest", min="nearest", mipmap="none"),
    )
    np.testing.assert_array_equal(got, [[1.0, 1.0, 1.0, 1.0], [0.0, 0.0, 0.0, 1.0]])


def test_sampler_errors_name_the_problem(device, monkeypatch) -> None:
    with pytest.raises(ValueError, match="wrap_u 'clamp'"):
        Sampler(wrap_u="clamp")
    with pytest.raises(ValueError, match="anisotropy"):
        Sampler(anisotropy=0.5)
    with VkSampler(device, Sampler(anisotropy=16.0)):
        pass
    monkeypatch.setitem(device.features, "samplerAnisotropy", False)
    with pytest.raises(FormatError, match="samplerAnisotropy"):
        VkSampler(device, Sampler(anisotropy=4.0))
    monkeypatch.setitem(device.features, "samplerMirrorClampToEdge", False)
    with pytest.raises(FormatError, match="samplerMirrorClampToEdge"):
        VkSampler(device, Sampler(wrap_u="mirror_clamp_to_edge"))


# -- upload: every host dtype × device format --------------------------------------------------
def _host_value(pixels: np.ndarray) -> np.ndarray:
    """Host texels as values: integers unsigned normalised; channels expanded to RGBA."""
    if pixels.dtype.kind == "u":
        v = pixels.astype(np.float64) / np.iinfo(pixels.dtype).max
    else:
        v = pixels.astype(np.float64)
    c = v.shape[2]
    if c <= 2:
        alpha = v[..., 1:2] if c == 2 else np.ones_like(v[..., :1])
        return np.concatenate([np.repeat(v[..., :1], 3, axis=2), alpha], axis=2)
    if c == 3:
        return np.concatenate([v, np.ones_like(v[..., :1])], axis=2)
    return v


def _stored(value: np.ndarray, fmt: str) -> np.ndarray:
    """What sampling a texel of ``fmt`` holding linear ``value`` returns (the format's
    quantisation; rgba8_srgb stores encoded bytes)."""
    if fmt == "rgba8":
        return np.round(np.clip(value, 0, 1) * 255) / 255
    if fmt == "rgba8_srgb":
        rgb = np.round(linear_to_srgb(np.clip(value[..., :3], 0, 1)) * 255) / 255
        a = np.round(np.clip(value[..., 3:], 0, 1) * 255) / 255
        return np.concatenate([srgb_to_linear(rgb), a], axis=-1)
    if fmt == "rgba16":
        return np.round(np.clip(value, 0, 1) * 65535) / 65535
    if fmt == "rgba16f":
        return value.astype(np.float16).astype(np.float64)
    return value.astype(np.float32).astype(np.float64)


UPLOAD_TOLERANCE = {
    # one step of the format: conversions may round either way
    "rgba8": 1.0 / 255,
    "rgba8_srgb": 1.0 / 255,
    "rgba16": 1.0 / 65535,
    "rgba16f": 2.0**-11,
    "rgba32f": 1e-6,  # a few float32 ulps: the sRGB decode runs in float32
}


@pytest.mark.parametrize("fmt", DEVICE_FORMATS)
@pytest.mark.parametrize("dtype", ["uint8", "uint16", "float16", "float32"])
def test_upload_round_trips(probe, dtype, fmt) -> None:
    """Upload (1-4 channels, sRGB-encoded data too), then sample every texel centre with
    nearest filtering: the host value in the device format's precision. sRGB data into a
    linear format is decoded on upload, linear data into rgba8_srgb encoded."""
    rng = np.random.default_rng(zlib.crc32(repr((dtype, fmt)).encode()))  # fixed: replays
    h, w = 5, 7
    for channels, srgb in itertools.product((1, 2, 3, 4), (False, True)):
        pixels = random_pixels(rng, (h, w, channels), dtype)
        tex = Texture.from_array(pixels, format=fmt, srgb=srgb, mipmaps=False)
        value = _host_value(pixels)
        if srgb:
            value[..., :3] = srgb_to_linear(value[..., :3])
        want = _stored(value, fmt).reshape(-1, 4)
        ij = np.stack(np.meshgrid(np.arange(w), np.arange(h)), -1).reshape(-1, 2)
        st = (ij + 0.5) / (w, h)
        got = probe.sample(tex, st, Sampler(mag="nearest", min="nearest", mipmap="none"))
        err = np.abs(got - want)
        if fmt == "rgba16f":
            err = err / np.maximum(np.abs(want), 1.0)
        # + float32 rounding of the sampled value
        assert err.max() <= UPLOAD_TOLERANCE[fmt] + 1e-7, (dtype, fmt, channels, srgb, err.max())
        if dtype == "uint8" and fmt in ("rgba8", "rgba16", "rgba32f") and not srgb:
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-7)  # lossless: exact


@pytest.mark.parametrize("import_host", [True, False], ids=["import", "copy"])
@pytest.mark.parametrize(
    "channels, dtype, start",
    [(4, "uint8", 20), (4, "uint8", 1), (3, "uint8", 4100), (1, "float32", 8), (2, "uint16", 6)],
)
def test_upload_reads_the_host_array_in_place(device, import_host, channels, dtype, start) -> None:
    """Where the device imports host memory (VK_EXT_external_memory_host) and the array is
    4-byte aligned, the upload reads the texture's own pages: a change made to the array
    after the GpuTexture was made still reaches the image, which a staging copy would not
    see. Arrays start ``start`` bytes into a larger one (not page-aligned, so the copy and
    the conversion read from the import's offset); unaligned ones take the copy, and so
    do 8-bit arrays that need converting, converted on the host into it (`host_tables`).
    Either way mip 0 holds the array's texels exactly."""
    from vkrender.gpu.host_memory import HostBuffer
    from vkrender.gpu_scene.textures import GpuTexture, TextureKernels

    rng = np.random.default_rng(start)
    h, w = 6, 9
    item = np.dtype(dtype).itemsize
    raw = np.zeros(start + h * w * channels * item, np.uint8)
    pixels = raw[start:].view(dtype).reshape(h, w, channels)
    pixels[...] = random_pixels(rng, (h, w, channels), dtype)
    tex = Texture.from_array(pixels, mipmaps=False)
    assert np.shares_memory(tex.pixels, raw)
    with TextureKernels(device) as kernels:
        gpu = GpuTexture(device, tex, kernels, import_host=import_host)
        try:
            imported = isinstance(gpu.staging, HostBuffer)
            on_host = gpu.host_converted
            assert on_host == (dtype == "uint8" and channels != 4)
            in_place = import_host and device.host_import_alignment > 0 and start % 4 == 0
            assert imported == (in_place and not on_host)
            before = pixels.copy()
            pixels[0, 0] = pixels[1, 1]  # after the GpuTexture took the pixels
            gpu.upload()
            (level0,) = gpu_levels(device, gpu)
        finally:
            gpu.close()
    want = _host_value(pixels if imported else before)  # RGBA, unsigned normalised
    if np.dtype(dtype).kind == "u":  # rgba8 / rgba16: the integers themselves
        want = np.round(want * np.iinfo(dtype).max)
    np.testing.assert_array_equal(level0, want.astype(level0.dtype))


def test_texture_kernels_are_built_once_per_device() -> None:
    """Every TextureKernels of a device holds the same pipelines (built on first use, so a
    scene's maps or an upload never compile them again); another device builds its own,
    and closing a device destroys them with it, the validation layer reporting nothing."""
    from vkrender.gpu_scene.textures import TextureKernels

    with Device(validation=True) as dev, Device(validation=True) as other:
        first = TextureKernels(dev)
        first.close()
        with TextureKernels(dev) as again:
            assert (again.convert, again.mip, again.fetch) == (
                first.convert,
                first.mip,
                first.fetch,
            )
            assert again.mip.handle is not None  # closing the first handle kept them
        assert TextureKernels(other).mip is not first.mip
        tex = Texture.from_array(np.zeros((4, 4, 3), np.uint8))  # conversion + mip kernels
        with TextureProbe(dev) as probe:
            probe.upload(tex, blit=False).close()
    assert first.mip.closed  # destroyed when the device closed


# -- GPU mipmaps ---------------------------------------------------------------------------------
@pytest.mark.parametrize("blit", [True, False], ids=["blit", "kernel"])
@pytest.mark.parametrize("fmt", ["rgba8", "rgba8_srgb", "rgba16f", "rgba32f"])
def test_mip_levels_are_box_filters_of_the_level_above(probe, device, fmt, blit) -> None:
    """Power-of-two sizes (square and not): each level is the 2×2 mean of the level above,
    in linear space for sRGB (decode, average, encode): within 1 LSB in 8 bits. Both ways of
    making a level: the linear blit (the default for exact halvings) and the kernel."""
    rng = np.random.default_rng(7)
    for shape in ((32, 32), (8, 64)):
        dtype = np.float32 if fmt.endswith("f") else np.uint8
        tex = Texture.from_array(random_pixels(rng, (*shape, 4), dtype), format=fmt)
        gpu = probe.upload(tex, blit=blit)
        try:
            levels = gpu_levels(device, gpu)
        finally:
            gpu.close()
        assert [lv.shape[:2] for lv in levels] == [
            (max(1, shape[0] >> k), max(1, shape[1] >> k)) for k in range(mip_count(*shape[::-1]))
        ]
        for k in range(1, len(levels)):
            above = ref.decode(levels[k - 1], fmt)
            want = ref.box_filter(above)
            got = ref.decode(levels[k], fmt)
            if fmt in ("rgba8", "rgba8_srgb"):
                # compare in the stored (encoded) domain: 1 LSB of the byte
                want_bytes = _stored(want, fmt)
                if fmt == "rgba8_srgb":
                    want_bytes = np.concatenate(
                        [linear_to_srgb(want_bytes[..., :3]), want_bytes[..., 3:]], -1
                    )
                assert np.abs(levels[k] / 255.0 - want_bytes).max() <= 1.0 / 255 + 1e-9
                if fmt == "rgba8_srgb" and k == 1:
                    # averaging the encoded bytes instead is visibly off (where texels
                    # still differ: level 1 of noise)
                    gamma_mean = ref.box_filter(levels[k - 1] / 255.0)
                    assert np.abs(levels[k] / 255.0 - gamma_mean).max() > 2.0 / 255
            else:
                tol = 2.0**-10 if fmt == "rgba16f" else 1e-6
                np.testing.assert_allclose(got, want, atol=tol)


@pytest.mark.parametrize("shape", [(7, 5), (9, 16), (1, 13), (3, 3)])
def test_odd_sizes_take_the_area_weighted_mean(probe, device, shape) -> None:
    """Odd sizes: an axis of n texels becomes max(1, n // 2) (Vulkan's level sizes); each
    texel averages the level above over its footprint [x n/m, (x+1) n/m), weighted by
    overlap, so three texels along an odd axis and the level's mean is kept."""
    rng = np.random.default_rng(11)
    tex = Texture.from_array(rng.random((*shape, 4)).astype(np.float32))
    gpu = probe.upload(tex)
    try:
        levels = gpu_levels(device, gpu)
    finally:
        gpu.close()
    for k in range(1, len(levels)):
        want = ref.box_filter(levels[k - 1].astype(np.float64))
        np.testing.assert_allclose(levels[k], want, atol=1e-6)
        np.testing.assert_allclose(levels[k].mean((0, 1)), levels[k - 1].mean((0, 1)), atol=1e-5)


def test_max_levels_limits_the_chain(probe, device) -> None:
    tex = Texture(np.zeros((32, 32, 4), np.float32), max_levels=3)
    gpu = probe.upload(tex)
    try:
        assert gpu.image.mip_levels == 3
    finally:
        gpu.close()


# -- files ----------------------------------------------------------------------------------------
def write_png(path: Path, pixels: np.ndarray, depth: int) -> None:
    """A minimal PNG writer (filter 0 rows), independent of Pillow, for 16-bit colour."""
    h, w, c = pixels.shape
    color_type = {1: 0, 2: 4, 3: 2, 4: 6}[c]
    rows = pixels.astype(">u2" if depth == 16 else "u1").reshape(h, -1)
    raw = b"".join(b"\0" + row.tobytes() for row in rows)

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = zlib.crc32(kind + data) & 0xFFFFFFFF
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)

    ihdr = struct.pack(">IIBBBBB", w, h, depth, color_type, 0, 0, 0)
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(raw))
        + chunk(b"IEND", b"")
    )


@pytest.mark.parametrize("depth", [8, 16])
@pytest.mark.parametrize("channels", [1, 2, 3, 4])
def test_png_files_read_exactly(tmp_path, depth, channels) -> None:
    rng = np.random.default_rng(depth * 10 + channels)
    dtype = np.uint16 if depth == 16 else np.uint8
    pixels = random_pixels(rng, (6, 9, channels), dtype)
    path = tmp_path / f"t{depth}_{channels}.png"
    write_png(path, pixels, depth)
    tex = Texture.from_file(path, srgb=channels >= 3)
    assert tex.pixels.dtype == dtype
    np.testing.assert_array_equal(tex.pixels, pixels)
    if depth == 16:
        assert tex.format == "rgba16"
    else:
        assert tex.format == ("rgba8_srgb" if channels >= 3 else "rgba8")


def test_jpeg_and_palette_files(tmp_path, probe) -> None:
    rgb = np.zeros((16, 16, 3), np.uint8)
    rgb[:8] = (200, 30, 30)
    PILImage.fromarray(rgb).save(tmp_path / "t.jpg", quality=95)
    tex = Texture.from_file(tmp_path / "t.jpg")
    assert tex.pixels.shape == (16, 16, 3) and tex.format == "rgba8_srgb"
    interior = np.r_[0:5, 11:16]  # JPEG rings at the edge between the halves
    assert np.abs(tex.pixels[interior].astype(int) - rgb[interior]).max() < 12
    PILImage.fromarray(rgb).convert("P").save(tmp_path / "p.png")
    assert Texture.from_file(tmp_path / "p.png").pixels.shape == (16, 16, 3)


def test_bad_files_fail_naming_file_and_reason(tmp_path) -> None:
    """Before any GPU work: from_file is pure host code."""
    with pytest.raises(TextureFileError, match="'.*nope.png' not found"):
        Texture.from_file(tmp_path / "nope.png")
    with pytest.raises(TextureFileError, match="not a regular file"):
        Texture.from_file(tmp_path)
    (tmp_path / "text.png").write_text("hello")
    with pytest.raises(TextureFileError, match="text.png.*not an image"):
        Texture.from_file(tmp_path / "text.png")
    good = tmp_path / "good.png"
    write_png(good, np.zeros((64, 64, 3), np.uint8), 8)
    (tmp_path / "cut.png").write_bytes(good.read_bytes()[:60])
    with pytest.raises(TextureFileError, match="cut.png.*(damaged|truncated)"):
        Texture.from_file(tmp_path / "cut.png")
    locked = tmp_path / "locked.png"
    write_png(locked, np.zeros((4, 4, 3), np.uint8), 8)
    real_open = Path.open

    def refuse(self, *args, **kwargs):  # what a file without read permission does
        if self == locked:
            raise PermissionError(13, "Permission denied", str(self))
        return real_open(self, *args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Path, "open", refuse)
        with pytest.raises(TextureFileError, match="locked.png' cannot be read: Permission"):
            Texture.from_file(locked)
    PILImage.fromarray(np.zeros((4, 4, 3), np.uint8)).save(tmp_path / "t.bmp")
    with pytest.raises(TextureFileError, match="t.bmp.*BMP, not PNG or JPEG"):
        Texture.from_file(tmp_path / "t.bmp")


def test_texture_arguments_are_checked() -> None:
    with pytest.raises(ValueError, match="dtype int32"):
        Texture(np.zeros((2, 2), np.int32))
    with pytest.raises(ValueError, match="shape"):
        Texture(np.zeros((2, 2, 5), np.uint8))
    with pytest.raises(ValueError, match="format 'rgb8'"):
        Texture(np.zeros((2, 2), np.uint8), format="rgb8")
    with pytest.raises(ValueError, match="non-finite"):
        Texture(np.full((2, 2), np.nan, np.float32))


_FIXED_POINT_PROBE = r"""
import itertools, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from reference import sampler as ref
from vkrender.gpu.device import Device
from vkrender.gpu_scene.textures import LevelReadback
from vkrender.scene.texture import Sampler, Texture
from vkrender.textures import TextureProbe

rng = np.random.default_rng(2)
worst = 0.0
with Device() as device, TextureProbe(device) as probe:
    tex = Texture(rng.integers(0, 256, (16, 16, 4), dtype=np.uint8), format="rgba8")
    gpu = probe.upload(tex)
    rb = LevelReadback(device, gpu.image)
    levels = [ref.decode(lv, "rgba8") for lv in rb.read(device)]
    rb.close()
    for mip, wrap in itertools.product(("none", "linear"), ("repeat", "clamp_to_edge")):
        st = rng.uniform(-1.5, 2.5, (500, 2))
        lod = rng.integers(-16, 80, 500) / 16.0
        got = probe.sample(gpu, st, Sampler(mipmap=mip, wrap_u=wrap), lod)
        want = ref.sample(levels, st, lod, ref.SamplerState(mipmap=mip, wrap_u=wrap, wrap_v=wrap))
        worst = max(worst, float(np.abs(got - want).max()) * 255)
    gpu.close()
print(device.info.name, worst)
"""


def test_float_filtering_is_asked_for_unless_the_user_chose(monkeypatch) -> None:
    """`Device` asks lavapipe for its float filtering path, and leaves a ``GALLIVM_PERF``
    the user set, or ``VKRENDER_FLOAT_FILTERING=0``, alone."""
    monkeypatch.delenv("GALLIVM_PERF", raising=False)
    monkeypatch.delenv("VKRENDER_FLOAT_FILTERING", raising=False)
    assert filter_precision.prefer_float_filtering()
    assert os.environ["GALLIVM_PERF"] == "no_aos_sampling"
    monkeypatch.setenv("GALLIVM_PERF", "nopt")
    assert not filter_precision.prefer_float_filtering()
    assert os.environ["GALLIVM_PERF"] == "nopt"
    monkeypatch.delenv("GALLIVM_PERF")
    monkeypatch.setenv("VKRENDER_FLOAT_FILTERING", "0")
    assert not filter_precision.prefer_float_filtering()
    assert "GALLIVM_PERF" not in os.environ


def test_lavapipes_fixed_point_filtering_is_why_the_switch_exists() -> None:
    """With the switch off (``VKRENDER_FLOAT_FILTERING=0``, in a process of its own),
    lavapipe's 8-bit fixed-point path for repeat / clamp_to_edge filters RGBA8 more than
    1 LSB off the specification (measured: 1.24 LSB), so the 1 LSB of the sampler test
    above holds because of the switch. Other drivers: only that the probe runs."""
    tests = Path(__file__).resolve().parents[1]
    env = {k: v for k, v in os.environ.items() if k not in ("GALLIVM_PERF", "VKRENDER_VALIDATION")}
    proc = subprocess.run(
        [sys.executable, "-c", _FIXED_POINT_PROBE, str(tests)],
        capture_output=True,
        text=True,
        timeout=120,
        env={**env, "VKRENDER_FLOAT_FILTERING": "0", "PYTHONPATH": str(tests.parent)},
    )
    assert proc.returncode == 0, proc.stderr
    name, worst = proc.stdout.strip().rsplit(" ", 1)
    if "llvmpipe" in name:
        assert float(worst) > 1.0, proc.stdout
