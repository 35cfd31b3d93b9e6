"""A Find judged against the truth the driver knows: a false detection that leads to a Find
is a `false find` in report.json, steps.jsonl and the mission's status, never a success."""

from __future__ import annotations

import json

import numpy as np
import pytest
from mission_fakes import CUP, FakeAgent, FakePlugin, ScriptedDriver

from genmos.judging import FIND_TOLERANCE_M, false_finds, judge_find
from genmos.mission.report import write_report
from genmos.mission.runner import run_mission
from genmos.mission.schema import Mission, parse
from genmos.mission.steplog import StepLog, read_steps
from genmos.plugins import manager

TRUTH = CUP + np.array([0.03, 0.0, 0.04])  # ScriptedDriver.ground_truth()


def mission(at=None) -> Mission:
    data = {
        "name": "false-find",
        "robot": {"plugin": "scripted", "call_timeout_s": 0.5},
        "detector": {"plugin": "near", "params": {} if at is None else {"at": list(at)}},
        "targets": [{"id": "cup"}],
        "area": {"bounds": {"min": [0, 0, 0], "max": [3, 3, 1.5]}},
        "budget": {"time_s": 100, "steps": 20},
    }
    return parse(data, Mission)


@pytest.fixture
def registry():
    ScriptedDriver.instances.clear()
    return manager.discover(entry_points=False, plugins=[FakePlugin()])


def run(m, registry, tmp_path):
    def factory(mission, registry, point_cloud, camera_pose, camera, seed):
        return FakeAgent([t.id for t in mission.targets])

    result = run_mission(
        m,
        registry=registry,
        agent_factory=factory,
        poll_s=0.01,
        observers=[StepLog(tmp_path / "steps.jsonl")],
    )
    write_report(result, tmp_path)
    return (
        result,
        json.loads((tmp_path / "report.json").read_text()),
        read_steps(tmp_path / "steps.jsonl"),
    )


def test_judge_find_at_the_tolerance():
    assert judge_find([0, 0, 0], [FIND_TOLERANCE_M - 1e-9, 0, 0]) == "found"
    assert judge_find([0, 0, 0], [0, 0, FIND_TOLERANCE_M + 1e-6]) == "false find"
    assert false_finds({"a": (0, 0, 0), "b": (1, 0, 0)}, {"a": (0, 0, 0.1), "b": (0, 0, 0)}) == [
        "b"
    ]
    assert false_finds({"a": (0, 0, 0)}, None) == [] and false_finds({"a": (9, 0, 0)}, {}) == []


def test_one_false_detection_that_leads_to_a_find_is_a_false_find(registry, tmp_path):
    wrong = CUP + np.array([0.0, 1.5, 0.0])  # one detection, 1.5 m from the cup
    result, report, steps = run(mission(at=wrong), registry, tmp_path)
    assert result.status == "false find", result.message
    assert report["status"] == "false find" and "false find" in report["message"]
    [found] = report["found"]
    assert found["verdict"] == "false find"
    assert found["error_m"] == pytest.approx(np.linalg.norm(wrong - TRUTH), abs=1e-3)
    [target] = report["targets"]
    assert target["verdict"] == "false find" and target["found"]
    judged = [s for s in steps if s["verdicts"]]
    assert len(judged) == 1 and judged[0]["action"]["kind"] == "find"
    assert judged[0]["verdicts"]["cup"]["verdict"] == "false find"
    assert all(s["verdicts"] == {} for s in steps if s is not judged[0])


def test_a_true_find_is_judged_found(registry, tmp_path):
    result, report, steps = run(mission(), registry, tmp_path)
    assert result.status == "success" and report["status"] == "success"
    assert report["found"][0]["verdict"] == "found" and report["targets"][0]["verdict"] == "found"
    [judged] = [s for s in steps if s["verdicts"]]
    assert judged["verdicts"]["cup"] == {
        "position": pytest.approx(CUP.tolist()),
        "error_m": pytest.approx(0.05),
        "verdict": "found",
    }
