"""A YAML alias bomb ("billion laughs") of a few hundred bytes in a CreateAgent config must
neither kill nor stall the server (issue 20: 466 bytes aborted it, 420 took it to 1.5 GB and
stalled other robots for 5 s). The server runs as `genmos serve` in a child process with a
3 GiB address-space limit, so a regression fails this test instead of the machine."""

from __future__ import annotations

import re
import resource
import subprocess
import sys
import threading
import time

import grpc
import pytest
from grpc_health.v1 import health_pb2, health_pb2_grpc

from genmos.client import GenMOSClient, GenMOSError
from genmos.geometry import Pose


def alias_bomb(levels: int = 9, field: str = "seed", targets: str = "[{id: cup}]") -> bytes:
    """Anchors nested in one field's value (no extra keys for an "unknown key" error to stop
    at): each level repeats the one before nine times, ~9**levels strings once expanded."""
    names = "abcdefghijklmnop"
    parts = ['&a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for prev, name in zip(names, names[1:levels]):
        parts.append(f"&{name} [" + ",".join([f"*{prev}"] * 9) + "]")
    return f"targets: {targets}\n{field}: [{', '.join(parts)}]\n".encode()


def _limit_memory():  # in the child: a runaway allocation fails there, not on the machine
    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))


def peak_rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return float("nan")


@pytest.mark.parametrize("agent", ["genmos", "echo"])
def test_an_alias_bomb_neither_kills_nor_stalls_the_server(agent):
    bomb = alias_bomb(targets="[cup]" if agent == "echo" else "[{id: cup}]")
    assert len(bomb) < 600
    proc = subprocess.Popen(
        [sys.executable, "-m", "genmos.cli", "serve", "--port", "0", "--agent", agent],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_limit_memory,
    )
    try:
        address = re.search(r"listening on (\S+:\d+)", proc.stdout.readline()).group(1)
        with GenMOSClient(address, timeout_s=6) as c:
            c.create_agent(
                "bystander", {"targets": ["cup"] if agent == "echo" else [{"id": "cup"}]}
            )
            stalls: list[float] = []
            done = threading.Event()

            def watch():  # health checks while the bomb is handled: none may stall
                with grpc.insecure_channel(address) as ch:
                    stub = health_pb2_grpc.HealthStub(ch)
                    while not done.is_set():
                        t0 = time.monotonic()
                        stub.Check(health_pb2.HealthCheckRequest(), timeout=10)
                        stalls.append(time.monotonic() - t0)
                        time.sleep(0.05)

            watcher = threading.Thread(target=watch, daemon=True)
            watcher.start()
            t0 = time.monotonic()
            with pytest.raises(GenMOSError) as e:
                c.create_agent("bomb", bomb)
            took = time.monotonic() - t0
            done.set()
            watcher.join(15)
            assert proc.poll() is None, f"the server died: {proc.stderr.read()[-500:]}"
            assert took < 5.0
            assert len(e.value.message) < 2000, f"{len(e.value.message)} characters"
            assert max(stalls, default=0.0) < 1.0
            assert peak_rss_mb(proc.pid) < 1024
            assert c.creation_status("bystander").status == "PENDING"
            c.reset("bystander")
            if agent == "echo":
                c.create_agent("after", {"targets": ["cup"]})
                c.update_search_region("after", None, Pose([0.5, 0.5, 1.0]))
                assert c.plan_action("after").action is not None
    finally:
        proc.terminate()
        try:
            proc.wait(3)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
