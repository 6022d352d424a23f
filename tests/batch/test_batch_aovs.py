"""Batch job files with AOVs and camera files: every file written, listed and checksummed
in the manifest, each AOV the same as a frame rendered directly."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from vkrender import Camera
from vkrender.batch import JobFileError, jobs, render_many
from vkrender.io.gltf_assets import nested_hierarchy
from vkrender.renderer import Renderer

JOB = """
name = "data"
scenes = [{{ path = "nested.gltf", name = "nested" }}]
size = [48, 32]
format = {format}
aovs = ["instance_ids", "z_depth", "alpha"]
background = "transparent"
camera_json = true
[[views.camera]]
name = "front"
eye = [0.5, 1.0, 5.0]
target = [0.0, 0.5, 0.0]
"""


@pytest.mark.parametrize("fmt", ["png", "exr"])
def test_job_writes_and_checksums_every_aov(tmp_path: Path, fmt: str) -> None:
    nested_hierarchy(tmp_path / "nested.gltf")
    (tmp_path / "job.toml").write_text(JOB.format(format=f'"{fmt}"'))
    job = jobs.load(tmp_path / "job.toml")
    (shot,) = job.shots
    stem = "data/nested/48x32-forward/front"
    expected = [f"{stem}.{fmt}"]
    if fmt == "png":
        expected += [f"{stem}.{a}.npy" for a in ("z_depth", "instance_ids", "alpha")]
    assert list(shot.files) == [*expected, f"{stem}.camera.json"]
    out = tmp_path / "out"
    result = render_many([job], out, workers=1, progress=False)
    assert not result.failed
    entries = [json.loads(line) for line in (out / "manifest.jsonl").read_text().splitlines()]
    assert sorted(e["file"] for e in entries) == sorted(shot.files)
    for e in entries:
        assert hashlib.sha256((out / e["file"]).read_bytes()).hexdigest() == e["sha256"]
    camera = Camera(eye=(0.5, 1.0, 5.0), target=(0.0, 0.5, 0.0))
    record = json.loads((out / f"{stem}.camera.json").read_text())
    np.testing.assert_allclose(record["K"], camera.intrinsics(48, 32), atol=1e-12)
    if fmt == "png":
        from vkrender.io import gltf

        scene = gltf.load(tmp_path / "nested.gltf").scene
        with Renderer(48, 32, validation=True, background="transparent") as r:
            direct = r.render(scene, camera, aovs=("z_depth", "instance_ids", "alpha"))
        for a in ("z_depth", "instance_ids", "alpha"):
            np.testing.assert_array_equal(np.load(out / f"{stem}.{a}.npy"), getattr(direct, a))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ('aovs = ["depth"]', "aovs\\[0\\]: expected one of z_depth"),
        ('aovs = ["alpha"]\nbackground = "scene"', "alpha"),
        ('background = "white"', "background"),
    ],
)
def test_bad_aov_job_is_refused(tmp_path: Path, change: str, message: str) -> None:
    nested_hierarchy(tmp_path / "nested.gltf")
    path = tmp_path / "job.toml"
    path.write_text(f'scenes = ["nested.gltf"]\n{change}\n')
    with pytest.raises(JobFileError, match=message):
        jobs.load(path)
