"""The benchmark runs end to end at a small size and its JSON has every field.

Speed is never asserted here; `make bench` measures it. Every row and micro-benchmark runs,
in a few benchmark processes of their own (`--variants` / `--micro` pick the rows each
makes), so that the test runner's workers share them instead of one worker running one
test for minutes; each process is the same command a user runs, with the same small sizes.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FIELDS = {
    "workload",
    "variant",
    "width",
    "height",
    "triangles",
    "lights",
    "frames",
    "ms_median",
    "ms_min",
    "ms_max",
    "gpu_ms",
    "python_cpu_ms",
    "device",
    "driver",
    "host_heap_kept",
}


# The small sizes of every test below: the rows' sizes and counts asserted here follow.
SMALL = [
    "--size", "160x90", "--culling-size", "160x90", "--hiz-sizes", "64x48", "33x17",
    "--occlusion-size", "160x90", "--batch-size", "64x48", "--batch-frames", "4",
    "--batch-rounds", "1", "--batch-scenes", "spheres-1080p", "--path-size", "32x18",
    "--first-frame-side", "32", "--first-frame-runs", "1", "--frames", "2", "--warmup", "1",
]  # fmt: skip


def run_bench(tmp_path: Path, *options: str) -> tuple[subprocess.CompletedProcess, list[dict]]:
    """``python -m vkrender.benchmarks.bench`` at the SMALL sizes with ``options``: the
    finished process and its JSON rows."""
    out = tmp_path / "bench.jsonl"
    proc = subprocess.run(
        [sys.executable, "-m", "vkrender.benchmarks.bench", *SMALL, "--json", str(out), *options],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr
    return proc, [json.loads(line) for line in out.read_text().splitlines()]


def vkrender_rows(rows: list[dict]) -> list[dict]:
    """vkrender's timed rows, each with every field of FIELDS and consistent statistics."""
    ours = [r for r in rows if r.get("renderer", "vkrender") == "vkrender" and "ms_median" in r]
    for r in ours:
        assert FIELDS <= set(r), FIELDS - set(r)
        assert r["frames"] == 2 and r["ms_min"] <= r["ms_median"] <= r["ms_max"]
    return ours


def test_bench_workload_variants_and_peer_write_complete_json(tmp_path):
    proc, rows = run_bench(
        tmp_path, "--micro", "--save", str(tmp_path / "png"), "--peer", "moderngl"
    )
    ours = vkrender_rows(rows)
    variants = {r["variant"] for r in ours if r["workload"] == "spheres-1080p"}
    assert variants == {"forward", "deferred", "forward+readback", "deferred+readback"}
    spheres = [r for r in ours if r["workload"] == "spheres-1080p"]
    assert all(r["triangles"] == 577538 and r["lights"] == 32 for r in spheres)
    deferred = next(r for r in spheres if r["variant"] == "deferred")
    # No light has a range: the full-screen lighting pass, no tile list.
    assert {"gbuffer", "lighting"} == set(deferred["gpu_ms"]) and "lit_tiles" not in deferred
    assert all(r["specialised"] == {"baked_lights": 32, "shared_material": True} for r in spheres)
    peer = [r for r in rows if r.get("renderer") == "moderngl" and r["workload"] == "spheres-1080p"]
    assert {r["variant"] for r in peer} == variants
    for r in peer:
        assert r["image_vs_vkrender"]["mean_abs_lsb"] < 0.5, r["image_vs_vkrender"]
        # Its frames come from two processes of its own: one before ours, one after.
        assert r["peer"]["process"] == "separate" and r["peer"]["runs"] == 2, r["peer"]
        assert r["peer"]["frames_per_run"] == [1, 1] and r["frames"] == 2
        assert not r["peer"]["vulkan_imported"] and not r["peer"]["libvulkan_mapped"]
    for r in spheres:
        assert r["vs_peer"]["process"] == "separate" and r["vs_peer"]["peer"] == "moderngl"
    assert "vs peer" in proc.stdout  # the human table
    assert "moderngl peer run in a separate process" in proc.stdout
    assert sorted(p.name for p in (tmp_path / "png").iterdir()) == [
        "spheres-1080p.deferred.moderngl.png",
        "spheres-1080p.deferred.png",
        "spheres-1080p.forward.moderngl.png",
        "spheres-1080p.forward.png",
    ]


