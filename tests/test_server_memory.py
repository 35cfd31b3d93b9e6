"""Memory budgets: CreateAgent refuses a config whose agent would exceed the session budget
(--max-session-mb) or the server's budget for all sessions (--max-total-mb), with the estimate
in the message; the estimate bounds the measured peak of a real agent from above."""

from __future__ import annotations

import tracemalloc

import pytest

from genmos.agent import Observation
from genmos.client import GenMOSClient, GenMOSError
from genmos.geometry import Pose
from genmos.server.memory import MIB, local_agent_bytes
from genmos.server.service import GenMOSServer


def mission(octree: int, targets: int = 1) -> dict:
    side = octree * 0.1
    return {
        "targets": [{"id": f"c{i}", "size": [0.12, 0.12, 0.12]} for i in range(targets)],
        "search": {
            "octree_size": octree,
            "resolution": 0.1,
            "planner": {"kind": "greedy"},
            "view_graph": {"num_candidates": 100, "height_range": [0.3, 1.2]},
        },
        "area": {"bounds": {"min": [0, 0, 0], "max": [side, side, side]}, "point_cloud": "none"},
    }


@pytest.mark.parametrize("octree, targets", [(32, 1), (64, 2)])
def test_the_estimate_bounds_a_real_agents_peak(octree, targets):
    from genmos.local3d.agent import LocalSearchAgent
    from genmos.mission.build import agent_config_from_dict

    config = agent_config_from_dict(mission(octree, targets))
    tracemalloc.start()
    try:
        agent = LocalSearchAgent(config, None, Pose([0.2, 0.2, 1.0]))
        action = agent.plan()
        agent.update(Observation(action.viewpoint, [], action_id=action.action_id))
        agent.object_belief("c0", 0)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    estimate = local_agent_bytes(octree, targets, config.view_graph.num_nodes)
    assert peak <= estimate <= 3 * peak, (peak / MIB, estimate / MIB)


def test_an_oversized_octree_is_refused_at_create_agent_with_the_estimate():
    with GenMOSServer(port=0, agent="genmos", max_workers=8) as server:
        with GenMOSClient(server.address, timeout_s=30) as c:
            with pytest.raises(GenMOSError) as e:
                c.create_agent("huge", mission(1024))
            text = e.value.message
            assert (
                f"about {local_agent_bytes(1024, 1, 10) / MIB:,.0f} MiB" in text
                and "4,096 MiB a session may use" in text
            )
            assert "search.octree_size" in text and "--max-session-mb" in text
            assert server.registry.robot_ids() == []
            c.create_agent("fine", mission(32))
            c.reset("fine")


def test_session_and_total_budgets():
    one = local_agent_bytes(32, 1, 10) / MIB  # ~120 MiB
    with GenMOSServer(
        port=0, agent="genmos", max_workers=8, max_session_mb=130, max_total_mb=2.5 * one
    ) as server:
        with GenMOSClient(server.address, timeout_s=30) as c:
            with pytest.raises(GenMOSError, match="more than the 130 MiB a session may use"):
                c.create_agent("big", mission(64))
            c.create_agent("r1", mission(32))
            c.create_agent("r2", mission(32))
            with pytest.raises(GenMOSError, match="for all sessions \\(--max-total-mb\\)"):
                c.create_agent("r3", mission(32))
            c.create_agent("r2", mission(32))  # replacing a pending session is no addition
            c.reset("r1")
            c.create_agent("r3", mission(32))  # room again
            assert server.registry.robot_ids() == ["r2", "r3"]
            for rid in ("r2", "r3"):
                c.reset(rid)


def test_bad_budgets_are_refused(capsys):
    with pytest.raises(ValueError, match="max_session_mb"):
        GenMOSServer(port=0, agent="echo", max_session_mb=0)
    from genmos.cli import main

    assert main(["serve", "--agent", "echo", "--port", "0", "--max-total-mb", "-1"]) != 0
    assert "max_total_mb" in capsys.readouterr().err
