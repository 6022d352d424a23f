"""`vkrender batch` on real Ray clusters: two nodes started with ``ray start``, a worker
killed mid-batch, Ctrl-C on a local Ray, each compared with frames rendered sequentially
in this process.

Every cluster runs inside private PID, mount and network namespaces (``unshare --net
--pid --fork --mount``, with a /proc of its own) whose only interface is loopback: Ray
then names its nodes 127.0.0.1, no traffic can leave the machine, and every process Ray
starts dies with the namespace's first process when the script ends, also when a test
fails or times out.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from reference.batch import TRANSPARENT_SCENE, reference_bytes
from vkrender.batch import jobs
from vkrender.batch.manifest import Manifest
from vkrender.io.gltf_assets import nested_hierarchy
from vkrender.renderer import Renderer

PORT = 6390
SIZE = (160, 120)
CLUSTER = f"""
set -u
ip link set lo up
export RAY_AUTH_TOKEN=$("$PY" -c "import secrets; print(secrets.token_hex(32))")
RAY="$(dirname "$PY")/ray"
stop() {{ "$RAY" stop --force > /dev/null 2>&1; }}
trap stop EXIT
"$RAY" start --head --num-cpus 1 --port {PORT} --include-dashboard=false \\
    --disable-usage-stats --temp-dir "$RAYTMP" > "$LOG" 2>&1 || {{ cat "$LOG"; exit 90; }}
"$RAY" start --address 127.0.0.1:{PORT} --num-cpus 1 --disable-usage-stats \\
    >> "$LOG" 2>&1 || {{ cat "$LOG"; exit 91; }}
batch() {{ "$PY" -m vkrender batch "$JOB" -o "$OUT" --quiet "$@"; }}
"""

# The namespace's own /proc, so that pgrep and `ray stop` see only its processes. What
# `unshare --mount-proc` does, except where / is not a mount point (a chroot), in which
# case it cannot make / private and fails: then /proc alone is made private before the
# new proc is mounted over it, so the mount never propagates out of the namespace.
OWN_PROC = """
mount --make-rprivate / 2> /dev/null || mount --make-private /proc || exit 92
mount -t proc proc /proc || exit 93
"""


def in_private_namespace(script: str, tmp: Path, timeout: float = 240, **env: str):
    """Run bash ``script`` as the first process of new PID and network namespaces with
    only loopback (see the module docstring); ``env`` adds variables."""
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        pytest.fail("the cluster tests need unshare (util-linux) and ip (iproute2)")
    raytmp = (
        Path("/tmp") / f"vkr-ray-{os.getpid()}-{tmp.name[-12:]}"
    )  # Ray's socket paths stay short
    raytmp.mkdir()
    variables = dict(
        os.environ, PY=sys.executable, RAYTMP=str(raytmp), LOG=str(tmp / "ray.log"), **env
    )
    try:
        return subprocess.run(
            [
                "unshare",
                "--net",
                "--pid",
                "--fork",
                "--mount",
                "--propagation",
                "unchanged",
                "bash",
                "-c",
                OWN_PROC + script,
            ],  # fmt: skip
            env=variables,
            capture_output=True,
            text=True,
            timeout=timeout,
            preexec_fn=_default_sigint,
        )
    finally:
        shutil.rmtree(raytmp, ignore_errors=True)


def _default_sigint() -> None:
    """SIGINT back to its default in the namespace's processes: a test-suite started in
    the background by a non-interactive shell (a CI runner, `make test &`) inherits it
    ignored, which no shell can undo, and the Ctrl-C test would then interrupt nothing."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.fixture(scope="module")
def three_scenes(tmp_path_factory) -> tuple[Path, jobs.Job, dict[str, bytes]]:
    """A job of 3 scenes × 8 orbit views (the default scene, a glTF hierarchy and a scene
    with a transparent sphere) and each frame's bytes rendered sequentially here."""
    folder = tmp_path_factory.mktemp("batch-job")
    nested_hierarchy(folder / "hierarchy.glb", embed=True)
    (folder / "glass.toml").write_text(TRANSPARENT_SCENE)
    path = folder / "three.toml"
    path.write_text(
        'scenes = ["default", "hierarchy.glb", "glass.toml"]\n'
        f"size = [{SIZE[0]}, {SIZE[1]}]\n[views]\norbit = 8\n"
    )
    job = jobs.load(path)
    with Renderer(*SIZE) as renderer:
        expected = {
            shot.files[0]: reference_bytes(shot.scene.source, shot.view, SIZE, folder, renderer)
            for shot in job.shots
        }
    return path, job, expected


