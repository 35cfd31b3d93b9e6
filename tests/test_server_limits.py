"""A server nobody can hold hostage: plans stop on Reset, on a client's cancel or deadline and
on server stop; at most K plans compute at once, more wait in a bounded queue or are refused as
busy; health checks are answered while long plans run; SIGTERM stops `genmos serve` mid-plan.

The echo agent's ``plan_delay_s`` "thinks" by checking the genmos.interrupt token as a real
planner does; one test drives a real POUCT plan that would otherwise run for minutes.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import threading
import time

import grpc
import numpy as np
import pytest
from fixture_helpers import plan_in_thread
from grpc_health.v1 import health_pb2, health_pb2_grpc

from genmos.agent import Observation
from genmos.client import GenMOSClient, GenMOSError
from genmos.geometry import Pose
from genmos.proto import genmos_pb2 as pb
from genmos.proto import genmos_pb2_grpc as pb_grpc
from genmos.server.service import GenMOSServer

POSE = Pose([0.5, 0.5, 1.0])
CLOUD = np.random.default_rng(0).random((50, 3)) * 4
SLOW = {"targets": ["cup"], "plan_delay_s": 10}


def health(address: str, timeout: float = 2.0) -> int:
    with grpc.insecure_channel(address) as ch:
        return (
            health_pb2_grpc.HealthStub(ch)
            .Check(health_pb2.HealthCheckRequest(), timeout=timeout)
            .status
        )


def build(client: GenMOSClient, rid: str, config=SLOW) -> None:
    client.create_agent(rid, config)
    client.update_search_region(rid, CLOUD, POSE)


def wait_until(predicate, timeout: float = 5.0) -> None:
    end = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < end, "condition not reached in time"
        time.sleep(0.01)


@pytest.fixture()
def server():
    with GenMOSServer(port=0, agent="echo", max_workers=12, max_plans=2, max_plan_queue=2) as s:
        yield s


def test_reset_stops_a_running_plan_within_a_second(server):
    with GenMOSClient(server.address, timeout_s=30) as c:
        build(c, "r")
        thread, out = plan_in_thread(server.address, "r")
        wait_until(lambda: server.service.plan_slots.running == 1)
        t0 = time.monotonic()
        c.reset("r")
        assert time.monotonic() - t0 < 1.0
        thread.join(5)
        assert "stopped: the session was reset" in str(out["error"])
        assert out["seconds"] < 3
        assert server.service.plan_slots.running == 0


def test_a_client_deadline_bounds_the_plan_and_the_reply_arrives(server):
    with GenMOSClient(server.address, timeout_s=30) as c:
        build(c, "d")
    with GenMOSClient(server.address, timeout_s=1.0) as quick:
        t0 = time.monotonic()
        result = quick.plan_action("d")  # the plan stops before the deadline, with an action
        assert time.monotonic() - t0 < 1.0
        assert result.planning_time_s < 1.0


def test_a_cancelled_call_stops_its_plan(server):
    with GenMOSClient(server.address, timeout_s=30) as c:
        build(c, "x")
        with grpc.insecure_channel(server.address) as ch:
            future = pb_grpc.GenMOSStub(ch).PlanAction.future(
                pb.PlanActionRequest(robot_id="x"), timeout=30
            )
            wait_until(lambda: server.service.plan_slots.running == 1)
            t0 = time.monotonic()
            future.cancel()
            wait_until(lambda: server.service.plan_slots.running == 0, 2.0)
            assert time.monotonic() - t0 < 1.0
        c.reset("x")


def test_k_plans_at_once_a_bounded_queue_then_busy_and_health_answers(server):
    # 2 plans run, 2 wait, the fifth is refused at once; health checks answer throughout.
    ids = [f"k{i}" for i in range(5)]
    with GenMOSClient(server.address, timeout_s=30) as c:
        for rid in ids:
            build(c, rid)
        runs = [plan_in_thread(server.address, rid) for rid in ids[:4]]
        slots = server.service.plan_slots
        wait_until(lambda: slots.running == 2 and slots.waiting == 2)
        with pytest.raises(GenMOSError, match="busy: 2 plans running and 2 waiting"):
            c.plan_action(ids[4])
        for _ in range(5):
            t0 = time.monotonic()
            assert health(server.address) == health_pb2.HealthCheckResponse.SERVING
            assert time.monotonic() - t0 < 1.0
        assert slots.running == 2 and slots.waiting == 2
        for rid in ids[:4]:
            c.reset(rid)
        for thread, out in runs:
            thread.join(5)
            assert "stopped" in str(out["error"]) and out["seconds"] < 5
        assert slots.running == 0 and slots.waiting == 0
        c.reset(ids[4])


def test_unary_calls_beyond_the_pool_are_refused_and_health_still_answers():
    # 5 workers: 3 unary calls admitted (one worker kept for health, one for Reset), the 4th
    # refused at once in the protocol's form (FAILED, not a gRPC error); a Reset still gets
    # through and stops its robot's plan.
    with GenMOSServer(port=0, agent="echo", max_workers=5, max_plans=3) as server:
        with GenMOSClient(server.address, timeout_s=30) as c:
            for i in range(4):
                build(c, f"p{i}")
            runs = [plan_in_thread(server.address, f"p{i}") for i in range(3)]
            wait_until(lambda: server.service.plan_slots.running == 3)
            with pytest.raises(GenMOSError) as busy:
                c.plan_action("p3")
            assert busy.value.code is None and busy.value.status == "FAILED"
            assert "the server is full" in str(busy.value)
            assert health(server.address) == health_pb2.HealthCheckResponse.SERVING
            c.reset("p0")
            runs[0][0].join(5)
            assert "stopped: the session was reset" in str(runs[0][1]["error"])
        t0 = time.monotonic()
    assert time.monotonic() - t0 < 3  # stop() cancelled the three plans
    for thread, out in runs:
        thread.join(5)
        assert not thread.is_alive() and out["seconds"] < 6


def test_a_real_pouct_plan_stops_on_reset():
    pytest.importorskip("genmos.mission.build")
    mission = {
        "targets": [{"id": "cup", "size": [0.12, 0.12, 0.12]}],
        "search": {
            "octree_size": 16,
            "resolution": 0.2,
            "planner": {"kind": "pouct", "num_sims": 100000, "max_depth": 8},
            "view_graph": {"num_candidates": 100, "height_range": [0.3, 1.2]},
        },
        "area": {"bounds": {"min": [0, 0, 0], "max": [3.2, 3.2, 1.6]}, "point_cloud": "none"},
        "seed": 3,
    }
    with GenMOSServer(port=0, agent="genmos", max_workers=8) as server:
        with GenMOSClient(server.address, timeout_s=60) as c:
            # a first plan compiles the kernels and samples the view graph (not interruptible)
            quick = {**mission, "search": {**mission["search"], "planner": {"num_sims": 5}}}
            c.create_agent("warm", quick)
            c.update_search_region("warm", None, Pose([0.2, 0.2, 1.0]))
            c.plan_action("warm")
            c.create_agent("real", mission)
            c.update_search_region("real", None, Pose([0.2, 0.2, 1.0]))
            thread, out = plan_in_thread(server.address, "real", timeout_s=120)
            wait_until(lambda: server.service.plan_slots.running == 1, 10)
            time.sleep(0.5)  # well inside the search
            t0 = time.monotonic()
            c.reset("real")
            assert time.monotonic() - t0 < 1.0
            thread.join(5)
            assert "stopped: the session was reset" in str(out["error"])


def test_sigterm_and_sigint_stop_serve_mid_plan():
    for sig in (signal.SIGTERM, signal.SIGINT):
        proc = subprocess.Popen(
            [sys.executable, "-m", "genmos.cli", "serve", "--port", "0", "--agent", "echo"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            line = proc.stdout.readline()
            address = re.search(r"listening on (127\.0\.0\.1:\d+)", line).group(1)
            with GenMOSClient(address, timeout_s=30) as c:
                build(c, "busy")
            thread, out = plan_in_thread(address, "busy")
            time.sleep(0.5)
            t0 = time.monotonic()
            proc.send_signal(sig)
            assert proc.wait(timeout=10) == 0
            assert time.monotonic() - t0 < 4
            thread.join(5)
            assert "error" in out and out["seconds"] < 6
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()


def test_the_client_carries_the_current_deadline_and_cancel_to_the_server(server):
    from genmos import interrupt

    with GenMOSClient(server.address, timeout_s=30) as c:
        build(c, "tok")
        t0 = time.monotonic()
        with interrupt.scope(interrupt.CancelToken.after(0.6)):
            # a mission's budget left: the plan stops in time, with an action
            action = c.plan_action("tok").action
        assert time.monotonic() - t0 < 1.0
        c.process_observation("tok", Observation(POSE, action_id=action.action_id))
        token = interrupt.CancelToken()
        threading.Timer(0.3, token.cancel, args=("the mission stopped",)).start()
        t0 = time.monotonic()
        with interrupt.scope(token), pytest.raises(interrupt.Cancelled, match="mission stopped"):
            c.plan_action("tok")
        assert time.monotonic() - t0 < 1.0
        wait_until(lambda: server.service.plan_slots.running == 0, 2.0)
        c.reset("tok")


def test_thirty_two_long_plans_do_not_freeze_the_server():
    # issue 20: 32 PlanAction calls with num_sims 1e8 froze the server, health check included
    with GenMOSServer(port=0, agent="echo", max_workers=32, max_plans=2) as server:
        with GenMOSClient(server.address, timeout_s=30) as c:
            ids = [f"long-{i}" for i in range(32)]
            for rid in ids:
                build(c, rid)
            runs = [plan_in_thread(server.address, rid) for rid in ids]
            slots = server.service.plan_slots
            wait_until(lambda: slots.running == 2 and sum("error" in o for _, o in runs) > 0)
            for _ in range(5):
                t0 = time.monotonic()
                assert health(server.address) == health_pb2.HealthCheckResponse.SERVING
                assert time.monotonic() - t0 < 1.0
            refused = [o["error"] for _, o in runs if "error" in o]
            # the plan queue's "busy" or, past the 30 admitted calls, the pool's "full"
            assert all("busy" in str(e) or "server is full" in str(e) for e in refused)
            t0 = time.monotonic()
            for rid in ids:
                c.reset(rid)
            for thread, _ in runs:
                thread.join(5)
            assert time.monotonic() - t0 < 5
            assert slots.running == 0 and slots.waiting == 0
            assert all("error" in o for _, o in runs)  # every plan stopped or refused
