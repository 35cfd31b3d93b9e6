"""The shipped missions end to end on the simulated robot: lobby (hierarchical, the CI scenario),
tables and kitchen (local 3D search)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from genmos import cli
from genmos.mission.build import check_mission, resolve_paths
from genmos.mission.runner import run_mission
from genmos.mission.schema import load_mission
from genmos.plugins.manager import default_registry

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
MAX_ERROR_M = 0.2


def load(name: str, **budget):
    mission = resolve_paths(load_mission(MISSIONS / f"{name}.yaml"), MISSIONS)
    if budget:
        mission = mission.model_copy(update={"budget": mission.budget.model_copy(update=budget)})
    return mission


def found_within(result, max_error: float = MAX_ERROR_M) -> dict[str, float]:
    """Found targets and their position error (m) against the simulator's ground truth."""
    errors = {}
    for oid, obj in result.found.items():
        errors[oid] = float(np.linalg.norm(np.asarray(obj.position) - result.ground_truth[oid]))
    return {oid: e for oid, e in errors.items() if e <= max_error}


@pytest.mark.parametrize("name", ["lobby", "tables", "kitchen"])
def test_missions_validate_with_their_plugins(name, capsys):
    assert cli.main(["validate", str(MISSIONS / f"{name}.yaml")]) == 0
    assert "OK" in capsys.readouterr().out
    assert check_mission(load(name), default_registry()) == []


@pytest.mark.slow
@pytest.mark.parametrize("name", ["tables", "kitchen"])
def test_local_missions_find_a_target(name):
    # a shorter budget than the mission file's: one target is enough here
    result = run_mission(load(name, steps=40, time_s=150.0))
    assert result.ground_truth is not None and set(result.ground_truth) >= {
        t.id for t in result.mission.targets
    }
    good = found_within(result)
    assert good, f"{name}: {result.status}: {result.message}; found {result.found}"
    assert result.stats.used_s <= 150.0 + 30.0  # the last step may overrun the budget a little


@pytest.mark.slow
def test_lobby_mission_finds_the_cat_within_budget(tmp_path):
    pytest.importorskip(
        "genmos.global2d.hierarchy", reason="the hierarchical search has not landed"
    )
    from genmos.mission.pictures import BeliefHistory
    from genmos.mission.recording import Recording, read_recording
    from genmos.mission.report import write_report
    from genmos.mission.steplog import StepLog, read_steps

    mission = load("lobby")
    assert mission.budget.time_s == 300.0
    t0 = time.monotonic()
    observers = [StepLog(tmp_path / "steps.jsonl"), Recording(tmp_path / "search.rrd")]
    result = run_mission(mission, observers=[*observers, BeliefHistory()])
    wall = time.monotonic() - t0
    # what ./dev run leaves to look at: both levels in the step log, the hierarchical entities
    # in the recording, every picture
    steps = read_steps(tmp_path / "steps.jsonl")
    assert len(steps) == result.stats.steps
    assert {r["level"] for r in steps} == {"global", "local"}
    assert any(r["action"]["kind"] == "region" for r in steps)
    got = read_recording(tmp_path / "search.rrd")
    assert max(got["/world/camera"]) == result.stats.steps
    for entity in ("/world/belief2d/cat", "/world/local_boxes", "/world/map/region"):
        assert got.get(entity), entity
    names = {p.name for p in write_report(result, tmp_path)}
    assert names >= {"report.json", "belief_map.png", "belief_slices.png", "search.gif",
                     "third_person.png"}  # fmt: skip
    assert "cat" in result.found, f"{result.status}: {result.message}"
    error = np.linalg.norm(np.asarray(result.found["cat"].position) - result.ground_truth["cat"])
    assert error <= MAX_ERROR_M, f"cat found {error:.2f} m from where it is"
    assert result.stats.found_at["cat"] <= 300.0
    assert wall < 300.0, f"the lobby mission took {wall:.0f} s of wall time"
