"""The step log (steps.jsonl) and the report's additions, on the scripted driver and fake agent,
and on a real agent behind a genmos server (remote mode)."""

from __future__ import annotations

import hashlib
import io
import json

import numpy as np
import pytest
from mission_fakes import CUP, VIEWS, fake_cli, fake_mission, fake_registry, run_fake_agent

from genmos import cli
from genmos.mission import build
from genmos.mission.progress import LineProgress, progress_line
from genmos.mission.report import report_dict, write_report
from genmos.mission.runner import run_mission
from genmos.mission.schema import Mission
from genmos.mission.steplog import STEP_FIELDS, StepLog, read_steps


def mission(robot_params=None, budget=None, **extra) -> Mission:
    return fake_mission("steplog", robot_params, budget, **extra)


@pytest.fixture
def registry():
    return fake_registry()


run = run_fake_agent


def is_vec(v, n=3) -> bool:
    return isinstance(v, list) and len(v) == n and all(isinstance(x, float | int) for x in v)


def check_record(rec: dict) -> None:
    """Every field of a step line is there with its type."""
    assert set(rec) == set(STEP_FIELDS), sorted(set(rec) ^ set(STEP_FIELDS))
    assert isinstance(rec["step"], int) and rec["step"] >= 1
    assert rec["level"] in ("global", "local")
    assert isinstance(rec["time_s"], float | int) and rec["time_s"] >= 0
    assert isinstance(rec["complete"], bool)
    a = rec["action"]
    assert a["kind"] in ("move", "find", "region") and isinstance(a["id"], str) and a["id"]
    if a["kind"] == "move":
        assert is_vec(a["viewpoint"]["position"]) and is_vec(a["viewpoint"]["quaternion"], 4)
    if a["kind"] == "region":
        assert is_vec(a["box"]["center"]) and is_vec(a["box"]["size"])
    for m in rec["moves"]:
        assert m["status"] in ("success", "failed", "timeout") or isinstance(m["status"], str)
        assert isinstance(m["reason"], str) and isinstance(m["elapsed_s"], float | int)
    if rec["complete"]:
        assert is_vec(rec["camera"]["position"]) and is_vec(rec["camera"]["quaternion"], 4)
    for d in rec["detections"]:
        assert isinstance(d["object"], str) and isinstance(d["score"], float | int)
        assert d["box"] is None or (is_vec(d["box"]["center"]) and is_vec(d["box"]["size"]))
    for oid, b in rec["beliefs"].items():
        assert isinstance(oid, str) and is_vec(b["peak_position"])
        assert 0 <= b["peak_prob"] <= 1 and isinstance(b["found"], bool)
    assert isinstance(rec["found"], list)
    assert isinstance(rec["planning_s"], float) and rec["planning_s"] >= 0
    assert isinstance(rec["update_s"], float) and rec["update_s"] >= 0


def test_one_line_a_step_with_every_field(registry, tmp_path):
    log = StepLog(tmp_path / "steps.jsonl")
    result = run(mission({"moves": ["fail", "ok"]}), registry, [log])
    assert result.status == "success", result.message
    steps = read_steps(tmp_path / "steps.jsonl")
    assert len(steps) == result.stats.steps == report_dict(result)["steps"] == 4
    for rec in steps:
        check_record(rec)
    assert [r["step"] for r in steps] == [1, 2, 3, 4]
    assert [r["action"]["kind"] for r in steps] == ["move", "move", "move", "find"]
    assert all(r["complete"] and r["level"] == "local" for r in steps)
    # step 1: one failed move (retried), then a good one
    assert [m["status"] for m in steps[0]["moves"]] == ["failed", "success"]
    assert steps[0]["moves"][0]["reason"] == "path blocked"
    assert steps[0]["moves"][0]["elapsed_s"] == 0.5
    # step 3 sees the cup from the last view, step 4 finds it
    assert np.allclose(steps[2]["camera"]["position"], VIEWS[-1])
    [det] = steps[2]["detections"]
    assert det["object"] == "cup" and np.allclose(det["box"]["center"], CUP)
    assert steps[2]["found"] == [] and steps[3]["found"] == ["cup"]
    assert steps[3]["beliefs"]["cup"]["found"] is True
    assert steps[3]["moves"] == []
    # the search clock grows, and the report's time is the last step's
    times = [r["time_s"] for r in steps]
    assert times == sorted(times) and times[-1] == pytest.approx(result.stats.used_s, abs=1e-3)

    data = report_dict(result)
    assert data["failed_moves"] == [
        {"step": 1, "action_id": "1-move", "status": "failed", "reason": "path blocked",
         "elapsed_s": 0.5}
    ]  # fmt: skip
    [target] = data["targets"]
    assert (
        target["id"] == "cup"
        and target["found"]
        and target["truth"] == pytest.approx([2.03, 1.0, 0.54])
    )
    assert target["belief_peak"]["prob"] == 0.5
    assert data["versions"]["robot"]["plugin"] == "scripted"
    assert isinstance(data["versions"]["genmos"], str)


