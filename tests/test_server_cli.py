"""`genmos serve` as a user runs it: prints its address, serves, stops cleanly on SIGTERM."""

from __future__ import annotations

import signal
import time

import grpc
import pytest
from fixture_helpers import serve_process
from grpc_health.v1 import health_pb2, health_pb2_grpc

from genmos.client import GenMOSClient


def test_serve_starts_answers_and_stops_on_sigterm():
    with serve_process() as (proc, address):
        with grpc.insecure_channel(address) as ch:
            reply = health_pb2_grpc.HealthStub(ch).Check(
                health_pb2.HealthCheckRequest(), timeout=10
            )
            assert reply.status == health_pb2.HealthCheckResponse.SERVING
        with GenMOSClient(address, timeout_s=10) as c:
            c.create_agent("cli-robot", {"targets": ["cup"]})
            assert c.creation_status("cli-robot").status == "PENDING"
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
        assert time.monotonic() - t0 < 5


@pytest.mark.parametrize(
    "args, words",
    [
        (["--port", "70000"], "--port"),
        (["--max-message-mb", "0"], "--max-message-mb"),
        (["--max-workers", "2"], "max_workers"),
        (["--workers", "0"], "--workers: expected >= 1"),
    ],
)
def test_serve_rejects_bad_arguments(args, words, capsys):
    from genmos.cli import main

    rc = main(["serve", "--agent", "echo", *args])
    assert rc != 0 and words in capsys.readouterr().err


def test_serve_refuses_a_port_in_use(capsys):
    from genmos.cli import main
    from genmos.server.service import GenMOSServer

    with GenMOSServer(port=0, agent="echo", max_workers=4) as s:
        rc = main(["serve", "--agent", "echo", "--port", str(s.port)])
    assert rc == 1
    assert "cannot listen" in capsys.readouterr().err
