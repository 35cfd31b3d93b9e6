"""The server's RPC limits agree with --max-robots: every robot up to that bound, each with a
ListenServer stream and one call at a time, is served; past it, and past an explicit smaller
pool, the refusal is the protocol's FAILED "the server is full", never RESOURCE_EXHAUSTED.

Before the pool was sized from --max-robots (32 workers, 16 streams, 128 RPCs for 256 robots),
the 64 concurrent robots below had calls refused with RESOURCE_EXHAUSTED and streams refused.
"""

from __future__ import annotations

import threading
import time

import grpc
import numpy as np
from grpc_health.v1 import health_pb2, health_pb2_grpc

from genmos.agent import MoveAction, Observation
from genmos.client import GenMOSClient, GenMOSError
from genmos.geometry import Pose
from genmos.server.limits import default_workers
from genmos.server.service import GenMOSServer

POSE = Pose([0.5, 0.5, 1.0])
CLOUD = np.random.default_rng(0).random((20, 3)) * 4


def _health(address: str) -> int:
    with grpc.insecure_channel(address) as ch:
        stub = health_pb2_grpc.HealthStub(ch)
        return stub.Check(health_pb2.HealthCheckRequest(), timeout=5).status


def _drive_at_once(address: str, ids: list[str], steps: int) -> tuple[dict, list]:
    """Every robot plans and observes ``steps`` times, all starting together; returns
    (steps done per robot, the GenMOSErrors raised)."""
    done = {rid: 0 for rid in ids}
    errors: list = []
    start = threading.Barrier(len(ids))

    def robot(rid: str) -> None:
        with GenMOSClient(address, timeout_s=60) as c:
            start.wait(30)
            pose = POSE
            for _ in range(steps):
                try:
                    action = c.plan_action(rid).action
                    if isinstance(action, MoveAction):
                        pose = action.viewpoint
                    c.process_observation(rid, Observation(pose, [], action_id=action.action_id))
                    done[rid] += 1
                except GenMOSError as exc:
                    errors.append(exc)
                    return

    threads = [threading.Thread(target=robot, args=(rid,)) for rid in ids]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    return done, errors


def test_default_pool_holds_a_call_and_a_stream_per_robot():
    s = GenMOSServer(port=0, agent="echo", max_sessions=10)
    assert s.registry.max_listeners == 10
    assert s.max_workers == default_workers(10, 10) == 22
    # an explicit pool keeps its old split: half of it for streams
    s = GenMOSServer(port=0, agent="echo", max_sessions=10, max_workers=8)
    assert (s.max_workers, s.registry.max_listeners) == (8, 4)


def test_max_robots_concurrent_robots_with_streams_are_all_served_then_full():
    n = 64
    config = {"targets": ["cup"], "plan_delay_s": 0.2}
    with GenMOSServer(port=0, agent="echo", max_sessions=n, max_plans=n) as server:
        ids = [f"r{i}" for i in range(n)]
        with GenMOSClient(server.address, timeout_s=30) as c:
            for rid in ids:
                c.create_agent(rid, config)
                c.update_search_region(rid, CLOUD, POSE)
            streams = [c.listen(rid) for rid in ids]  # one stream per robot holds a worker
            firsts = [next(iter(s)) for s in streams]
            assert all(e.message == "listening" for e in firsts)
            t0 = time.monotonic()
            health: list[int] = []
            checker = threading.Thread(target=lambda: health.append(_health(server.address)))
            checker.start()
            done, errors = _drive_at_once(server.address, ids, steps=3)
            checker.join(10)
            assert errors == [] and set(done.values()) == {3}
            assert server.admission.refused == 0
            assert health == [health_pb2.HealthCheckResponse.SERVING]
            assert time.monotonic() - t0 < 20  # the plans ran side by side, not one by one
            try:
                c.create_agent("one-too-many", config)
                raise AssertionError("the 65th robot was accepted")
            except GenMOSError as exc:
                assert exc.code is None and exc.status == "FAILED"
                assert f"the server is full: it already serves {n} robots" in exc.message
            for s in streams:
                s.cancel()
            end = time.monotonic() + 10
            while server.service.streams and time.monotonic() < end:
                time.sleep(0.02)  # every stream ends (and logs) before the server stops
            assert server.service.streams == 0


def test_calls_beyond_an_explicit_pool_are_failed_server_full_not_resource_exhausted():
    # 8 workers: 6 unary calls at once (one worker kept for health checks, one for Reset)
    config = {"targets": ["cup"], "plan_delay_s": 0.5}
    with GenMOSServer(port=0, agent="echo", max_workers=8, max_plans=12) as server:
        ids = [f"r{i}" for i in range(12)]
        with GenMOSClient(server.address, timeout_s=30) as c:
            for rid in ids:
                c.create_agent(rid, config)
                c.update_search_region(rid, CLOUD, POSE)
        done, errors = _drive_at_once(server.address, ids, steps=1)
        assert errors, "12 plans of 0.5 s at once fit in a pool of 8"
        for exc in errors:
            assert exc.code is None, exc  # an OK RPC: never RESOURCE_EXHAUSTED
            assert exc.status == "FAILED" and "the server is full" in exc.message
            assert exc.rpc == "PlanAction"
        assert sum(done.values()) + len(errors) == len(ids)
        assert server.admission.refused == len(errors)
        assert _health(server.address) == health_pb2.HealthCheckResponse.SERVING
