"""The real-scene benchmark's parts: the sample models load in vkrender with the counts the
writer reports, the framing metric on masks whose overlap is known, the rows and ratios
built from known results, and the harness end to end with vkrender's own program (the
peers run in their own venv, by `make bench-peers`; `test_peer_programs` needs it)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from vkrender.benchmarks import real_scenes, sample_models
from vkrender.benchmarks.peers.real_scene_loop import look_at
from vkrender.io import gltf
from vkrender.scene.scene import world_bounds


@pytest.fixture(scope="module")
def models(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    folder = tmp_path_factory.mktemp("models")
    return folder, sample_models.write_models(folder)


def test_helmet_loads_with_its_five_maps(models: tuple[Path, dict]) -> None:
    folder, manifest = models
    info = manifest["models"]["helmet"]
    loaded = gltf.load(folder / info["file"], shadows=False)
    (inst,) = loaded.scene.instances
    assert inst.mesh.triangle_count == info["triangles"] == 2 * 192 * 120
    assert loaded.notes == []
    m = inst.material
    maps = [
        m.albedo_texture,
        m.roughness_metallic_texture,
        m.normal_texture,
        m.occlusion_texture,
        m.emissive_texture,
    ]
    assert info["textures"] == 5
    assert all(t is not None for t in maps)
    assert {t.pixels.shape[:2] for t in maps} == {(2048, 2048)}
    lo, hi = world_bounds(loaded.scene)
    np.testing.assert_allclose([lo, hi], info["bounds"], atol=1e-6)


def test_engine_loads_with_its_nodes_meshes_and_materials(models: tuple[Path, dict]) -> None:
    folder, manifest = models
    info = manifest["models"]["engine"]
    path = folder / info["file"]
    doc = json.loads(path.read_text())
    assert len(doc["nodes"]) == info["nodes"] == 1 + 12 + 12 * 22
    assert len(doc["meshes"]) == info["meshes"] > 100
    assert len(doc["materials"]) == info["materials"] == 12
    loaded = gltf.load(path, shadows=False)
    instances = loaded.scene.instances
    assert len(instances) == 12 * 22
    assert sum(i.mesh.triangle_count for i in instances) == info["triangles"]
    assert len({id(i.mesh) for i in instances}) < len(instances)  # meshes shared by nodes
    assert len({id(i.material) for i in instances}) == 12
    lo, hi = world_bounds(loaded.scene)
    np.testing.assert_allclose([lo, hi], info["bounds"], atol=1e-5)


def test_models_are_deterministic_and_the_folder_is_reused(models: tuple[Path, dict]) -> None:
    folder, manifest = models
    a, b = sample_models.helmet_mesh(5), sample_models.helmet_mesh(5)
    assert np.array_equal(a.positions, b.positions)
    assert not np.array_equal(a.positions, sample_models.helmet_mesh(6).positions)
    maps = sample_models.helmet_maps(5, size=64)
    assert all(np.array_equal(v, sample_models.helmet_maps(5, size=64)[k]) for k, v in maps.items())
    png = folder / "helmet" / "helmet_baseColor.png"
    before = png.stat().st_mtime_ns
    assert sample_models.write_models(folder) == manifest
    assert png.stat().st_mtime_ns == before


def test_iou_of_known_masks() -> None:
    a = np.zeros((20, 30), bool)
    b = np.zeros((20, 30), bool)
    a[0:10, 0:10] = True
    b[5:15, 0:10] = True  # overlap 50 pixels, union 150
    assert real_scenes.iou(a, b) == pytest.approx(1 / 3)
    assert real_scenes.iou(a, a) == 1.0
    assert real_scenes.iou(a, ~a) == 0.0
    assert real_scenes.iou(np.zeros((4, 4), bool), np.zeros((4, 4), bool)) == 1.0
    with pytest.raises(ValueError, match="different shapes"):
        real_scenes.iou(a, b[:, :5])


def test_silhouette_and_mean_colour_read_alpha() -> None:
    image = np.zeros((4, 4, 4), np.uint8)
    image[:2, :, :3] = (10, 20, 30)
    image[:2, :, 3] = 255
    image[2:, :, :3] = 200  # colour on the background does not count
    assert real_scenes.silhouette(image).sum() == 8
    assert real_scenes.mean_rgb(image) == [10.0, 20.0, 30.0]
    assert real_scenes.mean_rgb(np.zeros((2, 2, 4), np.uint8)) == []
    with pytest.raises(ValueError, match="RGBA"):
        real_scenes.silhouette(image[..., :3])


def _result(library: str, samples: int, ms: float, first: float) -> dict:
    return {
        "library": library,
        "version": "1",
        "device": "cpu",
        "model": "helmet",
        "samples": samples,
        "width": 64,
        "height": 48,
        "ms_median": ms,
        "ms_min": ms / 2,
        "first_frame_s": first,
        "load_s": first / 2,
        "import_s": 0.1,
        "frames": 5,
    }


def test_rows_and_ratios_from_known_results() -> None:
    row = real_scenes.combine_runs(
        [_result("pygfx", 1, 30.0, 2.0), _result("pygfx", 1, 10.0, 4.0), _result("pygfx", 1, 20, 3)]
    )
    assert (row["ms_median"], row["first_frame_s"], row["ms_min"]) == (20.0, 3.0, 5.0)
    assert (row["size"], row["frames"], row["runs"]) == ("64x48", 15, 3)
    rows = [
        real_scenes.combine_runs([_result("vkrender", 1, 10.0, 2.0)]),
        real_scenes.combine_runs([_result("vkrender", 4, 30.0, 2.0)]),
        row,
        real_scenes.combine_runs([_result("pyrender", 4, 60.0, 1.0)]),
    ]
    ratios = {(q["peer"], q["peer_samples"]): q for q in real_scenes.ratio_rows(rows)}
    assert ratios[("pygfx", 1)]["steady_ratio"] == 0.5
    assert ratios[("pygfx", 1)]["first_frame_ratio"] == pytest.approx(2 / 3, abs=1e-3)
    assert ratios[("pyrender", 4)]["vkrender_samples"] == 4
    assert ratios[("pyrender", 4)]["steady_ratio"] == 0.5
    text = real_scenes.table(rows)
    assert "| helmet | 64x48 | vkrender 1 / pygfx 1 | 0.50× | 0.67× |" in text
    assert real_scenes.plan(["vkrender", "pygfx"], [1, 4]) == [
        ("vkrender", 1),
        ("pygfx", 1),
        ("vkrender", 4),
    ]


def test_orbit_cameras_and_look_at_agree_with_vkrender() -> None:
    cameras = real_scenes.orbit_cameras([[-1, -1, -1], [1, 1, 1]], 64, 48, steps=4)
    assert len(cameras) == 4
    for c in cameras:
        m = look_at(c)
        eye, target = np.array(c["eye"]), np.array(c["target"])
        forward = (target - eye) / np.linalg.norm(target - eye)
        np.testing.assert_allclose(m[:3, 3], eye)
        np.testing.assert_allclose(-m[:3, 2], forward, atol=1e-12)  # OpenGL looks down -Z
        np.testing.assert_allclose(m[:3, :3].T @ m[:3, :3], np.eye(3), atol=1e-12)
        assert m[1, 1] > 0  # up stays up
    assert math.isclose(cameras[0]["fov_y_deg"], 45.0)


def test_vkrender_program_runs_as_the_peers_do(models: tuple[Path, dict], tmp_path: Path) -> None:
    """vkrender's program in its own process: timings present, the image the size asked,
    its silhouette the model's (the orbit frames the bounds), no validation messages."""
    folder, manifest = models
    info = manifest["models"]["engine"]
    cameras = tmp_path / "cameras.json"
    cameras.write_text(json.dumps(real_scenes.orbit_cameras(info["bounds"], 96, 64)))
    result, image = real_scenes.run_program(
        "vkrender", folder / info["file"], (96, 64), cameras, frames=2, warmup=1
    )
    assert image.shape == (64, 96, 4) and image.dtype == np.uint8
    assert result["validation"] and result["validation_messages"] == []
    assert result["first_frame_s"] >= result["load_s"] > 0 and result["ms_median"] > 0
    parts = result["parts_s"]
    assert set(parts) == {"gltf_load", "renderer", "prepare", "first_render"}
    load_parts = parts["gltf_load"] + parts["renderer"] + parts["prepare"]
    assert load_parts <= result["load_s"] + 1e-3  # the parts are inside the load
    assert result["load_s"] + parts["first_render"] == pytest.approx(
        result["first_frame_s"], abs=2e-3
    )
    coverage = real_scenes.silhouette(image).mean()
    assert 0.05 < coverage < 0.9
    row = real_scenes.combine_runs([result])
    real_scenes.framing(row, image, image)
    assert row["iou_vs_vkrender"] == 1.0 and len(row["mean_rgb"]) == 3


def test_misframed_peer_rows_are_named() -> None:
    """The benchmark exits 1 naming each peer row whose silhouette IoU is under 0.98 (the
    peers' own framing is checked by every run of `bench --real-scenes`, where their venv is)."""
    rows = [
        {"library": "vkrender", "model": "helmet", "size": "96x64"},
        {"library": "pygfx", "model": "helmet", "size": "96x64", "iou_vs_vkrender": 0.9801},
        {"library": "pyrender", "model": "helmet", "size": "96x64", "iou_vs_vkrender": 0.97},
    ]
    assert real_scenes.misframed_rows(rows) == ["pyrender helmet 96x64 (IoU 0.970)"]
    assert real_scenes.misframed_rows(rows[:2]) == []
