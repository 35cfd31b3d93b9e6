"""The server's request log: one line per RPC with robot id, RPC, codes, milliseconds, error."""

from __future__ import annotations

import io
import json
import logging
import re

import grpc
import numpy as np
import pytest
from fixture_helpers import serve_process

from genmos.client import GenMOSClient, GenMOSError
from genmos.geometry import Pose
from genmos.proto import genmos_pb2 as pb
from genmos.proto import genmos_pb2_grpc as pb_grpc
from genmos.server import logs
from genmos.server.service import GenMOSServer

POSE = Pose([0.5, 0.5, 1.0])
CLOUD = np.random.default_rng(0).random((50, 3)) * 4


@pytest.fixture(scope="module")
def server():
    with GenMOSServer(port=0, agent="echo", max_workers=8) as s:
        yield s


def rpc_records(caplog) -> list[dict]:
    return [r.rpc for r in caplog.records if r.name == "genmos.server.rpc"]


def test_one_record_per_rpc_with_its_fields(server, caplog):
    caplog.set_level(logging.DEBUG, logger="genmos.server.rpc")
    with GenMOSClient(server.address, timeout_s=10) as c:
        c.create_agent("log-1", {"targets": ["cup"], "seed": 1})
        c.update_search_region("log-1", CLOUD, POSE)
        c.plan_action("log-1")
        with pytest.raises(GenMOSError):
            c.plan_action("log-1")  # the last action was not reported: FAILED
        with pytest.raises(GenMOSError):
            c.robot_belief("ghost")
        c.reset("log-1")
    records = [r for r in rpc_records(caplog) if r["robot_id"] in ("log-1", "ghost")]
    assert [r["rpc"] for r in records] == [
        "CreateAgent",
        "UpdateSearchRegion",
        "PlanAction",
        "PlanAction",
        "GetRobotBelief",
        "Reset",
    ]
    for r in records:
        assert r["code"] == "OK"
        assert isinstance(r["ms"], float) and 0 <= r["ms"] < 10_000
    ok, refused, ghost = records[2], records[3], records[4]
    assert ok["status"] == "SUCCESSFUL" and "error" not in ok
    assert refused["status"] == "FAILED"
    assert "has not been reported finished" in refused["error"]
    assert ghost["status"] == "FAILED" and "ghost" in ghost["error"]
    levels = {
        (r.rpc["rpc"], r.rpc["status"]): r.levelno
        for r in caplog.records
        if r.name == "genmos.server.rpc" and r.rpc["robot_id"] == "log-1"
    }
    assert levels[("PlanAction", "SUCCESSFUL")] == logging.INFO
    assert levels[("PlanAction", "FAILED")] == logging.WARNING


def test_the_text_line_is_logfmt(server, caplog):
    caplog.set_level(logging.INFO, logger="genmos.server.rpc")
    with GenMOSClient(server.address, timeout_s=10) as c:
        with pytest.raises(GenMOSError):
            c.robot_belief("ghost robot")
    line = next(
        r.getMessage()
        for r in caplog.records
        if r.name == "genmos.server.rpc" and r.rpc["robot_id"] == "ghost robot"
    )
    assert re.fullmatch(
        r'rpc=GetRobotBelief robot_id="ghost robot" code=OK status=FAILED ms=[0-9.]+ error=".*ghost robot.*"',
        line,
    ), line


def test_a_stream_is_logged_when_it_ends(server, caplog):
    caplog.set_level(logging.INFO, logger="genmos.server.rpc")
    with grpc.insecure_channel(server.address) as ch:
        replies = list(
            pb_grpc.GenMOSStub(ch).ListenServer(
                pb.ListenServerRequest(robot_id="nobody"), timeout=5
            )
        )
    assert len(replies) == 1 and replies[0].status == pb.FAILED
    (r,) = [x for x in rpc_records(caplog) if x["rpc"] == "ListenServer"]
    assert r["robot_id"] == "nobody" and r["messages"] == 1 and r["status"] == "FAILED"
    assert "nobody" in r["error"]


class _Refuse(grpc.ServerInterceptor):
    """An inner interceptor that aborts every Reset (as an auth check would)."""

    def intercept_service(self, continuation, details):
        handler = continuation(details)
        if not details.method.endswith("/Reset"):
            return handler

        def abort(request, context):
            context.abort(grpc.StatusCode.PERMISSION_DENIED, "no token")

        return handler._replace(unary_unary=abort)


