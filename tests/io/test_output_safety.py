"""No output is reported written unless it is: each format on a file system that takes no
more bytes fails with exit status 2, names the file and the system's reason and keeps the
old file; a write killed with SIGKILL leaves a temporary file that the next write into the
folder removes; a turntable video holds only its own run's frames; a manifest that is a
symbolic link is refused; arguments that would fail after the render fail before it.

"A full file system" is the file-size limit (RLIMIT_FSIZE, lowered for this process and
its children while a write runs, SIGXFSZ ignored so that a write past it fails with EFBIG
instead of killing the process): what a write sees on a full disk, without mounting one.
"""

from __future__ import annotations

import contextlib
import json
import os
import resource
import signal
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from vkrender.app import cli
from vkrender.batch.manifest import Manifest
from vkrender.io.files import remove_stale_tmp
from vkrender.turntable import ffmpeg_program

SIZE = ["--width", "32", "--height", "24"]
OLD = b"old file\n"


@pytest.fixture(autouse=True)
def no_validation(monkeypatch) -> None:
    """These tests are about files: the commands they run open their devices without the
    validation layer (which the rest of the suite runs every render under), for speed."""
    monkeypatch.setenv("VKRENDER_VALIDATION", "0")


@contextlib.contextmanager
def file_size_limit(limit: int) -> Iterator[None]:
    """Files of this process (and the processes it starts) stop growing at ``limit``
    bytes: a write past it fails with EFBIG, as one on a full disk fails with ENOSPC."""
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    previous = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
        signal.signal(signal.SIGXFSZ, previous)


def run(args: list[str], capsys) -> tuple[int, str, str]:
    code = cli.main(args)
    out, err = capsys.readouterr()
    return code, out, err


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


@pytest.mark.parametrize("ext", ["png", "jpg", "exr", "npy"])
def test_each_format_on_a_full_file_system_fails_and_keeps_the_old_file(
    tmp_path: Path, capsys, ext: str
) -> None:
    target = tmp_path / f"render.{ext}"
    target.write_bytes(OLD)
    with file_size_limit(256):  # below any of the four at 32x24
        code, out, err = run(["render", "-o", str(target), *SIZE], capsys)
    assert code == 2, out + err
    assert "wrote" not in out
    assert err.startswith(f"vkrender: error: cannot write or read {str(target)!r}: "), err
    assert "File too large" in err, "the system's reason"
    assert ".tmp" not in err and "None" not in err
    assert target.read_bytes() == OLD
    assert leftovers(tmp_path) == []


def mp4_frames(ffmpeg: str, path: Path, width: int, height: int) -> np.ndarray:
    """The frames of an MP4 decoded to RGB by ffmpeg: (N, H, W, 3) uint8."""
    raw = subprocess.run(
        [ffmpeg, "-loglevel", "error", "-i", str(path), "-f", "rawvideo", "-pix_fmt", "rgb24",
         "pipe:1"],
        capture_output=True,
        check=True,
    ).stdout  # fmt: skip
    return np.frombuffer(raw, np.uint8).reshape(-1, height, width, 3)


def test_turntable_video_holds_only_this_runs_frames_and_fails_cleanly_when_full(
    tmp_path: Path, capsys
) -> None:
    from PIL import Image

    ffmpeg = ffmpeg_program()
    assert ffmpeg is not None, "the test extra installs imageio-ffmpeg"
    frames = tmp_path / "frames"
    code, _, err = run(["turntable", "default", "-o", str(frames), "--frames", "5", *SIZE], capsys)
    assert code == 0, err
    movie = tmp_path / "turn.mp4"
    code, _, err = run(
        ["turntable", "default", "-o", str(frames), "--frames", "2", "--mp4", str(movie), *SIZE],
        capsys,
    )
    assert code == 0, err
    decoded = mp4_frames(ffmpeg, movie, 32, 24)
    assert len(decoded) == 2, "the two frames of this run, not the older run's five"
    for k, frame in enumerate(decoded):
        png = np.asarray(Image.open(frames / f"frame_{k:04d}.png").convert("RGB"), np.float64)
        assert np.abs(frame - png).mean() < 12, f"frame {k}: H.264 of this run's frame {k}"
    movie.write_bytes(OLD)
    sizes = [p.stat().st_size for p in frames.glob("*.png")]
    assert max(sizes) < 1500, sizes  # the frames fit below the limit; an MP4 does not
    with file_size_limit(1500):
        code, out, err = run(
            ["turntable", "default", "-o", str(frames), "--frames", "2", "--mp4", str(movie),
             *SIZE],
            capsys,
        )  # fmt: skip
    assert code == 2, out + err
    # ffmpeg, started with SIGXFSZ at its default, is killed by it past the limit (on a
    # full disk it fails with "No space left on device" instead)
    assert f"cannot write or read {str(movie)!r}" in err, err
    assert "SIGXFSZ (File size limit exceeded)" in err, err
    assert ".tmp" not in err
    assert movie.read_bytes() == OLD and leftovers(tmp_path) == []