def test_bench_textures_msaa_ao_shadows_rows(tmp_path):
    _, rows = run_bench(
        tmp_path, "--variants", "--micro", "textures", "msaa", "ao", "shadows", "readback-copy"
    )
    ours = vkrender_rows(rows)
    textured = [r for r in ours if r["workload"] == "spheres-1080p-textured"]
    assert {r["variant"] for r in textured} == {"forward", "deferred"}
    assert all(r["vs_untextured"] > 0 and r["untextured_ms_median"] > 0 for r in textured)
    again = [r for r in ours if r["variant"] == "render-again"]
    assert len(again) == 1 and (again[0]["width"], again[0]["height"]) == (480, 360)
    assert again[0]["vs_run_frame"] > 0 and again[0]["first_ms"] > again[0]["ms_median"]
    shadowed = [r for r in ours if r["workload"] == "spheres-1080p-shadows"]
    assert {r["variant"] for r in shadowed} == {"forward", "deferred"}
    assert all(r["vs_unshadowed"] > 0 and r["shadow_casters"] == 4 for r in shadowed)
    ao = {r["variant"]: r for r in ours if r["workload"] == "spheres-1080p-ao"}
    assert set(ao) == {"deferred-gtao", "deferred-ssao"}
    assert all(r["vs_no_ao"] > 0 and 0 < r["ao_share"] < 1 for r in ao.values())
    msaa = [r for r in ours if r["workload"] == "spheres-1080p-msaa"]
    assert {r["variant"] for r in msaa} == {"forward-msaa4"}  # lavapipe offers 1 and 4
    assert all(r["vs_one_sample"] > 0 and r["one_sample_ms_median"] > 0 for r in msaa)
    upload = next(r for r in rows if r["workload"] == "texture-4096-rgba8")
    assert upload["bytes"] == 4096 * 4096 * 4 and upload["levels"] == 13 and upload["ratio"] > 0
    copy = next(r for r in rows if r["workload"] == "readback-rgba8")
    assert copy["bytes"] == 160 * 90 * 4 and copy["ratio"] > 0


def test_bench_ibl_fog_mirror_water_rows(tmp_path):
    _, rows = run_bench(tmp_path, "--variants", "--micro", "ibl", "fog", "mirror", "water")
    ours = vkrender_rows(rows)
    ibl = {r["variant"]: r for r in ours if r["workload"] == "spheres-1080p-ibl"}
    assert set(ibl) == {"prefilter-128", "forward", "deferred", "forward-no-sky", "deferred-no-sky"}
    assert ibl["prefilter-128"]["brdf_table_ms"] > 0 and ibl["prefilter-128"]["levels"] == 6
    assert all(r["vs_no_environment"] > 0 for k, r in ibl.items() if k != "prefilter-128")
    fog = {r["variant"]: r for r in ours if r["workload"] == "spheres-1080p-fog"}
    assert set(fog) == {"forward", "deferred"}
    assert all(r["vs_no_fog"] > 0 and r["no_fog_ms_median"] > 0 for r in fog.values())
    assert all(r["lights"] == 32 for r in fog.values())
    water = [r for r in ours if r["workload"] == "spheres-1080p-water"]
    assert [r["variant"] for r in water] == ["forward"]
    assert all(r["vs_no_water"] > 0 and set(r["gpu_ms"]) == {"forward", "water"} for r in water)
    mirror = [r for r in ours if r["workload"] == "spheres-1080p-mirror"]
    assert [r["variant"] for r in mirror] == ["forward"]
    assert all(r["vs_no_mirror"] > 0 and set(r["gpu_ms"]) == {"forward", "mirror"} for r in mirror)