def test_an_inner_interceptors_abort_is_logged_with_its_code(caplog):
    caplog.set_level(logging.INFO, logger="genmos.server.rpc")
    s = GenMOSServer(port=0, agent="echo", max_workers=4)
    s.interceptors.append(_Refuse())
    with s, grpc.insecure_channel(s.address) as ch:
        with pytest.raises(grpc.RpcError) as err:
            pb_grpc.GenMOSStub(ch).Reset(pb.ResetRequest(robot_id="r"), timeout=5)
    assert err.value.code() == grpc.StatusCode.PERMISSION_DENIED
    (rec,) = [r for r in caplog.records if r.name == "genmos.server.rpc"]
    assert rec.levelno == logging.ERROR
    assert rec.rpc["code"] == "PERMISSION_DENIED" and rec.rpc["error"] == "no token"


def test_health_checks_log_at_debug(server, caplog):
    from grpc_health.v1 import health_pb2, health_pb2_grpc

    caplog.set_level(logging.DEBUG, logger="genmos.server.rpc")
    with grpc.insecure_channel(server.address) as ch:
        health_pb2_grpc.HealthStub(ch).Check(health_pb2.HealthCheckRequest(), timeout=5)
    (rec,) = [r for r in caplog.records if r.name == "genmos.server.rpc"]
    assert rec.rpc["rpc"] == "Check" and rec.levelno == logging.DEBUG


@pytest.fixture()
def restore_logging():
    root, genmos_log = logging.getLogger(), logging.getLogger("genmos")
    saved = (list(root.handlers), root.level, genmos_log.level)
    yield
    for h in list(root.handlers):
        root.removeHandler(h)
    for h in saved[0]:
        root.addHandler(h)
    root.setLevel(saved[1])
    genmos_log.setLevel(saved[2])


def test_json_formatter_one_object_per_line(restore_logging):
    out = io.StringIO()
    logs.configure("info", as_json=True, stream=out)
    logging.getLogger("genmos.server.rpc").info(
        "x", extra={"rpc": {"rpc": "PlanAction", "robot_id": "a\nb", "ms": 1.5, "status": None}}
    )
    logging.getLogger("genmos.server").debug("hidden at info")
    logging.getLogger("genmos.server").warning('plain "text"')
    lines = out.getvalue().splitlines()
    assert len(lines) == 2
    first, second = map(json.loads, lines)
    assert first["rpc"] == "PlanAction" and first["robot_id"] == "a\nb" and first["ms"] == 1.5
    assert "status" not in first and first["level"] == "info"
    assert second == {**second, "msg": 'plain "text"', "level": "warning"}


def test_debug_is_genmos_debug_not_every_librarys(restore_logging):
    out = io.StringIO()
    logs.configure("debug", stream=out)
    logging.getLogger("genmos.server.rpc").debug("mine")
    logging.getLogger("numba.core.ssa").debug("not mine")
    logging.getLogger("numba.core.ssa").warning("a library's warning")
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and lines[0].endswith("genmos.server.rpc mine"), lines
    assert lines[1].endswith("a library's warning")


def test_serve_log_json_and_level_from_the_command_line():
    with serve_process("--log-json", "--log-level", "warning") as (proc, address):
        with GenMOSClient(address, timeout_s=10) as c:
            c.create_agent("cli-log", {"targets": ["cup"]})  # INFO: not shown at warning
            with pytest.raises(GenMOSError):
                c.robot_belief("ghost")
        proc.terminate()
        _, err = proc.communicate(timeout=10)
    records = [json.loads(x) for x in err.splitlines() if x.strip()]
    rpcs = [r for r in records if r["logger"] == "genmos.server.rpc"]
    assert [r["rpc"] for r in rpcs] == ["GetRobotBelief"]
    assert rpcs[0]["robot_id"] == "ghost" and rpcs[0]["status"] == "FAILED"
    assert rpcs[0]["level"] == "warning" and "ghost" in rpcs[0]["error"]


def test_serve_rejects_an_unknown_log_level(capsys):
    from genmos.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["serve", "--log-level", "loud"])
    assert exit_.value.code == 2 and "--log-level" in capsys.readouterr().err