KILLED_WRITER = """
import sys, time
from vkrender.io.files import write_atomic_named

def write(name):
    with open(name, "wb") as f:
        f.write(b"half a frame")
    print("writing", flush=True)
    time.sleep(120)

write_atomic_named(sys.argv[1], write)
"""


def test_a_write_killed_mid_way_leaves_a_tmp_the_next_run_removes(tmp_path: Path, capsys) -> None:
    target = tmp_path / "out" / "render.png"
    writer = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(KILLED_WRITER), str(target)],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])},
    )
    assert writer.stdout is not None and writer.stdout.readline() == "writing\n"
    writer.send_signal(signal.SIGKILL)
    writer.wait()
    stale = leftovers(target.parent)
    assert len(stale) == 1 and stale[0].startswith(f".render.png.{writer.pid}."), stale
    mine = target.parent / f".other.png.{os.getpid()}.abcdefgh.tmp"  # a live writer's
    mine.write_bytes(b"in progress")
    code, _, err = run(["render", "-o", str(target), *SIZE], capsys)
    assert code == 0, err
    assert leftovers(target.parent) == [mine.name], "the dead writer's tmp is gone, not ours"
    assert remove_stale_tmp(target.parent) == [], "once per folder and process"


def write_job(folder: Path) -> Path:
    path = folder / "job.toml"
    path.write_text('scenes = ["default"]\nsize = [32, 24]\n[views]\norbit = 1\n')
    return path


def test_a_manifest_that_is_a_symlink_is_refused(tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "elsewhere.txt"
    victim.write_text("not a manifest\n")
    (out / "manifest.jsonl").symlink_to(victim)
    code, _, err = run(["batch", str(write_job(tmp_path)), "-o", str(out), "--workers", "1",
                        "--quiet"], capsys)  # fmt: skip
    assert code == 2
    assert "is a symbolic link" in err and str(out / "manifest.jsonl") in err, err
    assert victim.read_text() == "not a manifest\n"
    assert not (out / "job").exists(), "refused before rendering"
    with pytest.raises(ValueError, match="symbolic link"):
        Manifest(out)


def test_arguments_that_would_fail_after_the_render_fail_before_it(tmp_path: Path, capsys) -> None:
    job = write_job(tmp_path)
    out = tmp_path / "out"
    report = tmp_path / "report-folder"
    report.mkdir()
    code, _, err = run(["batch", str(job), "-o", str(out), "--workers", "1", "--quiet",
                        "--report", str(report)], capsys)  # fmt: skip
    assert code == 2 and f"--report {str(report)!r} is a folder" in err, err
    assert not out.exists(), "refused before any frame"
    for fps in ("nan", "inf", "0", "-1"):
        args = ["turntable", "default", "-o", str(tmp_path / "t"), "--frames", "2", "--fps", fps]
        code, _, err = run([*args, "--gif", str(tmp_path / "t.gif"), *SIZE], capsys)
        assert code == 2 and "--fps: expected a positive finite number" in err, (fps, err)
    assert not (tmp_path / "t").exists()
    code, _, err = run(["batch", str(job), "-o", str(out), "--workers", "1", "--quiet",
                        "--report", str(tmp_path / "report.json")], capsys)  # fmt: skip
    assert code == 0, err
    assert json.loads((tmp_path / "report.json").read_text())["rendered"] == 1
