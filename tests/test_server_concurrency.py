"""Many robots at once: 8 x 50 and 32 x 15 steps with no error and no cross-talk, per-robot
locks, and no thread or stream left behind (or spinning) once clients go away."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from genmos.agent import MoveAction, Observation, RegionRequest
from genmos.client import GenMOSClient
from genmos.geometry import Box3D, Pose
from genmos.server.echo import EchoAgent, EchoConfig
from genmos.server.service import GenMOSServer
from genmos.types import Detection

ROBOTS, STEPS = 8, 50
CLOUD = np.random.default_rng(1).random((50, 3)) * 4


def robot_config(i: int) -> dict:
    return {"targets": [f"t{i}a", f"t{i}b"], "seed": 100 + i, "region_every": 7}


def drive(step_fn, i: int, steps: int) -> list:
    """The same scripted robot for the in-process agent and the remote one: returns the trace.

    ``step_fn("plan", None)`` -> action; ``step_fn("update", obs)`` -> labelled counts;
    ``step_fn("region", obs)`` answers a RegionRequest (UpdateSearchRegion) -> None.
    """
    trace = []
    pose = Pose([0.2 * i, 0.1, 1.0])
    for k in range(steps):
        action = step_fn("plan", None)
        viewpoint = action.viewpoint.as_list() if isinstance(action, MoveAction) else None
        trace.append((type(action).__name__, action.action_id, viewpoint))
        if isinstance(action, RegionRequest):
            step_fn("region", Observation(pose, point_cloud=CLOUD[:5], action_id=action.action_id))
            continue
        if isinstance(action, MoveAction):
            pose = action.viewpoint
        dets = []
        if k % 5 == 4:  # see one of this robot's targets now and then, somewhere robot-specific
            centre = [0.5 + 0.3 * (i % 8), 1.0 + 0.1 * (k % 2), 0.5]  # inside the 4 m grid
            dets = [Detection(f"t{i}{'ab'[k % 2]}", Box3D(centre, [0.1, 0.1, 0.1]))]
        obs = Observation(pose, dets, action_id=action.action_id, elapsed_s=0.5)
        trace.append(sorted(step_fn("update", obs).items()))
    return trace


def in_process_trace(i: int, steps: int) -> list:
    agent = EchoAgent(EchoConfig.from_dict(robot_config(i)), CLOUD, Pose([0, 0, 0]))

    def step(kind, obs):
        if kind == "plan":
            return agent.plan()
        report = agent.update(obs)  # the server feeds a region answer to update() the same way
        return report.labelled

    return drive(step, i, steps) + [sorted(agent.found())]


@pytest.fixture(scope="module")
def server():
    with GenMOSServer(port=0, agent="echo", max_workers=24) as s:
        yield s


@pytest.mark.parametrize("robots, steps", [(ROBOTS, STEPS), (32, 15)])
def test_robots_no_cross_talk(robots, steps):
    # each robot holds a ListenServer stream (a worker each) and makes unary calls beside it
    with GenMOSServer(
        port=0, agent="echo", max_workers=2 * robots + 8, max_listeners=robots + 2
    ) as server:
        _robots_no_cross_talk(server, robots, steps)


def _robots_no_cross_talk(server, robots: int, steps: int):
    traces: dict[int, list] = {}
    errors: list[BaseException] = []
    events: dict[int, list] = {i: [] for i in range(robots)}
    start = threading.Barrier(robots)

    def robot(i: int):
        rid = f"robot-{i}"
        try:
            with GenMOSClient(server.address, timeout_s=30) as c:
                c.create_agent(rid, robot_config(i))
                stream = c.listen(rid)
                reader = threading.Thread(target=lambda: events[i].extend(stream), daemon=True)
                reader.start()
                c.update_search_region(rid, CLOUD, Pose([0, 0, 0]))
                start.wait(timeout=10)

                def step(kind, obs):
                    if kind == "plan":
                        return c.plan_action(rid).action
                    if kind == "region":
                        return c.update_search_region(
                            rid, obs.point_cloud, obs.camera_pose, action_id=obs.action_id
                        )
                    return c.process_observation(rid, obs).report.labelled

                trace = drive(step, i, steps)
                beliefs = c.object_beliefs(rid, level=1)
                assert set(beliefs) == set(robot_config(i)["targets"])
                traces[i] = trace + [sorted(c.robot_belief(rid).found)]
                c.reset(rid)
                reader.join(5)
        except BaseException as exc:  # reported below with the robot's number
            errors.append(exc)

    threads = [threading.Thread(target=robot, args=(i,)) for i in range(robots)]
    t0 = time.monotonic()
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert not errors, errors
    assert time.monotonic() - t0 < 60
    for i in range(robots):
        assert traces[i] == in_process_trace(i, steps), (
            f"robot {i} diverged from its in-process twin"
        )
        assert traces[i][-1], f"robot {i} found nothing"
        kinds = [e.kind for e in events[i]]
        assert kinds[0] == "listening" and kinds[-1] == "reset"
        assert all(e.robot_id == f"robot-{i}" for e in events[i])
        found_ids = {e.found.object_id for e in events[i] if e.kind == "found"}
        assert found_ids == set(traces[i][-1]) and all(f.startswith(f"t{i}") for f in found_ids)
        n_region = sum(
            1 for row in traces[i] if isinstance(row, tuple) and row[0] == "RegionRequest"
        )
        assert sum(1 for e in events[i] if e.kind == "region_request") == n_region > 0
    assert server.registry.robot_ids() == []


def test_a_slow_robot_does_not_block_another(server):
    with GenMOSClient(server.address) as c:
        c.create_agent("slow", {"targets": ["x"], "plan_delay_s": 1.0})
        c.create_agent("fast", {"targets": ["y"]})
        c.update_search_region("slow", None, Pose([0, 0, 0]))
        c.update_search_region("fast", None, Pose([0, 0, 0]))
        slow = threading.Thread(target=c.plan_action, args=("slow",))
        slow.start()
        time.sleep(0.1)
        t0 = time.monotonic()
        for _ in range(5):
            a = c.plan_action("fast").action
            c.process_observation("fast", Observation(Pose([0, 0, 0]), action_id=a.action_id))
        assert time.monotonic() - t0 < 0.6, "robot 'fast' waited for robot 'slow'"
        assert slow.is_alive()
        slow.join(5)
        c.reset("slow")
        c.reset("fast")


def _wait(pred, timeout=5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.02)
    return pred()


def test_no_thread_or_stream_left_behind(server):
    def cycle(k: int):
        clients = [GenMOSClient(server.address) for _ in range(6)]
        readers = []
        for j, c in enumerate(clients):
            rid = f"leak-{k}-{j}"
            c.create_agent(rid, {"targets": ["cup"]})
            c.update_search_region(rid, None, Pose([0, 0, 0]))
            it = iter(c.listen(rid))
            assert next(it).kind == "listening"
            readers.append(it)
            a = c.plan_action(rid).action
            if j % 2:  # half of them vanish mid-action, with a stream open
                continue
            c.process_observation(rid, Observation(Pose([0, 0, 0]), action_id=a.action_id))
        assert server.service.streams == 6
        for c in clients:  # go away without cancelling or resetting anything
            c.close()
        # The disconnect callback ends a stream at once; the 5 s wake-up is only a safety net.
        assert _wait(
            lambda: server.service.streams == 0 and server.service.in_flight == 0, timeout=2.0
        ), f"streams={server.service.streams} in_flight={server.service.in_flight}"
        assert server.registry.listeners == 0
        for j in range(6):
            with GenMOSClient(server.address) as c:
                c.reset(f"leak-{k}-{j}")

    def others() -> list[str]:
        # The server's worker pool grows lazily up to max_workers: a worker first needed in a
        # later cycle (more calls at once on a busy machine) is not a leak, so it is bounded
        # apart from every other thread, which must come back to the warm-up's count.
        return [t.name for t in threading.enumerate() if not t.name.startswith("genmos-rpc")]

    def workers() -> int:
        return sum(t.name.startswith("genmos-rpc") for t in threading.enumerate())

    cycle(0)  # warm up the server
    baseline = len(others())
    for k in range(1, 4):
        cycle(k)
    assert _wait(lambda: len(others()) <= baseline), (
        f"{len(others())} threads now, {baseline} after the warm-up: " + ", ".join(sorted(others()))
    )
    assert workers() <= server.max_workers


def test_idle_streams_do_not_spin(server):
    with GenMOSClient(server.address) as c:
        for j in range(4):
            c.create_agent(f"idle-{j}", {"targets": ["cup"]})
        streams = [c.listen(f"idle-{j}") for j in range(4)]
        its = [iter(s) for s in streams]
        for it in its:
            assert next(it).kind == "listening"
        cpu0, t0 = time.process_time(), time.monotonic()
        time.sleep(1.0)
        cpu = time.process_time() - cpu0
        wall = time.monotonic() - t0
        for s in streams:
            s.cancel()
        for j in range(4):
            c.reset(f"idle-{j}")
    # Four streams blocked for a second: a spinning loop would burn about a core (~1 s CPU).
    assert cpu < 0.25 * wall, f"{cpu:.3f} s CPU in {wall:.2f} s with 4 idle streams"


def _small_mission(i: int) -> dict:
    planner = (
        {"kind": "greedy"} if i % 2 == 0 else {"kind": "pouct", "num_sims": 10, "max_depth": 3}
    )
    return {
        "targets": [{"id": f"cup{i}", "size": [0.12, 0.12, 0.12]}],
        "search": {
            "octree_size": 16,
            "resolution": 0.2,
            "origin": [0.0, 0.0, 0.0],
            "planner": planner,
            "view_graph": {"num_candidates": 100, "height_range": [0.3, 1.2]},
        },
        "area": {"bounds": {"min": [0, 0, 0], "max": [3.2, 3.2, 1.6]}, "point_cloud": "none"},
        "seed": 10 + i,
    }


def _local_drive(agent, i: int, steps: int) -> list:
    from genmos.geometry import look_at

    pose = look_at([0.2 + 0.1 * i, 0.2, 1.0], [1.6, 1.6, 0.5])
    trace = []
    for _ in range(steps):  # the target is never seen: every step is a full plan/update
        action = agent.plan()
        trace.append(action.action_id)
        if isinstance(action, MoveAction):
            pose = action.viewpoint
        agent.update(Observation(pose, [], action_id=action.action_id, elapsed_s=0.5))
    return trace


# The real agent costs tens of ms a step on a loaded 2-core machine (the frustum kernel): the
# 50-step run is the echo test above; this one shows 8 real agents side by side over gRPC.
LOCAL_STEPS = 10


def test_eight_real_local_agents_concurrently():
    pytest.importorskip("genmos.mission.build")
    from genmos.client import RemoteSearchAgent
    from genmos.local3d.agent import LocalSearchAgent
    from genmos.mission.build import agent_config_from_dict

    start = Pose([0.2, 0.2, 1.0])
    traces: dict[int, list] = {}
    errors: list[BaseException] = []

    def robot(address: str, i: int):
        try:
            with RemoteSearchAgent(address, f"local-{i}", _small_mission(i), None, start) as agent:
                traces[i] = _local_drive(agent, i, LOCAL_STEPS)
                assert set(agent.beliefs()) == {f"cup{i}"} and not agent.found()
        except BaseException as exc:
            errors.append(exc)

    with GenMOSServer(port=0, agent="genmos", max_workers=16) as server:
        threads = [threading.Thread(target=robot, args=(server.address, i)) for i in range(ROBOTS)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(120)
        assert not errors, errors
        assert server.registry.robot_ids() == []
    twins: dict[int, list] = {}

    def twin(i: int):
        agent = LocalSearchAgent(agent_config_from_dict(_small_mission(i)), None, start)
        twins[i] = _local_drive(agent, i, LOCAL_STEPS)

    # Greedy robots are deterministic: compare them with in-process twins (run in threads too,
    # as the server runs its agents).
    threads = [threading.Thread(target=twin, args=(i,)) for i in range(0, ROBOTS, 2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    for i in range(0, ROBOTS, 2):
        assert traces[i] == twins[i], f"robot {i} diverged from its in-process twin"
    assert all(len(traces[i]) == LOCAL_STEPS for i in range(ROBOTS))
