"""Agents in worker processes (`genmos serve --workers N`): the same seeds give the same
actions as in-process; Reset, a client's deadline and a cancel stop a plan in a worker; a
worker that dies fails only its robots' calls, with a message, and is replaced."""

from __future__ import annotations

import gc
import os
import signal
import threading
import time

import grpc
import pytest
from fixture_helpers import plan_in_thread
from grpc_health.v1 import health_pb2, health_pb2_grpc

from genmos.agent import MoveAction, Observation
from genmos.client import GenMOSClient, GenMOSError
from genmos.geometry import Pose, look_at
from genmos.server.service import GenMOSServer

POSE = Pose([0.5, 0.5, 1.0])
SLOW = {"targets": ["cup"], "plan_delay_s": 10}


def _health(address: str) -> int:
    with grpc.insecure_channel(address) as ch:
        stub = health_pb2_grpc.HealthStub(ch)
        return stub.Check(health_pb2.HealthCheckRequest(), timeout=5).status


def _wait_until(predicate, timeout: float = 30.0) -> None:
    end = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < end, "condition not reached in time"
        time.sleep(0.02)


def _trace(c: GenMOSClient, rid: str, steps: int) -> list:
    pose, out = look_at([0.2, 0.2, 1.0], [1.6, 1.6, 0.5]), []
    for _ in range(steps):
        action = c.plan_action(rid).action
        if isinstance(action, MoveAction):
            pose = action.viewpoint
        out.append((type(action).__name__, action.action_id, pose.as_list()))
        report = c.process_observation(rid, Observation(pose, [], action_id=action.action_id))
        out.append((report.report.visible, report.done))
    return out


def _drive_all(address: str, missions: dict, steps: int) -> dict:
    from genmos.server.bench import local16_floor

    traces, errors = {}, []

    def robot(rid: str) -> None:
        try:
            with GenMOSClient(address, timeout_s=300) as c:
                c.create_agent(rid, missions[rid])
                c.update_search_region(
                    rid, local16_floor(), look_at([0.2, 0.2, 1.0], [1.6, 1.6, 0.5])
                )
                traces[rid] = _trace(c, rid, steps)
                c.reset(rid)
        except BaseException as exc:
            errors.append(exc)

    threads = [threading.Thread(target=robot, args=(rid,)) for rid in missions]
    for t in threads:
        t.start()
    for t in threads:
        t.join(300)
    assert not errors, errors
    return traces


def test_same_seeds_same_actions_in_process_and_in_worker_processes():
    pytest.importorskip("genmos.factory")
    from genmos.server.bench import local16_mission

    missions = {}
    for i in range(3):
        m = local16_mission(10 + i)
        if i == 2:  # a seeded POUCT too (a fixed number of simulations, no time limit)
            m["search"]["planner"] = {"kind": "pouct", "num_sims": 60, "max_depth": 6}
        missions[f"r{i}"] = m
    from genmos.local3d import warmup

    warmup.warm_up()  # as genmos serve does: no kernel compiles inside the first plans
    kw = {"max_sessions": 8, "max_plans": 8, "lock_timeout_s": 300}
    with GenMOSServer(port=0, agent="genmos", **kw) as server:
        in_process = _drive_all(server.address, missions, 6)
    with GenMOSServer(port=0, agent="genmos", workers=2, **kw) as server:
        in_workers = _drive_all(server.address, missions, 6)
        assert sorted(w.agents for w in server.pool.workers) == [0, 0]
    assert in_workers == in_process


@pytest.fixture(scope="module")
def server():
    with GenMOSServer(port=0, agent="echo", max_sessions=16, workers=2) as s:
        yield s


def _build(c: GenMOSClient, rid: str, config=SLOW) -> None:
    c.create_agent(rid, config)
    c.update_search_region(rid, None, POSE)


def test_reset_deadline_and_cancel_stop_a_plan_in_a_worker(server):
    with GenMOSClient(server.address, timeout_s=60) as c:
        _build(c, "slow")
        thread, out = plan_in_thread(server.address, "slow")
        _wait_until(lambda: server.service.plan_slots.running == 1)
        time.sleep(0.2)  # the plan is running in its worker
        t0 = time.monotonic()
        c.reset("slow")
        thread.join(5)
        assert time.monotonic() - t0 < 2.0
        assert "stopped: the session was reset" in str(out["error"])
        _build(c, "quick")
    with GenMOSClient(server.address, timeout_s=1.0) as quick:
        t0 = time.monotonic()
        result = quick.plan_action("quick")  # the worker's plan stops before the deadline
        assert time.monotonic() - t0 < 1.0 and result.planning_time_s < 1.0
    with GenMOSClient(server.address, timeout_s=60) as c:
        c.reset("quick")
    gc.collect()
    _wait_until(lambda: sum(w.agents for w in server.pool.workers) == 0, 5)


def test_a_dead_worker_fails_only_its_robots_and_is_replaced(server):
    config = {"targets": ["cup"], "seed": 3}
    with GenMOSClient(server.address, timeout_s=60) as c:
        _build(c, "a", config)
        _build(c, "b", config)
        pid_a = server.registry.get("a").agent.worker_pid
        pid_b = server.registry.get("b").agent.worker_pid
        assert pid_a != pid_b  # the least loaded worker takes the next robot
        c.plan_action("a")
        os.kill(pid_a, signal.SIGKILL)
        _wait_until(lambda: server.pool.restarts == 1)
        with pytest.raises(GenMOSError) as lost:
            c.object_beliefs("a", summary_only=True)
        assert lost.value.status == "FAILED" and lost.value.code is None
        assert (
            "agent was lost" in lost.value.message and "exited with code -9" in lost.value.message
        )
        assert "Reset the robot and send CreateAgent again" in lost.value.message
        _trace_b = c.plan_action("b")  # the other worker's robot goes on
        assert _trace_b.action.action_id
        assert _health(server.address) == health_pb2.HealthCheckResponse.SERVING
        c.reset("a")
        _build(c, "a", config)  # on the new worker (or the other one)
        assert c.plan_action("a").action.action_id
        assert server.registry.get("a").agent.worker_pid != pid_a
        c.reset("a")
        c.reset("b")


def test_a_reply_wakes_its_waiter_once_set_and_stays_set():
    import threading

    from genmos.server.workers import _Reply

    reply = _Reply()
    assert reply.wait(0.01) is False and reply.value is None  # nothing yet: the wait times out
    t = threading.Timer(0.05, reply.set, args=(("ok", 1),))
    t.start()
    assert reply.wait(5.0) is True and reply.value == ("ok", 1)
    assert reply.wait(0.0) is True  # a later look sees it at once
    t.join()
