"""The glTF loader decodes a document's material images ahead, in threads
(`MaterialReader.prefetch`): the same pixels and the same errors as one by one, and never
more decoded ahead than the load's byte limit allows."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest

from vkrender.errors import SceneFileError
from vkrender.io import gltf_accessors, gltf_materials
from vkrender.io.gltf import load
from vkrender.io.gltf_writer import GltfWriter
from vkrender.scene.geometry import plane


def _maps(seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [
        rng.integers(0, 256, (16, 24, 3), dtype=np.uint8),
        rng.integers(0, 256, (8, 8, 4), dtype=np.uint8),
        rng.integers(0, 256, (32, 16, 3), dtype=np.uint8),
    ]


def _document(folder: Path, maps: list[np.ndarray]) -> Path:
    """One plane whose material has three maps: two PNG files beside the document, one
    embedded in its buffer."""
    w = GltfWriter()
    base = w.texture(w.image_png(maps[0], "base.png"))
    mr = w.texture(w.image_png(maps[1]))  # embedded
    normal = w.texture(w.image_png(maps[2], "normal.png"))
    pbr = w.lib.PbrMetallicRoughness(
        baseColorTexture=w.lib.TextureInfo(index=base),
        metallicRoughnessTexture=w.lib.TextureInfo(index=mr),
    )
    mat = w.material(
        name="m", pbrMetallicRoughness=pbr, normalTexture=w.lib.NormalMaterialTexture(index=normal)
    )
    w.node(mesh=w.mesh(plane(2.0), mat), name="plane")
    return w.save(folder / "maps.gltf")


def _one_by_one(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(gltf_materials.MaterialReader, "prefetch", lambda self: None)


def test_prefetched_pixels_are_the_files_pixels(tmp_path, monkeypatch) -> None:
    """The three images are decoded in worker threads, and the maps hold their pixels."""
    maps = _maps(3)
    threads: list[str] = []
    real = gltf_materials._decode
    record = lambda s: threads.append(threading.current_thread().name) or real(s)  # noqa: E731
    monkeypatch.setattr(gltf_materials, "_decode", record)
    material = load(_document(tmp_path, maps)).scene.instances[0].material
    assert len(threads) == 3 and threading.main_thread().name not in threads
    assert material.albedo_texture is not None and material.normal_texture is not None
    assert material.roughness_metallic_texture is not None
    np.testing.assert_array_equal(material.albedo_texture.pixels[..., :3], maps[0])
    np.testing.assert_array_equal(material.roughness_metallic_texture.pixels, maps[1])
    np.testing.assert_array_equal(material.normal_texture.pixels[..., :3], maps[2])


def test_a_broken_image_fails_as_without_prefetch(tmp_path, monkeypatch) -> None:
    file = _document(tmp_path, _maps(4))
    (tmp_path / "normal.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(40))
    with pytest.raises(SceneFileError) as ahead:
        load(file)
    _one_by_one(monkeypatch)
    with pytest.raises(SceneFileError) as serial:
        load(file)
    assert str(ahead.value) == str(serial.value)
    assert "image 2" in str(ahead.value)


def test_nothing_is_decoded_ahead_past_the_byte_limit(tmp_path, monkeypatch) -> None:
    """With a limit that the buffer and the first image's pixels nearly reach, the load
    decodes the first image, charges it and fails naming the second, as one by one: the
    prefetch decoded nothing ahead."""
    file = _document(tmp_path, _maps(5))
    decodes: list[object] = []
    real = gltf_materials._decode
    monkeypatch.setattr(gltf_materials, "_decode", lambda s: decodes.append(s) or real(s))
    buffer_bytes = (tmp_path / "maps.bin").stat().st_size
    limit = buffer_bytes + 16 * 24 * 3 + 100
    monkeypatch.setattr(gltf_accessors, "MAX_DECODED_BYTES", limit)
    monkeypatch.setattr(gltf_materials, "MAX_DECODED_BYTES", limit)
    with pytest.raises(SceneFileError, match="image 1: decoding it brings"):
        load(file)
    assert len(decodes) == 2
