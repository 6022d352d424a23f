"""8-bit maps converted on the host (`host_tables`, `write_texels`) against the
``texture_convert.comp`` kernel, and `MaterialMaps`' upload left running while the frame's
pipelines compile (`submit_upload`, `wait_uploaded`)."""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np
import pytest

from reference.color import srgb_to_linear
from vkrender.gpu.device import Device
from vkrender.gpu_scene.material_maps import MaterialMaps
from vkrender.gpu_scene.textures import GpuTexture, LevelReadback, TextureKernels, host_tables
from vkrender.scene.materials import Material
from vkrender.scene.texture import Texture


@pytest.fixture(scope="module")
def device() -> Iterator[Device]:
    with Device() as d:
        yield d


def _levels(device: Device, gpu: GpuTexture) -> list[np.ndarray]:
    with LevelReadback(device, gpu.image) as rb:
        return rb.read(device)


def _uploaded(device: Device, tex: Texture, host_convert: bool) -> tuple[list[np.ndarray], bool]:
    with TextureKernels(device) as kernels:
        gpu = GpuTexture(device, tex, kernels, host_convert=host_convert)
        try:
            converted = gpu.host_converted
            gpu.upload()
            return _levels(device, gpu), converted
        finally:
            gpu.close()


@pytest.mark.parametrize("fmt", ["rgba8", "rgba8_srgb", "rgba16"])
def test_host_conversion_matches_the_kernel_and_numpy(device, fmt) -> None:
    """Every channel count, sRGB data or linear: mip 0 from the host tables is the numpy
    reference (exact, sRGB decode rounded to 16 bits), and every level matches the
    kernel's within one step of the format (its decode runs in float32)."""
    rng = np.random.default_rng(11)
    for channels, srgb in itertools.product((1, 2, 3, 4), (False, True)):
        if (fmt == "rgba8" and srgb) or (fmt == "rgba8_srgb" and not srgb):
            continue  # decoding into 8 bits, encoding into rgba8_srgb: the kernel's
        pixels = rng.integers(0, 256, (12, 20, channels), dtype=np.uint8)
        tex = Texture.from_array(pixels, format=fmt, srgb=srgb)
        host, converted = _uploaded(device, tex, True)
        kernel, _ = _uploaded(device, tex, False)
        assert converted == (channels != 4 or fmt == "rgba16"), (channels, fmt)
        grey = np.repeat(pixels[..., :1], 3, axis=2)
        rgb = (pixels[..., :3] if channels >= 3 else grey).astype(np.float64) / 255
        alpha = pixels[..., -1:] / 255 if channels in (2, 4) else np.ones((12, 20, 1))
        if fmt == "rgba16" and srgb:
            rgb = srgb_to_linear(rgb)
        top = 255 if fmt != "rgba16" else 65535
        want = np.round(np.concatenate([rgb, alpha], axis=2) * top)
        np.testing.assert_array_equal(host[0], want.astype(host[0].dtype))
        for a, b in zip(host, kernel, strict=True):
            assert np.abs(a.astype(np.int64) - b).max() <= 1, (channels, srgb, fmt)


def test_the_kernel_converts_what_the_tables_cannot() -> None:
    """No table: float and 16-bit data, and linear data encoded into rgba8_srgb."""
    px8 = np.zeros((2, 2, 3), np.uint8)
    assert host_tables(Texture.from_array(px8.astype(np.float32))) is None
    assert host_tables(Texture.from_array(px8.astype(np.uint16))) is None
    assert host_tables(Texture.from_array(px8, format="rgba8_srgb", srgb=False)) is None
    assert host_tables(Texture.from_array(px8, format="rgba16f")) is None


def _material(seed: int) -> Material:
    rng = np.random.default_rng(seed)
    albedo = Texture.from_array(rng.integers(0, 256, (64, 32, 3), dtype=np.uint8), srgb=True)
    rm = Texture.from_array(rng.integers(0, 256, (32, 32, 3), dtype=np.uint8))
    return Material(albedo_texture=albedo, roughness_metallic_texture=rm)


def test_maps_upload_runs_until_their_images_are_taken(device) -> None:
    """The maps' upload is submitted without a wait; taking the images (what a frame that
    samples them does) waits for it, so every level is there: the top level holds the
    texels, the last one the mean colour of the image."""
    material = _material(2)
    maps = MaterialMaps(device, [material])
    try:
        maps.submit_upload()
        assert maps._uploading is not None  # still running, or at least not waited for
        images = maps.images()
        assert maps._uploading is None
        gpu = maps.textures[id(material.roughness_metallic_texture)]
        assert gpu.staging is None  # freed once the upload finished
        levels = _levels(device, gpu)
        assert gpu.image in images
    finally:
        maps.close()
    pixels = material.roughness_metallic_texture.pixels
    np.testing.assert_array_equal(levels[0][..., :3], pixels)
    mean = pixels.reshape(-1, 3).astype(np.float64).mean(axis=0)
    # each halving rounds to the nearest step: half a step a level at most
    assert np.abs(levels[-1][0, 0, :3] - mean).max() <= 0.5 * (len(levels) - 1)


@pytest.mark.parametrize("submit", [True, False], ids=["submitted", "never-submitted"])
def test_maps_closed_before_their_upload_finished(device, submit) -> None:
    """Closed straight after the upload was submitted (or before it ever was): the close
    waits for it before freeing the staging buffers and images (the validation layer,
    on in the tests, would report a buffer freed while in use)."""
    maps = MaterialMaps(device, [_material(3), _material(4)])
    if submit:
        maps.submit_upload()
    maps.close()
    assert maps._uploading is None
