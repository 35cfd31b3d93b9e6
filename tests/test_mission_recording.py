"""The rerun recording (search.rrd), read back through rerun's own chunk reader, and genmos show."""

from __future__ import annotations

import json

import numpy as np
import pytest
from mission_fakes import fake_cli, fake_mission, fake_registry, run_fake_agent

pytest.importorskip("rerun")

from genmos import cli  # noqa: E402
from genmos.mission.recording import Recording, prob_colors, read_recording  # noqa: E402
from genmos.mission.report import report_dict  # noqa: E402
from genmos.mission.runner import run_mission  # noqa: E402
from genmos.mission.schema import Mission  # noqa: E402
from genmos.mission.show import how_to_look, show  # noqa: E402
from genmos.mission.steplog import StepLog, read_steps  # noqa: E402
from genmos.plugins import builtin  # noqa: E402


def mission(**extra) -> Mission:
    return fake_mission("rec", **extra)


@pytest.fixture
def registry():
    return fake_registry(builtin)


run = run_fake_agent


def test_recording_has_every_entity_at_every_step(registry, tmp_path):
    rec = Recording(tmp_path / "search.rrd")
    result = run(mission(), registry, [StepLog(tmp_path / "steps.jsonl"), rec])
    assert result.status == "success"
    n = report_dict(result)["steps"]
    assert n == len(read_steps(tmp_path / "steps.jsonl")) == 4
    got = read_recording(tmp_path / "search.rrd")
    steps = set(range(1, n + 1))
    for entity in (
        "/world/camera", "/world/camera/image", "/world/path", "/world/detections",
        "/stats/planning_s", "/stats/peak/cup",
    ):  # fmt: skip
        assert got[entity] == steps, entity
    # the start (step 0) and every step
    assert got["/world/belief/cup"] == {0} | steps
    assert got["/world/view_graph"] == {0} | steps
    assert got["/world/map"] == set()  # static: the map of the start
    assert got["/world/found"] == {4} and got["/world/truth"] == {4}


def test_beliefs_every_k_steps_keep_the_last(registry, tmp_path):
    rec = Recording(tmp_path / "search.rrd", belief_every=3)
    result = run(mission(), registry, [rec])
    assert result.stats.steps == 4
    got = read_recording(tmp_path / "search.rrd")
    assert got["/world/belief/cup"] == {0, 3, 4}  # start, every 3rd, the last state
    assert got["/world/camera"] == {1, 2, 3, 4}


def test_region_steps_log_the_region_cloud(registry, tmp_path):
    rec = Recording(tmp_path / "search.rrd")
    result = run(mission(), registry, [rec], region_first=True)
    got = read_recording(tmp_path / "search.rrd")
    assert got["/world/map/region"] == {1}
    assert max(got["/world/camera"]) == result.stats.steps


def test_the_recording_reads_the_real_local_agent(registry, tmp_path):
    """A real LocalSearchAgent: its occupied voxels and octree belief are recorded."""
    m = mission(
        search={
            "octree_size": 16, "resolution": 0.2, "origin": [0.0, 0.0, 0.0],
            "planner": {"kind": "greedy"},
            "view_graph": {"num_candidates": 60, "height_range": [0.5, 1.2]},
        },
        budget={"time_s": 100, "steps": 3},
    )  # fmt: skip
    rec = Recording(tmp_path / "search.rrd")
    result = run_mission(m, registry=registry, poll_s=0.01, observers=[rec])
    assert result.stats.steps == 3, result.message
    got = read_recording(tmp_path / "search.rrd")
    assert got["/world/occupied"] == {0}
    assert got["/world/belief/cup"] == {0, 1, 2, 3}
    assert got["/world/view_graph"] >= {1, 2, 3}
    assert "/world/belief2d/cup" not in got  # that is the hierarchical search's


def test_prob_colors_are_ordered_by_probability():
    c = prob_colors(np.array([1e-6, 1e-3, 0.01, 0.1, 1.0]))
    assert c.shape == (5, 4) and c.dtype == np.uint8
    brightness = c[:, :3].astype(int).sum(axis=1)
    assert np.all(np.diff(brightness[1:]) > 0)  # darker to brighter
    assert (c[0] == c[1]).all()  # at and below 1e-3 of the peak: the darkest


def test_cli_records_by_default_and_no_record_turns_it_off(capsys, monkeypatch, tmp_path):
    fake_cli(monkeypatch)
    text = (
        "name: clirec\nrobot: {plugin: scripted}\ndetector: {plugin: near}\n"
        "targets: [{id: cup}]\narea: {bounds: {min: [0, 0, 0], max: [3, 3, 1.5]}}\n"
    )
    path = tmp_path / "m.yaml"
    path.write_text(text)
    assert cli.main(["run", str(path), "--report", str(tmp_path / "a"), "--quiet"]) == 0
    assert max(read_recording(tmp_path / "a" / "search.rrd")["/world/camera"]) == 4
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "search.rrd").write_bytes(b"an earlier run's")
    assert cli.main(["run", str(path), "--report", str(tmp_path / "b"), "--no-record"]) == 0
    assert not (tmp_path / "b" / "search.rrd").exists()  # not left to mislead
    path.write_text(text + "record: false\n")
    assert cli.main(["run", str(path), "--report", str(tmp_path / "c"), "--quiet"]) == 0
    assert not (tmp_path / "c" / "search.rrd").exists()
    assert json.loads((tmp_path / "c" / "report.json").read_text())["status"] == "success"
    (tmp_path / "file").write_text("")
    # a folder that cannot be written: the run goes on without the step log and the recording
    # (the report goes to stdout, genmos.mission.cli._write_report)
    assert cli.main(["run", str(path), "--report", str(tmp_path / "file" / "r"), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "steps.jsonl: not written" in err and "cannot write the report to" in err
    path.write_text(text + "record: 'yes'\n")
    assert cli.main(["run", str(path), "--quiet"]) == 2
    assert "record" in capsys.readouterr().err


def test_show_without_a_display_says_how(capsys, monkeypatch, tmp_path):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert show(tmp_path) == 1
    assert "no search.rrd here" in capsys.readouterr().err
    (tmp_path / "search.rrd").write_bytes(b"")
    assert show(tmp_path) == 0
    out = capsys.readouterr().out
    assert "no display here" in out and "genmos show --web" in out
    assert how_to_look(tmp_path / "search.rrd") in out
    assert cli.main(["show", str(tmp_path)]) == 0


def test_viewer_without_a_display_records_to_the_file(capsys, monkeypatch, tmp_path):
    fake_cli(monkeypatch)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    path = tmp_path / "m.yaml"
    path.write_text(
        "name: live\nrobot: {plugin: scripted}\ndetector: {plugin: near}\n"
        "targets: [{id: cup}]\narea: {bounds: {min: [0, 0, 0], max: [3, 3, 1.5]}}\n"
    )
    out = tmp_path / "r"
    assert cli.main(["run", str(path), "--report", str(out), "--viewer", "--quiet"]) == 0
    assert "--viewer: no display here; recording to search.rrd only" in capsys.readouterr().err
    assert max(read_recording(out / "search.rrd")["/world/camera"]) == 4