def test_bench_culling_pyramid_occlusion_brdf_path_rows(tmp_path):
    _, rows = run_bench(
        tmp_path,
        "--variants",
        "--micro",
        "culling",
        "hiz",
        "occlusion",
        "brdf",
        "path",
        "--peer",
        "moderngl",
    )
    ours = vkrender_rows(rows)
    tiled = [r for r in ours if r["variant"] == "deferred-tiled"]
    assert tiled and all(0 < r["lit_tiles"] <= 1 and "tiles" in r["gpu_ms"] for r in tiled)
    culling = {(r["workload"], r["variant"]) for r in ours if r["workload"].startswith("many")}
    assert culling == {
        (f"many-lights-{n}", f"deferred-{c}") for n in (256, 1024) for c in ("tiled", "none")
    }
    assert {r["variant"] for r in ours if r["workload"] == "brdf-evaluate"} == {
        "blinn_phong_normalized",
        "ggx",
    }
    pyramid = {(r["workload"], r["variant"]) for r in ours if r["workload"].startswith("depth")}
    assert pyramid == {
        (f"depth-pyramid-{size}", v)
        for size in ("64x48", "33x17")
        for v in ("gpu-copy", "levels", "single", "levels-after-upload")
    }
    assert all(r["vs_copy_gpu"] > 0 for r in ours if r["workload"].startswith("depth"))
    assert all(
        r["vs_gl"] > 0 and r["vs_numpy"] > 0
        for r in ours
        if r["workload"].startswith("depth") and r["variant"] != "gpu-copy"
    )
    pyramid_peers = {
        (r["renderer"], r["variant"])
        for r in rows
        if r["workload"].startswith("depth") and "renderer" in r
    }
    assert pyramid_peers == {
        ("moderngl", "one-draw-a-level"),
        ("numpy", "host"),
        ("numpy", "host-exact"),
    }
    city = {r["variant"]: r for r in ours if r["workload"] == "occluded-city"}
    assert set(city) == {"forward", "forward-culled"}
    assert city["forward-culled"]["drawn"] < city["forward"]["drawn"] == 2004
    assert city["forward-culled"]["speedup"] > 0
    path = {
        (r["workload"], r["variant"]): r for r in rows if r.get("variant", "").startswith("path")
    }
    assert set(path) == {
        ("spheres-1080p", "path-bvh-build"),
        ("cornell-room", "path-8-bounces"),
        ("spheres-1080p", "path-8-bounces"),
    }
    assert path["spheres-1080p", "path-bvh-build"]["triangles"] == 577538
    assert all(r["rays_per_s"] > 0 for r in path.values() if "rays_per_s" in r)


def test_bench_cubemap_and_aov_rows(tmp_path):
    _, rows = run_bench(tmp_path, "--variants", "--micro", "cubemap", "aovs", "first-frame")
    ours = vkrender_rows(rows)
    cube = {r["variant"] for r in rows if r["workload"] == "cube-room"}
    assert cube == {"vertex", "geometry", "multiview", "six_passes"}
    aovs = {r["variant"]: r for r in ours if r["workload"] == "spheres-1080p-aovs"}
    assert set(aovs) == {
        f"{t}+{a}"
        for t in ("forward", "deferred")
        for a in ("z_depth", "normals", "instance_ids", "alpha", "all")
    }
    assert all(r["vs_colour"] > 0 and r["colour_ms_median"] > 0 for r in aovs.values())
    assert "aov_surfaces" in aovs["forward+all"]["gpu_ms"]
    first = {r["variant"]: r for r in rows if r["workload"] == "first-frame-helmet"}
    assert set(first) == {"cold", "warm"}
    assert all(r["map_side"] == 32 and r["first_frame_ms"] > 0 for r in first.values())


def test_bench_batch_rows(tmp_path):
    _, rows = run_bench(tmp_path, "--variants", "--micro", "batch")
    for scene in ("spheres-1080p",):
        batch = {r["variant"]: r for r in rows if r["workload"] == f"batch-{scene}"}
        assert set(batch) == {"turntable", "sequential", "workers-2"}
        assert all(r["frames"] == 4 and r["identical_frames"] for r in batch.values())
        assert batch["sequential"]["speedup_vs_sequential"]["rendering"] == 1.0
        assert batch["workers-2"]["workers"] == 2 and batch["workers-2"]["lp_num_threads"] == 1
        assert batch["sequential"]["lp_num_threads"] == batch["sequential"]["cpus"]
        assert all(r["setup_s"] >= 0 for k, r in batch.items() if k != "turntable")
        assert all(r["ms_per_frame"]["render"] > 0 for k, r in batch.items() if k != "turntable")
    ceiling = [r for r in rows if r["workload"] == "batch-driver"]
    assert len(ceiling) == 2 and all(r["frames"] == 256 and r["frames_per_s"] > 0 for r in ceiling)
    assert ceiling[1]["frame_bytes"] > ceiling[0]["frame_bytes"]  # 1080p's PNG bytes
