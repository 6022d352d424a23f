"""Where a batch's shots render: in the driver's process, or on a pool of Ray actors.

Both pools take the shots grouped by scene and yield an `Outcome` per chunk of shots as it
finishes (in any order); the driver (`vkrender.batch.driver`) writes the files. A scene is
loaded once, by the driver, when its first chunk is handed out.

`RayPool`: one actor per worker, each holding a `FrameWorker` (one lavapipe device) with
``LP_NUM_THREADS`` set to the CPUs Ray assigned it. The loaded scene goes into Ray's object
store once (``ray.put``); a chunk carries only its reference, wrapped in a list so that Ray
does not fetch it for every task, and an actor fetches it only when the scene differs from
the one it holds. Chunks are a few shots of one scene (so that a dead worker loses little
and the scene's views spread over the workers); a free worker takes a chunk of the scene it
holds, else one of a scene no worker holds (so that each scene is prepared by as few
workers as keep all of them busy), else the first. Each worker has two chunks in flight,
so it never waits on the driver. A worker process that dies is restarted by Ray
(``max_restarts``) and its chunk retried (``max_task_retries``); a chunk whose worker died
beyond those is handed to another worker, up to `ATTEMPTS` times. Frames come back as
encoded bytes through the object store: only the driver writes files and the manifest.
"""

from __future__ import annotations

import math
import os
import socket
import time
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import ExitStack
from dataclasses import dataclass
from typing import Any, TypeVar

from ..errors import VkRenderError
from ..gpu.ownership import Owner
from ..io.scene_sources import Loaded
from . import guard
from .guard import Guard
from .jobs import SceneRef, Shot
from .worker import FrameWorker, Rendered

CHUNK = 4
"""Most shots in one task: small enough to spread a scene's views over the workers and to
lose little when a worker dies, large enough that Ray's per-task cost stays small."""
IN_FLIGHT = 2
"""Chunks queued at each worker: while it renders one, the next is already there."""
ATTEMPTS = 3
"""Times a chunk is handed out before the batch gives up on it (beyond Ray's own retries)."""
RESTARTS = 4
"""Ray actor restarts (and task retries) per worker."""
CONNECT_TIMEOUT_S = 10.0
"""How long the driver tries to reach a cluster's address before it says it cannot."""
INSTALL_HINT = "pip install 'vkrender[cluster]'"

MAX_PORT = 65535
"""The largest TCP port: a larger one is refused, not wrapped around."""
HTTP2_SETTINGS = 4
"""The frame type a gRPC (HTTP/2) server sends first, as its connection preface."""
HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes(
    [0, 0, 0, HTTP2_SETTINGS, 0, 0, 0, 0, 0]
)
"""The HTTP/2 client preface and an empty SETTINGS frame: what a gRPC client sends first."""


class BatchError(VkRenderError):
    """A batch that cannot run or did not finish: no Ray, an unreachable cluster, shots
    that failed. The message says which and what to do."""


@dataclass
class Outcome:
    """What became of a chunk of shots: rendered, or failed with ``error``."""

    shots: list[Shot]
    rendered: list[Rendered] | None = None
    error: str | None = None


SceneLoader = Callable[[SceneRef], Loaded]


def chunks(groups: list[tuple[SceneRef, list[Shot]]], workers: int) -> list[list[Shot]]:
    """Each scene's shots cut into chunks of at most `CHUNK`, fewer when the scene's shots
    would not otherwise reach every worker, in scene order."""
    out = []
    for _, shots in groups:
        size = max(1, min(CHUNK, math.ceil(len(shots) / workers)))
        out += [shots[i : i + size] for i in range(0, len(shots), size)]
    return out


Chunk = TypeVar("Chunk")


def take_chunk(
    queue: deque[tuple[Chunk, int]],
    worker: int,
    holds: list[str | None],
    scene: Callable[[Chunk], str],
) -> tuple[Chunk, int] | None:
    """Remove and return the next (chunk, attempt) of ``queue`` for ``worker``, given the
    scene each worker ``holds``: a chunk of the scene it holds, else one of a scene no
    worker holds (so that each scene is prepared by as few workers as keep them all busy),
    else the first (helping to finish a scene another worker holds); None if empty."""
    held = set(holds)
    for wanted in (lambda name: name == holds[worker], lambda name: name not in held):
        for i, (chunk, attempt) in enumerate(queue):
            if wanted(scene(chunk)):
                del queue[i]
                return chunk, attempt
    return queue.popleft() if queue else None


