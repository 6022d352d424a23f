"""`vkrender batch` without a cluster: job files, stable names, the manifest, in-process
rendering against plain `Renderer.render` + `Frame.save`, and the errors a user meets
before anything renders (the Ray cluster tests are in test_batch_cluster.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from reference.batch import TRANSPARENT_SCENE, reference_bytes
from vkrender.batch import BatchError, JobFileError, jobs, render_many
from vkrender.batch import driver as batch_driver
from vkrender.batch.manifest import Manifest
from vkrender.io import scene_sources
from vkrender.renderer import Renderer


def write_job(folder: Path, text: str, name: str = "job.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


# -- job files ------------------------------------------------------------------------------


def test_job_expands_to_stably_named_shots(tmp_path: Path) -> None:
    (tmp_path / "glass.toml").write_text(TRANSPARENT_SCENE)
    path = write_job(
        tmp_path,
        """
        name = "sweep"
        scenes = ["default", { path = "glass.toml", name = "glass-scene" }]
        size = [[64, 48], [32, 32]]
        technique = ["forward", "deferred"]
        format = ["png", "npy"]
        [views]
        orbit = 3
        [[views.camera]]
        name = "front"
        eye = [0.0, 1.0, 6.0]
        target = [0.0, 1.0, 0.0]
        """,
    )
    job = jobs.load(path)
    assert job.name == "sweep"
    assert len(job.shots) == 2 * 2 * 2 * 4  # scenes x sizes x techniques x views
    names = [f for shot in job.shots for f in shot.files]
    assert len(set(names)) == len(names) == 2 * len(job.shots)
    assert "sweep/glass-scene/32x32-deferred/front.npy" in names
    assert "sweep/default/64x48-forward/view_002.png" in names
    assert jobs.load(path).shots == job.shots  # the same file, the same names
    assert job.shots[0].readback is True  # npy needs the linear image


def test_job_without_views_uses_each_scenes_camera(tmp_path: Path) -> None:
    job = jobs.load(write_job(tmp_path, 'scenes = ["spheres-1080p"]\n'))
    assert [s.files for s in job.shots] == [("job/spheres-1080p/320x240-forward/camera.png",)]
    assert job.shots[0].readback == "color"


@pytest.mark.parametrize(
    "text, problem",
    [
        ('scenes = ["missing.glb"]', "scenes[0] 'missing.glb': file not found"),
        ('scenes = ["default.txt"]', "neither a .gltf, .glb, .obj or .toml file"),
        ("scenes = []", "scenes: empty"),
        ('scenes = "default"', "scenes: expected an array"),
        ('scenes = ["default"]\nsize = [0, 10]', "size: expected [width, height]"),
        ('scenes = ["default"]\ntechnique = "raytraced"', "technique: expected one of"),
        ('scenes = ["default"]\nformat = "tiff"', "format: expected one of png, jpg, exr, npy"),
        ('scenes = ["default"]\nmsaa = 3', "msaa: expected one of 1, 2, 4, 8, 16"),
        ('scenes = ["default"]\ncolour = 1', "colour: unknown key"),
        ('scenes = ["default"]\n[views]\norbit = 0', "views.orbit: expected at least 1"),
        ('scenes = ["default", "default"]', "also 'default''s; give one of them a name"),
        ('scenes = ["default"]\nname = "a/b"', "name: 'a/b' is not a usable folder name"),
        (
            'scenes = ["default"]\n[[views.camera]]\neye = [0, 1, 0]\ntarget = [0, 1, 0]',
            "views.camera[0]:",
        ),
        (
            'scenes = ["default"]\ntechnique = "deferred"\nshading = "flat"',
            "exists only with technique 'forward'",
        ),
        ("scenes = [", "not valid TOML"),
    ],
)
def test_bad_job_file_names_file_and_problem(tmp_path: Path, text: str, problem: str) -> None:
    path = write_job(tmp_path, text)
    with pytest.raises(JobFileError) as info:
        jobs.load(path)
    assert str(info.value).startswith(str(path))
    assert problem in str(info.value)


def test_two_jobs_with_one_name_are_refused(tmp_path: Path) -> None:
    a = write_job(tmp_path, 'name = "same"\nscenes = ["default"]', "a.toml")
    b = write_job(tmp_path, 'name = "same"\nscenes = ["spheres-1080p"]', "b.toml")
    with pytest.raises(JobFileError, match="job name 'same' is also"):
        jobs.load_all([a, b])


def test_missing_scene_fails_before_any_worker(tmp_path: Path, monkeypatch) -> None:
    (tmp_path / "there.glb").write_bytes(b"")
    path = write_job(tmp_path, 'scenes = ["default", "there.glb", "models/gone.gltf"]')
    made = []
    monkeypatch.setattr(batch_driver, "RayPool", lambda *a, **k: made.append(a))
    monkeypatch.setattr(batch_driver, "InProcessPool", lambda *a, **k: made.append(a))
    with pytest.raises(JobFileError) as info:
        render_many([path], tmp_path / "out", workers=2)
    assert str(path) in str(info.value) and "'models/gone.gltf': file not found" in str(info.value)
    assert made == [] and not (tmp_path / "out").exists()


# -- rendering in-process -------------------------------------------------------------------


def test_in_process_batch_matches_render_and_reruns_nothing(tmp_path: Path) -> None:
    (tmp_path / "glass.toml").write_text(TRANSPARENT_SCENE)
    path = write_job(
        tmp_path,
        """
        scenes = ["spheres-1080p", "glass.toml"]
        size = [96, 64]
        [views]
        orbit = 3
        """,
    )
    out = tmp_path / "out"
    result = render_many([path], out, workers=1, progress=False)
    assert (result.rendered, result.skipped, result.failed) == (6, 0, {})
    job = jobs.load(path)
    manifest = Manifest(out)
    assert sorted(manifest.entries) == sorted(f for s in job.shots for f in s.files)
    for shot in job.shots:
        data = (out / shot.files[0]).read_bytes()
        # the glass scene is transparent: prepared again per view, as a fresh render is
        assert data == reference_bytes(shot.scene.source, shot.view, (96, 64), tmp_path), shot
        assert manifest.done(shot.files[0])
    assert not list(out.rglob("*.tmp"))
    again = render_many([path], out, workers=1, progress=False)
    assert (again.rendered, again.skipped) == (0, 6)


def test_rerun_renders_only_missing_or_changed_files(tmp_path: Path) -> None:
    path = write_job(tmp_path, 'scenes = ["spheres-1080p"]\nsize = [64, 48]\n[views]\norbit = 4')
    out = tmp_path / "out"
    render_many([path], out, workers=1, progress=False)
    files = sorted(Manifest(out).entries)
    good = (out / files[1]).read_bytes()
    (out / files[0]).unlink()
    (out / files[1]).write_bytes(b"not a png")
    with (out / "manifest.jsonl").open("a") as f:
        f.write('{"file": "job/spheres-10')  # a line a crash cut short
    result = render_many([path], out, workers=1, progress=False)
    assert (result.rendered, result.skipped) == (2, 2)
    assert (out / files[1]).read_bytes() == good
    lines = (out / "manifest.jsonl").read_text().splitlines()
    assert sum(1 for line in lines if line.startswith("{") and line.endswith("}")) == 6
    assert Manifest(out).ignored == 1 and all(Manifest(out).done(f) for f in files)


def test_linear_formats_hold_the_frames_radiance(tmp_path: Path) -> None:
    path = write_job(
        tmp_path, 'scenes = ["spheres-1080p"]\nsize = [48, 32]\nformat = ["npy", "exr"]'
    )
    out = tmp_path / "out"
    render_many([path], out, workers=1, progress=False)
    loaded = scene_sources.load("spheres-1080p")
    with Renderer(48, 32) as renderer:
        frame = renderer.render(loaded.scene, loaded.camera)
    stored = np.load(out / "job/spheres-1080p/48x32-forward/camera.npy")
    np.testing.assert_array_equal(stored, frame.linear)
    frame.save(tmp_path / "ref.exr")
    exr = (out / "job/spheres-1080p/48x32-forward/camera.exr").read_bytes()
    assert exr == (tmp_path / "ref.exr").read_bytes()


# -- the command line and its errors ----------------------------------------------------------


def run_cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "vkrender", "batch", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_cli_batch_in_process_and_rerun(tmp_path: Path) -> None:
    path = write_job(tmp_path, 'scenes = ["spheres-1080p"]\nsize = [64, 48]\n[views]\norbit = 2')
    first = run_cli(str(path), "-o", str(tmp_path / "out"), "--workers", "1")
    assert first.returncode == 0, first.stderr
    assert "rendered 2 frames" in first.stdout and "frames/s" in first.stdout
    assert "batch: 100%" in first.stderr and "2/2" in first.stderr  # the progress bar
    again = run_cli(str(path), "-o", str(tmp_path / "out"), "--workers", "1")
    assert again.returncode == 0 and "nothing to render: all 2 frames" in again.stdout


def test_cli_report_says_where_the_time_went(tmp_path: Path) -> None:
    path = write_job(tmp_path, 'scenes = ["spheres-1080p"]\nsize = [64, 48]\n[views]\norbit = 3')
    report = tmp_path / "report.json"
    proc = run_cli(str(path), "-o", str(tmp_path / "out"), "--workers", "1", "--quiet",
                   "--report", str(report))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    data = json.loads(report.read_text())
    assert data["rendered"] == 3 and data["skipped"] == 0 and data["failed"] == {}
    assert data["workers"] == 1 and data["restarted"] == 0
    assert set(data["seconds"]) == set(batch_driver.PHASES)
    seconds = data["seconds"]
    # One renderer opened and one scene prepared for the three views; every frame rendered,
    # encoded and written; the phases fit in the batch's wall time.
    assert seconds["open"] > 0 and seconds["prepare"] > 0 and seconds["render"] > 0
    assert seconds["encode"] > 0 and seconds["write"] > 0
    assert sum(seconds.values()) <= data["elapsed"]
    assert data["frames_per_second"] == pytest.approx(3 / data["elapsed"])


def test_unreachable_address_is_refused_before_any_work(tmp_path: Path) -> None:
    """An address nothing listens on ends the command with one error and no output folder
    (how long the check takes is the benchmark's business; a hang fails by run_cli's
    timeout)."""
    path = write_job(tmp_path, 'scenes = ["spheres-1080p"]')
    proc = run_cli(str(path), "-o", str(tmp_path / "out"), "--address", "127.0.0.1:9")
    assert proc.returncode == 2
    assert "cannot reach the Ray cluster at '127.0.0.1:9'" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "out" / "job").exists()


@pytest.fixture
def listener():
    """A TCP server on a free loopback port that answers each connection with ``reply``
    (None: accepts and says nothing); yields a function setting the reply, and the port."""
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    state = {"reply": None}
    opened: list[socket.socket] = []

    def serve() -> None:
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            opened.append(conn)
            if state["reply"] is not None:
                conn.sendall(state["reply"])

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield lambda reply: state.update(reply=reply), server.getsockname()[1]
    server.close()
    for conn in opened:
        conn.close()


@pytest.mark.parametrize(
    ("reply", "problem"),
    [
        (None, "no answer within 1 s"),  # a port that accepts and stays silent
        (b"HTTP/1.1 400 Bad Request\r\n\r\n", "an answer that is not gRPC"),  # a web server
    ],
)
def test_address_that_is_not_a_ray_head_is_refused(listener, reply, problem) -> None:
    from vkrender.batch.pools import check_reachable

    set_reply, port = listener
    set_reply(reply)
    with pytest.raises(BatchError) as err:
        check_reachable(f"127.0.0.1:{port}", timeout=1.0)
    assert f"'127.0.0.1:{port}' accepts connections but is not a Ray cluster's head" in str(
        err.value
    )
    assert problem in str(err.value) and "6379 by default" in str(err.value)


def test_a_grpc_server_passes_the_address_check(listener) -> None:
    from vkrender.batch.pools import check_reachable

    set_reply, port = listener
    set_reply(bytes([0, 0, 0, 4, 0, 0, 0, 0, 0]))  # an HTTP/2 SETTINGS frame, as gRPC sends
    check_reachable(f"127.0.0.1:{port}", timeout=1.0)


def test_address_that_is_not_host_port_is_refused(tmp_path: Path) -> None:
    path = write_job(tmp_path, 'scenes = ["spheres-1080p"]')
    with pytest.raises(BatchError, match="expected HOST:PORT"):
        render_many([path], tmp_path / "out", address="localhost", progress=False)


def test_without_ray_batch_says_what_to_install(tmp_path: Path, monkeypatch) -> None:
    path = write_job(tmp_path, 'scenes = ["spheres-1080p"]\nsize = [32, 32]')
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray fails, as when not installed
    with pytest.raises(BatchError, match=r"pip install 'vkrender\[cluster\]'"):
        render_many([path], tmp_path / "out", workers=2, progress=False)
    result = render_many([path], tmp_path / "out", workers=1, progress=False)
    assert result.rendered == 1  # --workers 1 needs no Ray


def test_workers_spread_over_scenes_then_help_finish_them() -> None:
    from collections import deque

    from vkrender.batch.pools import take_chunk

    queue = deque([("A1", 0), ("A2", 0), ("A3", 0), ("B1", 0), ("C1", 0), ("C2", 1)])
    holds: list[str | None] = [None, None, None]

    def take(worker: int) -> str | None:
        got = take_chunk(queue, worker, holds, lambda chunk: chunk[0])
        if got is None:
            return None
        holds[worker] = got[0][0]
        return got[0]

    # Each worker starts on a scene no other holds, so each scene is prepared once ...
    assert [take(0), take(1), take(2)] == ["A1", "B1", "C1"]
    # ... and keeps to it while it has chunks (a retried chunk keeps its attempt).
    assert queue[-1] == ("C2", 1) and take(2) == "C2"
    # With its scene done and every other scene held, a worker helps finish the first.
    assert [take(1), take(0), take(2), take(0)] == ["A2", "A3", None, None]


def test_manifest_lines_are_json_with_checksums(tmp_path: Path) -> None:
    path = write_job(tmp_path, 'scenes = ["spheres-1080p"]\nsize = [32, 32]')
    render_many([path], tmp_path / "out", workers=1, progress=False)
    (line,) = (tmp_path / "out" / "manifest.jsonl").read_text().splitlines()
    entry = json.loads(line)
    import hashlib

    data = (tmp_path / "out" / entry["file"]).read_bytes()
    assert entry["sha256"] == hashlib.sha256(data).hexdigest() and entry["bytes"] == len(data)
    assert (entry["job"], entry["scene"], entry["view"]) == ("job", "spheres-1080p", "camera")
    assert entry["worker"] == os.getpid()  # the process that rendered it: in-process here


def test_scene_notes_reach_the_batch_result(tmp_path: Path) -> None:
    """What a glTF's loader left out is kept per scene in the result (and its report)."""
    from vkrender.io import gltf_assets

    path = gltf_assets.vertex_colored(tmp_path / "colors.gltf")
    doc = json.loads(path.read_text())
    doc["extensionsUsed"] = ["KHR_materials_sheen"]
    path.write_text(json.dumps(doc))
    result = batch_driver.BatchResult()
    loaded = batch_driver._load_scene(result)(jobs.SceneRef(str(path), "colors"))
    assert "extension KHR_materials_sheen is not read" in loaded.notes
    assert result.notes == {str(path): loaded.notes}
    assert result.as_dict()["notes"] == result.notes


def test_allowed_folders_reach_the_scene_files_a_batch_loads(tmp_path: Path) -> None:
    """A scene file reads only its own folder tree in a batch too; ``allowed`` (the CLI's
    --allow-path) widens it for the whole batch, as for ``render``."""
    shared = tmp_path / "shared"
    shared.mkdir()
    (shared / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    (scenes / "tri.toml").write_text('[[objects]]\nshape = "obj"\npath = "../shared/tri.obj"\n')
    path = write_job(scenes, 'scenes = ["tri.toml"]\nsize = [32, 24]\n')
    with pytest.raises(BatchError, match=r"tri\.toml: objects\[0\]\.path: .*outside"):
        render_many([path], tmp_path / "refused", workers=1, progress=False)
    result = render_many([path], tmp_path / "out", workers=1, progress=False, allowed=[shared])
    assert (result.rendered, result.failed) == (1, {})
    proc = run_cli(
        str(path), "-o", str(tmp_path / "cli"), "--workers", "1", "--quiet",
        "--allow-path", str(shared),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
