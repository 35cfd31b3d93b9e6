"""The mission behaviour tree on a scripted fake driver and a fake agent."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from mission_fakes import (
    CUP,
    START,
    VIEWS,
    FakeAgent,
    ScriptedDriver,
    closed_room,
    fake_mission,
    fake_registry,
)

from genmos.mission.report import report_dict, write_report
from genmos.mission.runner import run_mission
from genmos.mission.schema import Mission, parse


def mission(robot_params=None, budget=None, targets=("cup",), **extra) -> Mission:
    return fake_mission("test", robot_params, budget, targets, **extra)


@pytest.fixture
def registry():
    return fake_registry()


def run(m: Mission, registry, **agent_kwargs):
    agents = []

    def factory(mission, registry, point_cloud, camera_pose, camera, seed):
        agent = FakeAgent([t.id for t in mission.targets], **agent_kwargs)
        agent.created_with = (point_cloud, camera_pose, camera, seed)
        agents.append(agent)
        return agent

    t0 = time.monotonic()
    result = run_mission(m, registry=registry, agent_factory=factory, poll_s=0.01)
    assert time.monotonic() - t0 < 5.0
    [driver] = ScriptedDriver.instances
    return result, driver, (agents[0] if agents else None)


def test_success_finds_the_cup_and_reports(registry, tmp_path):
    result, driver, agent = run(mission({"move_s": 2.0}), registry)
    assert result.status == "success", result.message
    assert driver.closed == 1 and driver.connected
    # move 1, move 2, move 3 (sees the cup), find
    assert [c for c in driver.calls if c.startswith("move")] == ["move ok"] * 3
    assert isinstance(agent.observations[-1].detections[0].box.center, np.ndarray)
    assert [o.elapsed_s for o in agent.observations] == [2.0, 2.0, 2.0, 0.0]
    cloud, pose, camera, seed = agent.created_with
    assert (
        cloud.shape == (3, 3)
        and np.allclose(pose.position, START)
        and camera.fov == 50.0
        and seed == 0
    )
    stats = result.stats
    assert stats.steps == 4 and stats.move_s == 6.0 and stats.failed_moves == 0
    expected = sum(np.linalg.norm(b - a) for a, b in zip([START, *VIEWS[:-1]], VIEWS))
    assert stats.path_length_m == pytest.approx(expected)

    files = write_report(result, tmp_path / "report")
    names = sorted(p.name for p in files)
    assert names == ["belief_map.png", "belief_slices.png", "report.json"]
    for p in files:
        assert p.stat().st_size > 1000 or p.suffix == ".json"
    data = json.loads((tmp_path / "report" / "report.json").read_text())
    assert set(data) == {
        "status",
        "message",
        "found",
        "path_length_m",
        "planning_s",
        "total_s",
        "steps",
        "targets",
        "failed_moves",
        "mission",
        "versions",
    }
    [found] = data["found"]
    assert found["id"] == "cup" and found["position"] == pytest.approx(CUP.tolist())
    assert found["error_m"] == pytest.approx(0.05)  # ground truth is 0.03, 0, 0.04 away
    assert 6.0 <= found["time_s"] <= data["total_s"] and data["steps"] == 4
    assert data["total_s"] == pytest.approx(stats.used_s, abs=1e-3) and data["total_s"] >= 6.0


def test_runs_leave_nothing_on_the_global_blackboard(registry):
    import py_trees

    before = (
        len(py_trees.blackboard.Blackboard.clients),
        len(py_trees.blackboard.Blackboard.storage),
    )
    for _ in range(2):
        ScriptedDriver.instances.clear()
        result, _, _ = run(mission(), registry)
        assert result.status == "success"
    after = (
        len(py_trees.blackboard.Blackboard.clients),
        len(py_trees.blackboard.Blackboard.storage),
    )
    assert after == before


def test_failed_move_is_retried_then_search_goes_on(registry):
    result, driver, agent = run(
        mission({"moves": ["fail", "ok", "timeout", "timeout", "timeout"]}), registry
    )
    assert result.status == "success", result.message
    moves = [c for c in driver.calls if c.startswith("move")]
    # step 1: fail then ok (retried); step 2: three timeouts = 1 try + 2 retries, then it observes anyway
    assert moves[:5] == ["move fail", "move ok", "move timeout", "move timeout", "move timeout"]
    assert result.stats.failed_moves == 4
    assert agent.observations[0].elapsed_s == pytest.approx(0.5 + 2.0)  # both tries cost robot time
    assert any("path blocked" in e for e in result.stats.events)


def test_no_retries_when_move_retries_is_zero(registry):
    result, driver, agent = run(mission({"moves": ["fail"]}, budget={"move_retries": 0}), registry)
    assert result.status == "success"
    assert [c for c in driver.calls if c.startswith("move")][:2] == ["move fail", "move ok"]
    assert result.stats.steps == 4  # move, move, move (sees the cup), find
    # the failed move is observed from where the camera stayed, and the agent re-plans
    assert np.allclose(agent.observations[0].camera_pose.position, START)


@pytest.mark.parametrize(
    ("moves", "text"),
    [
        (["ok", "raise"], "RuntimeError: motor fault"),
        (["ok", "robot_error"], "RobotError: lost connection"),
    ],
)
def test_driver_crash_ends_the_mission_cleanly(registry, tmp_path, moves, text):
    result, driver, agent = run(mission({"moves": moves}), registry)
    assert (
        result.status == "failed"
        and text in result.message
        and "robot move_to() failed" in result.message
    )
    assert driver.closed == 1 and result.stats.steps == 2
    assert driver.calls[-1].startswith("move")  # no call after the fatal one (no retry, no capture)
    files = write_report(result, tmp_path)
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["status"] == "failed" and text in data["message"] and data["found"] == []
    assert len(files) == 3  # the pictures are drawn from what the agent knows so far


def test_crash_after_a_find_keeps_what_was_found(registry):
    # cup found at step 4; a second (never seen) target keeps the search going; step 5's move crashes
    result, driver, _ = run(
        mission({"moves": ["ok"] * 3 + ["raise"]}, targets=("cup", "book")), registry
    )
    assert result.status == "failed" and "motor fault" in result.message
    assert list(result.found) == ["cup"] and "1 of 2 targets" in result.message
    assert report_dict(result)["found"][0]["id"] == "cup"


def test_capture_error_fails_the_mission(registry):
    result, driver, _ = run(mission({"capture": {2: "raise"}}), registry)
    assert (
        result.status == "failed"
        and "robot capture() failed: RobotError: camera disconnected" in result.message
    )
    assert driver.closed == 1


def test_hanging_driver_call_times_out_and_close_releases_it(registry):
    result, driver, _ = run(mission({"capture": {1: "hang"}}), registry)
    assert result.status == "failed" and "did not return within 0.5 s" in result.message
    assert driver.closed == 1 and driver.released.is_set()


def test_time_budget_ends_the_search(registry):
    m = mission({"move_s": 10.0}, budget={"time_s": 35})
    result, driver, _ = run(m, registry, never_find=True)
    assert result.status == "failed" and "time budget of 35 s used up" in result.message
    assert result.stats.steps == 4 and 35 <= result.stats.used_s < 45
    assert driver.closed == 1


def test_step_budget_gives_partial_when_some_are_found(registry):
    result, _, _ = run(mission(targets=("cup", "book"), budget={"steps": 6}), registry)
    assert result.status == "partial" and "step budget of 6 steps" in result.message
    assert result.stats.steps == 6 and list(result.found) == ["cup"]


def test_ctrl_c_closes_the_driver(registry, tmp_path):
    result, driver, _ = run(mission({"moves": ["ok", "interrupt"]}), registry)
    assert (
        result.interrupted
        and result.status == "failed"
        and "interrupted (Ctrl-C)" in result.message
    )
    assert driver.closed == 1
    write_report(result, tmp_path)
    assert json.loads((tmp_path / "report.json").read_text())["status"] == "failed"


def test_region_request_is_answered_with_a_point_cloud(registry):
    result, driver, agent = run(mission(), registry, region_first=True)
    assert result.status == "success"
    first = agent.observations[0]
    assert (
        first.point_cloud is not None
        and first.point_cloud.shape == (3, 3)
        and first.detections == []
    )
    assert "point_cloud [2.0, 1.0, 1.0]" in driver.calls
    assert (
        driver.calls.count("capture") == 3
    )  # region, move, move (sees the cup), find: no frame for the region


def test_agent_creation_failure_is_reported(registry):
    def broken_factory(*args):
        raise ValueError("region_box: the search region does not overlap the octree")

    result = run_mission(mission(), registry=registry, agent_factory=broken_factory, poll_s=0.01)
    assert (
        result.status == "failed" and "does not overlap" in result.message and result.agent is None
    )
    assert ScriptedDriver.instances[0].closed == 1


def test_unknown_plugin_fails_before_connecting(registry, tmp_path):
    m = parse(
        {"robot": {"plugin": "spot"}, "detector": {"plugin": "near"}, "targets": [{"id": "a"}]},
        Mission,
    )
    result = run_mission(m, registry=registry, agent_factory=lambda *a: None)
    assert result.status == "failed" and "no robot driver named 'spot'" in result.message
    assert "scripted" in result.message
    assert [p.name for p in write_report(result, tmp_path)] == ["report.json"]


def test_seed_override_reaches_the_agent(registry):
    _, _, agent = run(mission(seed=3), registry)
    assert agent.created_with[3] == 3
    ScriptedDriver.instances.clear()
    agents = []
    run_mission(
        mission(seed=3), registry=registry, seed=11, poll_s=0.01,
        agent_factory=lambda m, r, pc, pose, cam, seed: agents.append(seed) or FakeAgent(["cup"]),
    )  # fmt: skip
    assert agents == [11]


def test_real_ctrl_c_while_the_robot_moves(registry, sigint_handled):
    """SIGINT arrives in the tree's thread while a move hangs in the worker: the driver is
    closed (which releases the move) and the run ends as interrupted."""
    import _thread
    import threading

    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    try:
        result, driver, _ = run(mission({"moves": ["hang"]}), registry)
    finally:
        timer.cancel()
    assert result.interrupted and "interrupted (Ctrl-C)" in result.message
    assert driver.closed == 1 and driver.released.is_set()


def test_a_frontier_mission_runs_on_the_robot_and_ends_cleanly(registry, tmp_path):
    # search.hierarchical.planner.kind: frontier, built by the real factory: it explores the
    # scripted robot's area until the step budget, and the report is written
    m = mission(
        budget={"steps": 6},
        search={"mode": "hierarchical", "hierarchical": {"planner": {"kind": "frontier"}}},
    )
    result = run_mission(m, registry=registry, poll_s=0.01)
    [driver] = ScriptedDriver.instances
    assert driver.closed == 1
    assert result.status == "failed" and "step budget of 6 steps" in result.message
    assert result.stats.steps == 6, result.message
    assert [c for c in driver.calls if c.startswith("move")] == ["move ok"] * 6
    write_report(result, tmp_path)
    assert json.loads((tmp_path / "report.json").read_text())["status"] == result.status
    # with steps to spare it explores the whole area and ends saying so, the robot released
    ScriptedDriver.instances.clear()
    m = mission(
        budget={"steps": 300, "time_s": 10000},
        search={"mode": "hierarchical", "hierarchical": {"planner": {"kind": "frontier"}}},
    )
    result = run_mission(m, registry=registry, poll_s=0.01)
    assert result.status == "explored", result.message
    assert result.message.startswith("explored: nothing left to search")
    assert 6 < result.stats.steps < 300 and ScriptedDriver.instances[0].closed == 1


def test_a_frontier_mission_in_a_closed_room_ends_explored(registry, tmp_path):
    # the scripted robot in a closed 3 x 3 m room (walls all round, a table), no mug to see:
    # frontier exploration sees all of it and the run ends "explored", not "failed", with the
    # robot released, its plan never called past the end, the report and step log saying so
    from genmos.geometry import look_at
    from genmos.mission import build
    from genmos.mission.steplog import StepLog, read_steps

    room = closed_room()
    plans = []

    def factory(mission, registry, point_cloud, camera_pose, camera, seed):
        # it starts inside the room (the scripted robot's first frame is after its first move)
        start = look_at([0.8, 0.8, 1.0], [2.0, 1.0, 0.5])
        agent = build.make_agent(mission, registry, room, start, camera, seed)
        real_plan = agent.plan
        agent.plan = lambda: plans.append(agent.exhausted) or real_plan()
        return agent

    m = mission(
        budget={"steps": 400, "time_s": 10000},
        targets=("mug",),  # the detector sees only the cup
        robot={"plugin": "scripted", "call_timeout_s": 60},  # the planning is real here
        search={"mode": "hierarchical", "hierarchical": {"planner": {"kind": "frontier"}}},
    )
    log = tmp_path / "steps.jsonl"
    result = run_mission(
        m, registry=registry, agent_factory=factory, poll_s=0.01, observers=[StepLog(log)]
    )
    assert result.status == "explored", result.message
    assert result.message == (
        "explored: nothing left to search (every reachable part of the area was seen); "
        "0 of 1 targets found"
    )
    assert ScriptedDriver.instances[0].closed == 1
    assert result.agent.exhausted and not result.agent.done
    assert plans and not any(plans)  # plan() was never called on an exhausted agent
    assert 3 < result.stats.steps < 400
    write_report(result, tmp_path / "report")
    report = json.loads((tmp_path / "report" / "report.json").read_text())
    assert report["status"] == "explored" and report["message"] == result.message
    steps = read_steps(log)
    assert len(steps) == result.stats.steps
    assert [r["exhausted"] for r in steps] == [False] * (len(steps) - 1) + [True]


def test_an_explore_mission_builds_an_exploring_search_and_runs():
    # area.point_cloud: explore: no map is asked of the robot; the hierarchical POUCT search
    # starts knowing only the bounds and runs its steps
    from genmos.plugins import builtin

    registry = fake_registry(builtin)
    m = mission(
        budget={"steps": 3, "time_s": 10000},
        area={"bounds": {"min": [0, 0, 0], "max": [3, 3, 1.5]}, "point_cloud": "explore"},
        robot={"plugin": "scripted", "call_timeout_s": 60},
        search={"mode": "hierarchical"},
    )
    result = run_mission(m, registry=registry, poll_s=0.01)
    [driver] = ScriptedDriver.instances
    assert "point_cloud" not in driver.calls and driver.closed == 1
    assert result.agent.explore and result.stats.steps == 3, result.message
    assert "step budget of 3 steps" in result.message