class InProcessPool(Owner):
    """``--workers 1`` without Ray: one `FrameWorker` in the driver's process."""

    workers = 1
    restarts = 0

    def __init__(self, load: SceneLoader, device: str | int | None = None) -> None:
        self.load = load
        self.worker = self.own(FrameWorker(device))

    def run(self, groups: list[tuple[SceneRef, list[Shot]]]) -> Iterator[Outcome]:
        for ref, shots in groups:
            try:
                loaded = self.load(ref)
            except (VkRenderError, ValueError, OSError) as exc:
                yield Outcome(shots, error=str(exc))
                continue
            for chunk in chunks([(ref, shots)], 1):
                yield Outcome(chunk, self.worker.render(ref.name, loaded, chunk))

    def status(self) -> str:
        return "1 in-process"


RAY_OPTIONS: dict[str, Any] = dict(
    configure_logging=False, log_to_driver=False, include_dashboard=False
)
"""How the driver joins Ray: its logging and the workers' output left alone, no dashboard."""


LOOPBACK_ENV = {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
"""What keeps every process of a local Ray on 127.0.0.1: without it Ray turns the node
address 127.0.0.1 into the machine's outward address (its "remotely reachable" IP), and the
GCS, raylets, object manager, workers and runtime-env agent listen on every interface."""


def start_local_ray(cpus: int) -> Guard | None:
    """Start a Ray of ``cpus`` CPUs on this machine for this process (stopped by
    ``ray.shutdown``), every component listening on 127.0.0.1 only, whatever the machine's
    interfaces, and no dashboard. Returns the `guard` that stops Ray's processes with this
    one even if it is killed (None where the guard cannot run): `Guard.stop` it after
    ``ray.shutdown``."""
    ray = _import_ray()
    from ray._private import ray_constants

    saved = {k: os.environ.get(k) for k in LOOPBACK_ENV}
    saved_cluster = ray_constants.ENABLE_RAY_CLUSTER
    os.environ.update(LOOPBACK_ENV)  # inherited by every process Ray starts
    ray_constants.ENABLE_RAY_CLUSTER = False  # the same for this process, imported already
    watch = guard.start(os.path.dirname(ray.__file__))
    try:
        with ExitStack() as undo:  # the guard stopped if Ray does not start
            if watch is not None:
                undo.callback(watch.stop)
            ray.init(num_cpus=cpus, _node_ip_address="127.0.0.1", **RAY_OPTIONS)
            undo.pop_all()
    finally:
        ray_constants.ENABLE_RAY_CLUSTER = saved_cluster
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
    return watch


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise BatchError(
            f"more than one worker, or --address, runs on Ray, which is not installed: "
            f"{INSTALL_HINT} (or use --workers 1 to render in this process)"
        ) from None
    return ray


def check_reachable(address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """Refuse, within ``timeout`` seconds, a cluster address (``host:port`` of its head's
    GCS, or ``ray://host:port``) that no server answers, or whose server does not answer
    a gRPC client's first bytes as gRPC does (a wrong port would make ``ray.init`` wait
    for minutes)."""
    host, port = parse_address(address)
    deadline = time.monotonic() + timeout
    try:
        conn = socket.create_connection((host, port), timeout=timeout)
    except OSError as exc:
        reason = "timed out" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise BatchError(
            f"cannot reach the Ray cluster at {address!r}: {reason}; is `ray start --head` "
            "running there, and is the port open? (leave out --address to render on a local "
            "Ray started for the command)"
        ) from None
    with conn:
        if _tls():
            return  # a TLS handshake comes first: the cleartext check below cannot tell
        header = _first_frame_header(conn, deadline)
    if len(header) < 9 or header[3] != HTTP2_SETTINGS:
        answer = "no answer" if not header else f"an answer that is not gRPC ({header[:9]!r})"
        raise BatchError(
            f"--address {address!r} accepts connections but is not a Ray cluster's head: "
            f"{answer} within {timeout:g} s, where Ray's GCS speaks gRPC (HTTP/2); give the "
            "address `ray start --head` printed (its port, 6379 by default; the dashboard's "
            "8265 is not it)"
        )


def parse_address(address: str) -> tuple[str, int]:
    """(host, port) of a cluster address ``HOST:PORT`` or ``ray://HOST:PORT``, or a
    BatchError saying what is wrong with it (a port outside 1..65535 included)."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit() or not host.strip("[]"):
        raise BatchError(
            f"--address {address!r}: expected HOST:PORT of the cluster's head (as printed by "
            "`ray start --head`), or ray://HOST:PORT"
        )
    if not 1 <= int(port) <= MAX_PORT:
        raise BatchError(f"--address {address!r}: port {int(port)} is outside 1..{MAX_PORT}")
    return host.strip("[]"), int(port)


def check_address(address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """Refuse, within about ``timeout`` seconds in all, a cluster address that is not a
    Ray head's: `check_reachable` (a server that answers as gRPC does), then `check_gcs`
    (a server that answers as Ray's GCS does; for ``HOST:PORT``, since ``ray://`` names a
    Ray Client server instead)."""
    deadline = time.monotonic() + timeout
    check_reachable(address, timeout)
    if not address.startswith("ray://"):
        check_gcs(address, max(1.0, deadline - time.monotonic()))


GCS_PROBE = """
import sys
from ray._raylet import GcsClient
from ray.exceptions import AuthenticationError
try:
    GcsClient(address=sys.argv[1], cluster_id=None).cluster_id
except AuthenticationError:
    sys.exit(3)  # a GCS that wants a token: ray.init says which
"""
"""What `check_gcs` runs in a process of its own: ask the server for Ray's cluster id, as
every Ray client does first (exit 0: it answered; 3: it is a GCS that refused the token)."""


def check_gcs(address: str, timeout: float) -> None:
    """Refuse, within ``timeout`` seconds, an address whose server does not answer Ray's
    first request (its cluster id): an HTTP/2 or gRPC server that is not Ray's GCS, which
    ``ray.init`` would wait on for minutes. The request runs in a child process, so that
    one that hangs is killed at the deadline."""
    import subprocess
    import sys

    env = {**os.environ, "RAY_py_gcs_connect_timeout_s": str(max(1, int(timeout) - 2))}
    try:
        proc = subprocess.run(
            [sys.executable, "-c", GCS_PROBE, address],
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
        answered = proc.returncode in (0, 3)
    except subprocess.TimeoutExpired:
        answered = False
    if not answered:
        raise BatchError(
            f"--address {address!r} speaks gRPC (HTTP/2) but did not answer as a Ray "
            f"cluster's GCS within {timeout:.0f} s (no cluster id); give the address "
            "`ray start --head` printed (its port, 6379 by default)"
        )


def _first_frame_header(conn: socket.socket, deadline: float) -> bytes:
    """Send the HTTP/2 preface on ``conn``; the first 9 bytes the server answers before
    ``deadline`` (fewer if it closes, stays silent or fails)."""
    header = b""
    try:
        conn.settimeout(max(0.1, deadline - time.monotonic()))
        conn.sendall(HTTP2_PREFACE)
        while len(header) < 9:
            got = conn.recv(9 - len(header))
            if not got:
                break
            header += got
    except OSError:
        pass  # a silence past the deadline or a reset: not a gRPC server either way
    return header


def _tls() -> bool:
    """Whether Ray is set to talk TLS (``RAY_USE_TLS``), which the check cannot speak."""
    return os.environ.get("RAY_USE_TLS", "0").lower() in ("1", "true")


class _Actor:
    """The body of each Ray actor: a `FrameWorker` and the scene it holds."""

    def __init__(self, env: dict[str, str], device: str | int | None) -> None:
        import ray

        os.environ.update(env)
        cpus = ray.get_runtime_context().get_assigned_resources().get("CPU", 1.0)
        os.environ["LP_NUM_THREADS"] = str(max(1, round(cpus)))  # before the device opens
        self.worker = FrameWorker(device)
        self.scene_key: str | None = None
        self.loaded: Loaded | None = None

    def pid(self) -> int:
        return os.getpid()

    def render(self, scene_key: str, scene: list[Any], shots: list[Shot]) -> list[Rendered]:
        import ray

        fetch = 0.0
        if scene_key != self.scene_key or self.loaded is None:
            t0 = time.perf_counter()
            self.loaded, self.scene_key = ray.get(scene[0]), scene_key
            fetch = time.perf_counter() - t0
        rendered = self.worker.render(scene_key, self.loaded, shots)
        rendered[0].seconds["scene"] = fetch
        return rendered


class RayPool(Owner):
    """``workers`` Ray actors of ``cpus`` CPUs each, on the cluster at ``address`` or on a
    local Ray started for the pool (and stopped by `close`). ``actor``: the actors' class,
    `_Actor`'s interface (the batch benchmark swaps in one that renders nothing)."""

    def __init__(
        self,
        load: SceneLoader,
        workers: int | None,
        address: str | None,
        cpus: int = 1,
        device: str | int | None = None,
        actor: type = _Actor,
    ) -> None:
        self.ray = ray = _import_ray()
        self.load = load
        self.owns_ray = False
        self.guard: Guard | None = None
        self.actors: list[Any] = []
        address = address or os.environ.get("RAY_ADDRESS") or None
        if ray.is_initialized():
            pass  # the caller's Ray session: use it, leave it running
        elif address is not None and address != "local":
            check_address(address)
            ray.init(address=address, **RAY_OPTIONS)
            self.owns_ray = True
        else:
            self.guard = start_local_ray(
                (workers if workers is not None else os.cpu_count() or 1) * cpus
            )
            if self.guard is not None:  # last: with it what Ray left running (its agents)
                self.defer(self.guard.stop)
            self.owns_ray = True
        if self.owns_ray:
            self.defer(ray.shutdown)  # after the actors stopped
        self.defer(self._kill_actors)
        total = int(ray.cluster_resources().get("CPU", 0))
        self.workers = workers if workers is not None else max(1, total // cpus)
        if self.workers * cpus > total:
            raise BatchError(
                f"{self.workers} workers of {cpus} CPU(s) need {self.workers * cpus} CPUs; "
                f"the Ray cluster has {total}"
            )
        env = {k: v for k, v in os.environ.items() if k.startswith("VKRENDER_")}
        remote = ray.remote(actor).options(
            num_cpus=cpus,
            max_restarts=RESTARTS,
            max_task_retries=RESTARTS,
            scheduling_strategy="SPREAD",
        )
        self.actors = [remote.remote(env, device) for _ in range(self.workers)]
        self.pids = ray.get([a.pid.remote() for a in self.actors])
        self.restarts = 0
        self.dead: set[int] = set()

    def status(self) -> str:
        alive = self.workers - len(self.dead)
        restarted = f", {self.restarts} restarted" if self.restarts else ""
        return f"{alive}/{self.workers} alive{restarted}"

    def run(self, groups: list[tuple[SceneRef, list[Shot]]]) -> Iterator[Outcome]:
        ray = self.ray
        scene_of = {shot: ref for ref, shots in groups for shot in shots}
        queue = deque((chunk, 0) for chunk in chunks(groups, self.workers))
        left = {ref.name: sum(1 for c, _ in queue if scene_of[c[0]] is ref) for ref, _ in groups}
        objects: dict[str, Any] = {}
        failed: set[str] = set()
        holds: list[str | None] = [None] * self.workers
        inflight: dict[Any, tuple[int, list[Shot], int]] = {}

        def scene_object(ref: SceneRef) -> Any:
            if ref.name not in objects:
                objects[ref.name] = ray.put(self.load(ref))
            return objects[ref.name]

        def take(worker: int) -> tuple[list[Shot], int] | None:
            return take_chunk(queue, worker, holds, lambda chunk: scene_of[chunk[0]].name)

        def busy(worker: int) -> int:
            return sum(1 for w, _, _ in inflight.values() if w == worker)

        def finish(chunk: list[Shot]) -> None:
            name = scene_of[chunk[0]].name
            left[name] -= 1
            if left[name] == 0:
                objects.pop(name, None)  # the object store may free the scene

        while queue or inflight:
            if len(self.dead) == self.workers:
                while queue:
                    chunk, _ = queue.popleft()
                    finish(chunk)
                    yield Outcome(chunk, error="every worker died beyond Ray's restarts")
            # Round by round, so that every worker has a chunk before any has two.
            for depth, worker in [(d, w) for d in range(IN_FLIGHT) for w in range(self.workers)]:
                if worker not in self.dead and queue and busy(worker) <= depth:
                    chunk, attempt = take(worker)  # type: ignore[misc]
                    ref = scene_of[chunk[0]]
                    if ref.name in failed:
                        finish(chunk)
                        continue
                    try:
                        obj = scene_object(ref)
                    except (VkRenderError, ValueError, OSError) as exc:
                        failed.add(ref.name)
                        finish(chunk)
                        yield Outcome(chunk, error=str(exc))
                        continue
                    task = self.actors[worker].render.remote(ref.name, [obj], chunk)
                    inflight[task] = (worker, chunk, attempt)
                    holds[worker] = ref.name
            if not inflight:
                continue
            ready, _ = ray.wait(list(inflight), num_returns=1, timeout=1.0)
            for task in ready:
                worker, chunk, attempt = inflight.pop(task)
                try:
                    rendered = ray.get(task)
                except (ray.exceptions.RayActorError, ray.exceptions.WorkerCrashedError) as exc:
                    self.dead.add(worker)  # past its restarts: Ray retried the chunk already
                    if attempt + 1 < ATTEMPTS:
                        queue.appendleft((chunk, attempt + 1))
                        continue
                    finish(chunk)
                    yield Outcome(chunk, error=f"its worker died {ATTEMPTS} times: {exc}")
                    continue
                except ray.exceptions.RayTaskError as exc:
                    finish(chunk)
                    yield Outcome(chunk, error=str(exc.cause if exc.cause else exc))
                    continue
                pid = rendered[0].worker
                if pid != self.pids[worker]:
                    self.pids[worker] = pid
                    self.restarts += 1
                finish(chunk)
                yield Outcome(chunk, rendered)

    def _kill_actors(self) -> None:
        """Stop the actors (on close; the local Ray this pool started stops after them)."""
        for actor in self.actors:
            try:
                self.ray.kill(actor, no_restart=True)
            except Exception:  # noqa: BLE001 - an actor already gone
                pass
        self.actors = []
