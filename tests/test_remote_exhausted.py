"""A remote agent passes ``exhausted``: the same frontier search of a closed room, run in
process and on a genmos server (agents in the server's process and in a worker process),
ends *explored* with the same actions; the wire fields themselves (ProcessObservation and
GetRobotBelief replies) say what the server agent says."""

from __future__ import annotations

import pytest
from mission_fakes import ScriptedDriver, closed_room, fake_mission, fake_registry

from genmos.client import GenMOSClient, RemoteSearchAgent
from genmos.geometry import look_at
from genmos.mission import build
from genmos.mission.runner import run_mission
from genmos.mission.steplog import StepLog, read_steps
from genmos.server.service import GenMOSServer

ROOM = closed_room()
START = look_at([0.8, 0.8, 1.0], [2.0, 1.0, 0.5])
FRONTIER = {"mode": "hierarchical", "hierarchical": {"planner": {"kind": "frontier"}}}


def closed_room_mission(server: str | None = None):
    extra = {} if server is None else {"server": server}
    return fake_mission(
        "explore",
        budget={"steps": 400, "time_s": 10000},
        targets=("mug",),  # the near detector sees only the cup: nothing to find
        robot={"plugin": "scripted", "call_timeout_s": 60},
        search=FRONTIER,
        **extra,
    )


def explore(m, tmp_path, name):
    """Run ``m`` from inside the closed room; (result, its step log, plan() saw exhausted)."""
    registry = fake_registry()
    exhausted_at_plan = []

    def factory(mission, registry, point_cloud, camera_pose, camera, seed):
        agent = build.make_agent(mission, registry, ROOM, START, camera, seed)
        real_plan = agent.plan
        agent.plan = lambda: exhausted_at_plan.append(agent.exhausted) or real_plan()
        return agent

    log = tmp_path / f"{name}.jsonl"
    result = run_mission(
        m, registry=registry, agent_factory=factory, poll_s=0.01, observers=[StepLog(log)]
    )
    assert ScriptedDriver.instances[0].closed == 1
    return result, read_steps(log), exhausted_at_plan


def actions(steps) -> list:
    """Each step's action: its kind, id and viewpoint (a move)."""
    return [(r["action"]["kind"], r["action"]["id"], r["action"].get("viewpoint")) for r in steps]


@pytest.fixture(scope="module")
def in_process(tmp_path_factory):
    return explore(closed_room_mission(), tmp_path_factory.mktemp("local"), "local")


@pytest.mark.parametrize("workers", [1, 2])
def test_a_remote_frontier_mission_ends_explored_like_the_in_process_one(
    in_process, workers, tmp_path
):
    local, local_steps, local_plans = in_process
    assert local.status == "explored", local.message
    with GenMOSServer(port=0, agent="genmos", max_workers=4, workers=workers) as server:
        remote, remote_steps, remote_plans = explore(
            closed_room_mission(server.address), tmp_path, "remote"
        )
        assert isinstance(remote.agent, RemoteSearchAgent), remote.message
        assert remote.status == "explored", remote.message
        assert remote.message == local.message
        assert remote.stats.steps == local.stats.steps > 3
        assert actions(remote_steps) == actions(local_steps)
        last = [r["exhausted"] for r in remote_steps]
        assert last == [r["exhausted"] for r in local_steps] == [False] * (len(last) - 1) + [True]
        assert remote_plans and not any(remote_plans)  # never asked to plan once exhausted
        # the robot's state over the wire says the same, and PlanAction says why it cannot
        with GenMOSClient(server.address) as client:
            belief = client.robot_belief(remote.agent.robot_id)
            assert belief.exhausted and not belief.done
        assert remote.agent.exhausted and not remote.agent.done
        with pytest.raises(Exception, match="frontier exploration is complete"):
            remote.agent.plan()
        remote.agent.close()


def test_an_agent_with_targets_left_is_not_exhausted_over_the_wire():
    # the default facade (a local search always has an action): False in every reply
    with GenMOSServer(port=0, agent="echo", max_workers=4) as server:
        with RemoteSearchAgent(server.address, "echo", {"targets": ["cup"]}, None, START) as a:
            assert a.exhausted is False
            with GenMOSClient(server.address) as client:
                assert client.robot_belief("echo").exhausted is False
