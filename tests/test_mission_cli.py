"""``genmos validate`` and ``genmos run`` end to end on the scripted plugins and a fake agent."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mission_fakes import ScriptedDriver, fake_cli
from rich.console import Console

from genmos import cli
from genmos.mission.progress import render

FIXTURES = Path(__file__).parent / "fixtures" / "missions"
MISSION = """
name: clitest
robot: {plugin: scripted, params: {moves: %s}}
detector: {plugin: near}
targets: [{id: cup, prior: occupancy}]
area: {bounds: {min: [0, 0, 0], max: [3, 3, 1.5]}}
output: %s
"""


@pytest.fixture
def fakes(monkeypatch):
    return fake_cli(monkeypatch)


def write(tmp_path, moves="[]") -> Path:
    path = tmp_path / "m.yaml"
    path.write_text(MISSION % (moves, tmp_path / "out"))
    return path


def test_validate_ok_and_errors(capsys, fakes, tmp_path):
    assert cli.main(["validate", str(write(tmp_path))]) == 0
    assert (
        "OK: mission 'clitest', local search, targets cup, robot scripted"
        in capsys.readouterr().out
    )
    assert cli.main(["validate", str(FIXTURES / "bad_size.yaml")]) == 1
    err = capsys.readouterr().err
    assert "bad_size.yaml:9: targets[1].size: expected 3 positive numbers in metres" in err
    # schema fine, but no 'sim' plugin is installed here
    assert cli.main(["validate", str(FIXTURES / "valid_minimal.yaml")]) == 1
    assert (
        "robot.plugin: no robot driver named 'sim' is installed; installed robot drivers: scripted"
        in capsys.readouterr().err
    )
    assert cli.main(["validate", "--no-plugins", str(FIXTURES / "valid_minimal.yaml")]) == 0
    assert cli.main(["validate", str(tmp_path / "missing.yaml")]) == 1
    assert "cannot read the mission file" in capsys.readouterr().err


def test_run_writes_the_report_and_shows_the_tree(capsys, fakes, tmp_path):
    assert cli.main(["run", str(write(tmp_path)), "--show-tree", "--seed", "5"]) == 0
    out = capsys.readouterr().out
    assert "retry move" in out and "stay: enter local 3D search" in out  # the tree
    assert "success: all 1 targets found" in out
    data = json.loads((tmp_path / "out" / "report.json").read_text())
    assert (
        data["status"] == "success"
        and data["found"][0]["id"] == "cup"
        and "error_m" in data["found"][0]
    )
    checked, used = ScriptedDriver.instances  # one built by the params check, one that ran
    assert not checked.connected and used.connected and used.closed == 1
    assert fakes[0].closed == 1  # the agent is released after the report is written


def test_run_report_option_and_failure_exit_codes(capsys, fakes, tmp_path):
    assert (
        cli.main(
            ["run", str(write(tmp_path, "[ok, raise]")), "--report", str(tmp_path / "r"), "--quiet"]
        )
        == 1
    )
    assert json.loads((tmp_path / "r" / "report.json").read_text())["status"] == "failed"
    assert "motor fault" in capsys.readouterr().out
    assert cli.main(["run", str(write(tmp_path, "[interrupt]")), "--quiet"]) == 130
    assert cli.main(["run", str(FIXTURES / "bad_size.yaml")]) == 2


def test_progress_frame_shows_step_time_found_and_peaks():
    from genmos.agent import BeliefSummary

    snap = {
        "step": 3, "max_steps": 100, "used_s": 12.5, "time_budget_s": 180.0, "wall_s": 4.0,
        "found": ["cup"], "targets": ["cup", "book"], "failed_moves": 1,
        "beliefs": {"book": BeliefSummary("book", (1.0, 2.0, 0.5), 0.0421, False)},
        "activity": "move camera: moving",
    }  # fmt: skip
    console = Console(record=True, width=120)
    console.print(render(snap, "demo"))
    text = console.export_text()
    assert "step 3/100" in text and "search time 12.5/180 s" in text and "found 1/2" in text
    assert "0.0421" in text and "[1.00, 2.00, 0.50]" in text and "failed moves 1" in text
    assert "move camera: moving" in text
