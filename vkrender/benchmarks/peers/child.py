"""One benchmark program run in a process of its own, its failure named (`run_child`).

The peers (moderngl's frames, the lecture's GL pyramid, pygfx and pyrender) each run as a
child process so that none shares the benchmark's Vulkan device, threads or heap settings;
they all start, time out and fail the same way.
"""

from __future__ import annotations

import subprocess
from collections.abc import Mapping, Sequence


def run_child(
    cmd: Sequence[str],
    env: Mapping[str, str],
    timeout_s: float,
    what: str,
    error: type[Exception],
) -> subprocess.CompletedProcess:
    """Run ``cmd`` to its end; ``error`` naming ``what`` if it takes over ``timeout_s`` or
    exits non-zero (with the last 4,000 characters of its error output)."""
    try:
        proc = subprocess.run(
            list(cmd), capture_output=True, text=True, timeout=timeout_s, env=dict(env)
        )
    except subprocess.TimeoutExpired as exc:
        raise error(f"{what} took over {timeout_s} s") from exc
    if proc.returncode != 0:
        detail = (proc.stderr.strip() or proc.stdout.strip())[-4000:]
        raise error(f"{what} failed (exit {proc.returncode}): {detail}")
    return proc
