"""What the local Ray of `vkrender batch` exposes, and what `--address` accepts.

The local-Ray test runs in the private namespaces of `test_batch_cluster` and gives the
namespace a second, outward-facing address (10.77.0.1 on one end of a veth pair, with the
default route through it, as a machine's LAN address would be): Ray, left to itself, takes
that address for its node and listens on every interface. While a batch renders, every
listening socket in the namespace must be on the loopback; after the driver is killed with
SIGKILL (so that it cleans up nothing), no process but the script's shell may be left 5 s
later.
"""

from __future__ import annotations

import socket
import threading
from pathlib import Path

import pytest
from test_batch_cluster import in_private_namespace

from vkrender.app.cli import main
from vkrender.batch import BatchError
from vkrender.batch.pools import check_address, parse_address

OUTWARD = "10.77.0.1"

LOCAL_BATCH = f"""
set -u -m  # job control: the batch in a process group of its own, as from a terminal
ip link set lo up
ip link add vkr0 type veth peer name vkr1 || exit 94
ip addr add {OUTWARD}/24 dev vkr0 && ip link set vkr0 up && ip link set vkr1 up || exit 95
ip route add default via 10.77.0.2 dev vkr0 || exit 96
"$PY" -m vkrender batch "$JOB" -o "$OUT" --workers 2 --quiet > "$OUT.log" 2>&1 &
driver=$!
for i in $(seq 1200); do [ -s "$OUT/manifest.jsonl" ] && break; sleep 0.05; done
kill -0 $driver 2> /dev/null && echo "driver running"
ss -ltnupH > "$OUT.listening"
kill -9 $driver; wait $driver 2> /dev/null
sleep 5
ps -e -o pid=,comm= > "$OUT.left"
"""


def test_local_ray_listens_on_loopback_only_and_dies_with_a_killed_driver(
    tmp_path: Path,
) -> None:
    job = tmp_path / "many.toml"
    job.write_text('scenes = ["default"]\nsize = [32, 24]\n[views]\norbit = 400\n')
    out = tmp_path / "out"
    proc = in_private_namespace(LOCAL_BATCH, tmp_path, JOB=str(job), OUT=str(out))
    log = Path(f"{out}.log").read_text() if Path(f"{out}.log").exists() else ""
    assert proc.returncode == 0, proc.stdout + proc.stderr + log
    assert "driver running" in proc.stdout, "the batch was still rendering: " + log
    sockets = Path(f"{out}.listening").read_text().splitlines()
    ray = [line for line in sockets if "gcs_server" in line or "raylet" in line]
    assert len(ray) >= 2, f"Ray's GCS and raylet listen while it runs: {sockets}"
    for line in sockets:
        local = line.split()[4]  # Netid State Recv-Q Send-Q Local:Port Peer:Port Process
        host = local.rsplit(":", 1)[0]
        assert host in ("127.0.0.1", "[::ffff:127.0.0.1]", "[::1]"), f"not loopback: {line}"
    assert not any(OUTWARD in line for line in sockets)
    left = [line.split() for line in Path(f"{out}.left").read_text().splitlines()]
    assert [pid for pid, name in left if name != "ps"] == ["1"], (
        f"only the script's shell is left 5 s after the driver's SIGKILL: {left}"
    )


def test_address_port_outside_range_is_refused_when_parsed(capsys) -> None:
    assert main(["batch", "job.toml", "-o", "out", "--address", "127.0.0.1:99999"]) == 2
    err = capsys.readouterr().err
    assert "argument --address: port 99999 is outside 1..65535" in err
    assert main(["batch", "job.toml", "-o", "out", "--address", "head:0"]) == 2
    assert "port 0 is outside 1..65535" in capsys.readouterr().err
    assert parse_address("ray://[::1]:10001") == ("::1", 10001)
    assert parse_address("head:65535") == ("head", 65535)


@pytest.fixture
def http2_server():
    """A server on a free loopback port that opens HTTP/2 as gRPC does (an empty SETTINGS
    frame), acknowledges what the client sends and never answers a request: what a gRPC
    service other than Ray's looks like to the first check, and hangs ``ray.init``."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    opened: list[socket.socket] = []

    def talk(conn: socket.socket) -> None:
        try:
            conn.sendall(bytes([0, 0, 0, 4, 0, 0, 0, 0, 0]))  # SETTINGS
            while conn.recv(65536):
                conn.sendall(bytes([0, 0, 0, 4, 1, 0, 0, 0, 0]))  # SETTINGS ACK
        except OSError:
            pass

    def serve() -> None:
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            opened.append(conn)
            threading.Thread(target=talk, args=(conn,), daemon=True).start()

    threading.Thread(target=serve, daemon=True).start()
    yield server.getsockname()[1]
    server.close()
    for conn in opened:
        conn.close()


def test_http2_server_that_is_not_ray_is_refused(http2_server) -> None:
    address = f"127.0.0.1:{http2_server}"
    with pytest.raises(BatchError) as err:
        check_address(address, timeout=4.0)
    assert f"{address!r} speaks gRPC (HTTP/2) but did not answer as a Ray cluster's GCS" in str(
        err.value
    )
    assert "within 4 s" in str(err.value)
