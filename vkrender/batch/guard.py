"""A guard that stops the local Ray of a batch with the process that started it, even when
that process is killed with SIGKILL and can clean up nothing itself.

Ray's own processes outlive a killed driver: its GCS and raylet notice soon, but the
dashboard and runtime-env agents keep listening for about a minute. `start` launches this
module as a small process of its own session (so that a signal to the driver's process
group, a Ctrl-C or ``kill -9 -PGID``, does not reach it), with a pipe from the driver on
its standard input. Every `POLL_S` seconds it notes the Ray processes the driver started
(a child of the driver whose command line runs from Ray's package folder, or is a Ray
worker's ``ray::`` title) and all their descendants, each by pid and start time (so that a
pid the system reuses is never taken for one of them). When the pipe closes (the driver
exited or died: the kernel closes a dead process's files) or the driver is no longer its
parent, it terminates every process it noted, kills those still there after `GRACE_S`, and
exits. Linux only (it reads ``/proc``); elsewhere `start` starts nothing.
"""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

POLL_S = 0.2
"""How often the guard looks for the driver's Ray processes and the driver's end."""
GRACE_S = 1.0
"""How long the guard waits after SIGTERM before it kills what is left with SIGKILL."""
STOP_WAIT_S = 5.0
"""How long `Guard.stop` waits for the guard to finish its clean-up."""


class Guard:
    """A running guard process: `stop` it (or let the driver die) to stop Ray with it."""

    def __init__(self, process: subprocess.Popen[bytes]) -> None:
        self.process = process

    def stop(self) -> None:
        """Close the guard's pipe, so that it stops what is left of Ray, and wait for it."""
        if self.process.stdin is not None:
            self.process.stdin.close()
        try:
            self.process.wait(timeout=STOP_WAIT_S)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def start(ray_dir: str) -> Guard | None:
    """Start a guard over the Ray processes (those run from ``ray_dir``, Ray's package
    folder) that this process starts next; None where there is no ``/proc``."""
    if not Path("/proc/self/stat").exists():
        return None
    process = subprocess.Popen(
        [sys.executable, "-I", __file__, str(os.getpid()), ray_dir],  # stdlib only: quick
        stdin=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        start_new_session=True,
    )
    return Guard(process)


def _stat(pid: int) -> tuple[int, int] | None:
    """(parent pid, start time in clock ticks) of process ``pid``, None if it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2 :].split()  # after the name, which may hold spaces
    return int(fields[1]), int(fields[19])


def _is_ray(pid: int, ray_dir: str) -> bool:
    """Whether process ``pid`` runs Ray: a program or script under ``ray_dir``, or a
    worker whose title Ray set to ``ray::...``."""
    try:
        cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")
    except OSError:
        return False
    return cmdline.startswith("ray::") or ray_dir in cmdline


def scan(driver: int, ray_dir: str, tracked: dict[int, int]) -> None:
    """Add to ``tracked`` (pid → start time) the driver's Ray children and every
    descendant of a tracked process."""
    children: dict[int, list[tuple[int, int]]] = {}
    for entry in os.scandir("/proc"):
        if entry.name.isdigit():
            stat = _stat(int(entry.name))
            if stat is not None:
                children.setdefault(stat[0], []).append((int(entry.name), stat[1]))
    me = os.getpid()
    roots = [
        (pid, started)
        for pid, started in children.get(driver, [])
        if pid != me and (pid in tracked or _is_ray(pid, ray_dir))
    ]
    roots += [(pid, started) for pid, started in tracked.items()]
    while roots:
        pid, started = roots.pop()
        if tracked.get(pid, started) != started:
            continue  # a reused pid
        tracked[pid] = started
        roots += [c for c in children.get(pid, []) if c[0] not in tracked]


def _alive(tracked: dict[int, int]) -> dict[int, int]:
    """The tracked processes still running (same pid and start time, not a zombie)."""
    alive = {}
    for pid, started in tracked.items():
        stat = _stat(pid)
        if stat is not None and stat[1] == started and not _zombie(pid):
            alive[pid] = started
    return alive


def _zombie(pid: int) -> bool:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True
    return text[text.rindex(")") + 2 :].startswith("Z")


def _signal_all(tracked: dict[int, int], sig: signal.Signals) -> None:
    for pid in _alive(tracked):
        try:
            os.kill(pid, sig)
        except OSError:
            pass  # gone meanwhile


def stop_all(driver: int, ray_dir: str, tracked: dict[int, int]) -> None:
    """Terminate every tracked process and what they started, then kill what is left
    after `GRACE_S`, until none is left."""
    scan(driver, ray_dir, tracked)
    _signal_all(tracked, signal.SIGTERM)
    deadline = time.monotonic() + GRACE_S
    while _alive(tracked) and time.monotonic() < deadline:
        time.sleep(0.05)
        scan(driver, ray_dir, tracked)
    for _ in range(20):  # a process may start one more while it dies: until none is left
        scan(driver, ray_dir, tracked)
        if not _alive(tracked):
            return
        _signal_all(tracked, signal.SIGKILL)
        time.sleep(0.05)


def main(argv: list[str]) -> int:
    """``python guard.py DRIVER_PID RAY_DIR``, its pipe on stdin."""
    driver, ray_dir = int(argv[0]), argv[1]
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the driver's Ctrl-C is not for the guard
    tracked: dict[int, int] = {}
    stdin = sys.stdin.buffer
    while os.getppid() == driver:
        scan(driver, ray_dir, tracked)
        ready, _, _ = select.select([stdin], [], [], POLL_S)
        if ready and not os.read(stdin.fileno(), 4096):
            break  # the driver closed the pipe, or died
    stop_all(driver, ray_dir, tracked)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