def test_region_steps_are_logged(registry, tmp_path):
    log = StepLog(tmp_path / "steps.jsonl")
    result = run(mission(), registry, [log], region_first=True)
    steps = read_steps(tmp_path / "steps.jsonl")
    assert len(steps) == result.stats.steps
    check_record(steps[0])
    assert steps[0]["action"]["kind"] == "region"
    assert steps[0]["action"]["box"]["size"] == [3.2, 3.2, 2.0]
    assert steps[0]["camera"] is not None and steps[0]["detections"] == []


def test_lines_are_flushed_as_steps_end_and_a_cut_step_is_kept(registry, tmp_path):
    path = tmp_path / "steps.jsonl"
    seen_on_disk = []

    class Peek:
        def start(self, *a):
            pass

        def step(self, data):  # after the StepLog wrote this step: it is on disk already
            seen_on_disk.append(len(path.read_text().splitlines()))

        def close(self):
            pass

    # the third move raises KeyboardInterrupt: Ctrl-C while the robot moves
    result = run(mission({"moves": ["ok", "ok", "interrupt"]}), registry, [StepLog(path), Peek()])
    assert result.interrupted
    assert seen_on_disk == [1, 2, 3]
    steps = read_steps(path)
    assert [r["complete"] for r in steps] == [True, True, False]
    check_record(steps[-1])
    assert steps[-1]["camera"] is None  # it never got to see anything


def test_a_failing_observer_is_dropped_and_the_search_goes_on(registry, tmp_path):
    class Broken:
        def start(self, *a):
            pass

        def step(self, data):
            raise OSError("disk full")

        def close(self):
            pass

    log = StepLog(tmp_path / "steps.jsonl")
    result = run(mission(), registry, [Broken(), log])
    assert result.status == "success"
    assert len(read_steps(tmp_path / "steps.jsonl")) == result.stats.steps
    assert any("Broken.step() failed (OSError: disk full)" in e for e in result.stats.events)