def check_batch(out: Path, job: jobs.Job, expected: dict[str, bytes]) -> None:
    """Every frame once, byte-identical to the sequential render, in the manifest."""
    written = sorted(str(p.relative_to(out)) for p in out.rglob("*.png"))
    assert written == sorted(expected), "each frame exactly once, nothing else"
    assert not list(out.rglob("*.tmp")), "no temporary file left behind"
    for file, data in expected.items():
        assert (out / file).read_bytes() == data, f"{file} differs from the sequential render"
    lines = [json.loads(line) for line in (out / "manifest.jsonl").read_text().splitlines()]
    assert sorted(entry["file"] for entry in lines) == sorted(expected), "each once"
    assert all(Manifest(out).done(file) for file in expected)


def test_two_node_cluster_renders_each_frame_once(three_scenes, tmp_path: Path) -> None:
    path, job, expected = three_scenes
    assert len(job.shots) == 24
    out = tmp_path / "out"
    script = CLUSTER + f"batch --address 127.0.0.1:{PORT}\n" + '"$RAY" status > "$LOG.status"\n'
    proc = in_private_namespace(script, tmp_path, JOB=str(path), OUT=str(out))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "rendered 24 frames" in proc.stdout and "on 2 worker(s)" in proc.stdout
    status = (tmp_path / "ray.log.status").read_text()
    active = status.split("Active:")[1].split("Pending:")[0]
    assert active.count("node_") == 2, status  # the head and the second node
    check_batch(out, job, expected)
    workers = [e["worker"] for e in Manifest(out).entries.values()]
    assert len(set(workers)) == 2, "both nodes' workers rendered frames"


def test_killed_worker_is_replaced_and_nothing_is_lost(three_scenes, tmp_path: Path) -> None:
    path, job, expected = three_scenes
    out = tmp_path / "out"
    script = (
        CLUSTER
        + f"""
batch --address 127.0.0.1:{PORT} > "$OUT.first" 2>&1 &
first=$!
for i in $(seq 1200); do [ -s "$OUT/manifest.jsonl" ] && break; sleep 0.05; done
victim=$(pgrep -f '^ray::_Actor' | head -n 1)
[ -n "$victim" ] && kill -9 "$victim" && echo "killed $victim"
wait $first; echo "first exit $?"
batch --address 127.0.0.1:{PORT}; echo "second exit $?"
"""
    )
    proc = in_private_namespace(script, tmp_path, JOB=str(path), OUT=str(out))
    first = Path(f"{out}.first").read_text()
    assert "killed " in proc.stdout, proc.stdout + proc.stderr + first
    assert "first exit 0" in proc.stdout, first
    assert "rendered 24 frames" in first, first  # the first run finished every frame
    assert "worker(s) restarted" in first, "the killed worker came back and took its chunk"
    assert "second exit 0" in proc.stdout and "nothing to render: all 24 frames" in proc.stdout
    check_batch(out, job, expected)


def test_ctrl_c_stops_local_ray_and_leaves_a_resumable_manifest(
    three_scenes, tmp_path: Path
) -> None:
    path, job, expected = three_scenes
    out = tmp_path / "out"
    script = """
set -u -m  # job control: the batch runs in its own process group, SIGINT not ignored
ip link set lo up
"$PY" -m vkrender batch "$JOB" -o "$OUT" --workers 2 --quiet > "$OUT.first" 2>&1 &
first=$!
for i in $(seq 1200); do [ -s "$OUT/manifest.jsonl" ] && break; sleep 0.05; done
kill -INT $first; wait $first; echo "first exit $?"
sleep 1; echo "ray processes left: $(($(pgrep -c -x 'raylet|gcs_server') + $(pgrep -fc '^ray::')))"
"$PY" -m vkrender batch "$JOB" -o "$OUT" --workers 2 --quiet; echo "second exit $?"
"""
    proc = in_private_namespace(script, tmp_path, JOB=str(path), OUT=str(out))
    first = Path(f"{out}.first").read_text()
    assert "first exit 130" in proc.stdout, proc.stdout + proc.stderr + first
    assert "interrupted" in first and "run the same command again" in first
    assert "ray processes left: 0" in proc.stdout, "the local Ray stopped with the command"
    assert "second exit 0" in proc.stdout, proc.stdout + proc.stderr
    summary = re.search(r"rendered (\d+) frames .*; (\d+) already done", proc.stdout)
    assert summary is not None, proc.stdout
    rendered_again, skipped = int(summary[1]), int(summary[2])
    assert skipped > 0 and rendered_again + skipped == 24, "the rerun rendered only the rest"
    check_batch(out, job, expected)