def test_cli_writes_steps_mission_digest_and_progress_lines(capsys, monkeypatch, tmp_path):
    fake_cli(monkeypatch)
    path = tmp_path / "m.yaml"
    path.write_text(
        "name: clisteps\nrobot: {plugin: scripted}\ndetector: {plugin: near}\n"
        "targets: [{id: cup}]\narea: {bounds: {min: [0, 0, 0], max: [3, 3, 1.5]}}\n"
    )
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--report", str(out)]) == 0
    text = capsys.readouterr().out
    assert "[clisteps] step 4/100" in text and "found 1/1 (cup)" in text  # not a terminal
    data = json.loads((out / "report.json").read_text())
    assert data["mission"]["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert data["mission"]["file"] == str(path)
    assert len(read_steps(out / "steps.jsonl")) == data["steps"] == 4


def test_progress_lines_every_k_steps_and_when_found():
    base = {
        "max_steps": 50, "used_s": 0.0, "time_budget_s": 100.0, "wall_s": 0.0, "found": [],
        "targets": ["cup", "book"], "failed_moves": 0, "planning_s": 0.0, "beliefs": {},
        "activity": "",
    }  # fmt: skip
    stream = io.StringIO()
    p = LineProgress(stream, every=3)
    p.start(type("M", (), {"name": "demo"})(), None)
    for step in range(1, 8):
        for _ in range(3):  # several ticks a step
            found = ["cup"] if step >= 5 else []
            p.update({**base, "step": step, "used_s": step * 2.0, "planning_s": step * 0.5,
                      "found": found})  # fmt: skip
    p.stop()
    lines = stream.getvalue().splitlines()
    assert [ln.split()[2] for ln in lines] == ["3/50", "5/50", "6/50", "7/50"]
    assert lines[0] == (
        "[demo] step 3/50  search 6.0/100 s  found 0/2  planning 1.50 s  wall 0.0 s"
    )
    assert "found 1/2 (cup)" in lines[1]
    assert progress_line({**base, "step": 1, "failed_moves": 2}).endswith("failed moves 2")


# -- remote mode: the same log from a mission whose agent runs on a genmos server -------------


@pytest.fixture(scope="module")
def genmos_server():
    from genmos.server.service import GenMOSServer

    with GenMOSServer(port=0, agent="genmos", max_workers=4) as s:
        yield s


def test_remote_mode_writes_the_same_log(genmos_server, registry, tmp_path):
    from genmos.client import RemoteSearchAgent

    m = mission(
        budget={"steps": 4},
        server=genmos_server.address,
        search={
            "octree_size": 16,
            "resolution": 0.2,
            "origin": [0.0, 0.0, 0.0],
            "planner": {"kind": "greedy"},
            "view_graph": {"num_candidates": 60, "height_range": [0.5, 1.2]},
        },
    )
    agents = []

    def factory(*args):
        agents.append(build.make_agent(*args))
        return agents[-1]

    log = StepLog(tmp_path / "steps.jsonl")
    observers = [log]
    try:
        from genmos.mission.recording import Recording, read_recording

        observers.append(Recording(tmp_path / "search.rrd"))
    except ImportError:  # rerun-sdk missing: the step log alone
        read_recording = None
    result = run_mission(
        m, registry=registry, agent_factory=factory, poll_s=0.01, observers=observers
    )
    try:
        assert isinstance(agents[0], RemoteSearchAgent)
        assert result.stats.steps == 4, result.message
        steps = read_steps(tmp_path / "steps.jsonl")
        assert len(steps) == 4
        for rec in steps:
            check_record(rec)
            assert rec["level"] == "local" and rec["complete"]
            assert set(rec["beliefs"]) == {"cup"}
        moves = [r for r in steps if r["action"]["kind"] == "move"]
        assert moves and all(r["moves"] for r in moves)
        assert write_report(result, tmp_path)[0].name == "report.json"
        if read_recording is not None:  # the recording reads the remote belief over gRPC
            got = read_recording(tmp_path / "search.rrd")
            assert got["/world/belief/cup"] == {0, 1, 2, 3, 4}
            assert got["/world/camera"] >= {1, 2, 3, 4}
    finally:
        agents[0].close()


def test_level_of_a_step_from_the_agent_or_the_action_id():
    from genmos.agent import FindAction, MoveAction, RegionRequest
    from genmos.geometry import Box3D, Pose
    from genmos.mission.steplog import action_level

    move = MoveAction("g3-move-1", Pose([0, 0, 1]))
    local_move = MoveAction("4-move-2", Pose([0, 0, 1]))
    region = RegionRequest("g2-stay", Box3D((1, 1, 1), (2, 2, 2)))

    class Told:
        last_stats = {"level": "local"}

    class Remote:  # a RemoteSearchAgent says nothing of its levels
        pass

    assert action_level(Told(), move, "hierarchical") == "local"  # the agent's word first
    assert action_level(Remote(), move, "hierarchical") == "global"
    assert action_level(Remote(), region, "hierarchical") == "global"
    assert action_level(Remote(), local_move, "hierarchical") == "local"
    assert action_level(Remote(), FindAction("5-find"), "hierarchical") == "local"
    assert action_level(Remote(), move, "local") == "local"
