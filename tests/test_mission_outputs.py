"""How and where a run's report is written: report.json first and atomic, the stop flag,
sanitised names and resolved report folders."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from mission_fakes import FakeAgent, FakePlugin, ScriptedDriver
from test_mission_runner import mission

from genmos import cli
from genmos.fileio import atomic_write_text
from genmos.mission import build, report
from genmos.mission.paths import report_dir, safe_name
from genmos.mission.runner import run_mission
from genmos.mission.stopping import StopRequest
from genmos.plugins import builtin, manager


@pytest.fixture
def registry():
    ScriptedDriver.instances.clear()
    return manager.discover(entry_points=False, plugins=[FakePlugin(), builtin])


def found_result(registry):
    return run_mission(
        mission(), registry=registry, poll_s=0.01,
        agent_factory=lambda m, *a: FakeAgent([t.id for t in m.targets]),
    )  # fmt: skip


def test_atomic_write_keeps_the_old_file_when_the_write_fails(tmp_path, monkeypatch):
    path = tmp_path / "report.json"
    atomic_write_text(path, "old\n")

    def broken_replace(src, dst):
        raise KeyboardInterrupt  # e.g. a signal between the write and the rename

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_text(path, "new\n")
    assert path.read_text() == "old\n" and os.listdir(tmp_path) == ["report.json"]
    monkeypatch.undo()
    atomic_write_text(path, "new\n")
    assert path.read_text() == "new\n" and os.listdir(tmp_path) == ["report.json"]


def test_report_json_is_written_before_the_pictures(registry, tmp_path, monkeypatch):
    result = found_result(registry)
    seen = []

    def picture(result, path):
        seen.append(json.loads((path.parent / "report.json").read_text())["status"])
        raise KeyboardInterrupt  # Ctrl-C while drawing (no handler installed)

    monkeypatch.setattr(report, "plot_belief_map", picture)
    with pytest.raises(KeyboardInterrupt):
        report.write_report(result, tmp_path)
    assert seen == ["success"]
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["status"] == "success" and data["notes"] == [
        "belief_map.png not drawn: interrupted",
        "belief_slices.png not drawn: the run was stopped",
    ]


def test_draw_false_skips_the_pictures_not_the_report(registry, tmp_path):
    files = report.write_report(found_result(registry), tmp_path, draw=lambda: False)
    assert [p.name for p in files] == ["report.json"]
    assert len(json.loads(files[0].read_text())["notes"]) == 2


def test_a_stop_request_ends_the_run_and_closes_the_robot(registry):
    stop = StopRequest()
    calls = []

    def factory(m, *a):
        stop.request("SIGTERM")  # arrives while the agent is being made
        calls.append(1)
        return FakeAgent([t.id for t in m.targets], never_find=True)

    result = run_mission(
        mission(), registry=registry, agent_factory=factory, stop=stop, poll_s=0.01
    )
    assert result.interrupted and result.status == "failed"
    assert result.message.startswith("interrupted by SIGTERM with 0 of 1 targets found")
    assert ScriptedDriver.instances[-1].closed == 1 and stop.exit_code() == 143
    # a request before the start creates no plugin at all
    ScriptedDriver.instances.clear()
    result = run_mission(mission(), registry=registry, agent_factory=factory, stop=stop)
    assert result.interrupted and "before the start" in result.message
    assert ScriptedDriver.instances == [] and len(calls) == 1


def test_stop_request_handlers_are_restored():
    import signal

    before = signal.getsignal(signal.SIGTERM)
    with StopRequest(quiet=True) as stop:
        assert signal.getsignal(signal.SIGTERM) == stop._handle
        os.kill(os.getpid(), signal.SIGTERM)
    assert stop.received == ["SIGTERM"] and signal.getsignal(signal.SIGTERM) == before


@pytest.mark.parametrize(
    "name, folder",
    [
        ("../../x", "_.._x"),
        ("/etc/passwd", "_etc_passwd"),
        ("..", "mission"),
        ("", "mission"),
        ("kitchen run 3", "kitchen run 3"),
        ("a\x00b\nc", "a_b_c"),
        ("C:\\temp\\x", "C__temp_x"),
    ],
)
def test_safe_name_stays_one_folder(name, folder, tmp_path):
    assert safe_name(name) == folder
    out = report_dir(name, cwd=tmp_path)
    assert out.parent == (tmp_path / "reports").resolve()


def test_report_dir_is_absolute_and_prefers_report_then_output(tmp_path):
    assert report_dir("m", "o", "r", cwd=tmp_path) == (tmp_path / "r").resolve()
    assert report_dir("m", "sub/../o", None, cwd=tmp_path) == (tmp_path / "o").resolve()
    assert report_dir("m", cwd=tmp_path).is_absolute()


def test_run_with_a_hostile_name_writes_inside_reports(tmp_path, monkeypatch, capsys, registry):
    monkeypatch.setattr(manager, "default_registry", lambda: registry)
    monkeypatch.setattr(build, "make_agent", lambda m, *a: FakeAgent([t.id for t in m.targets]))
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    path = work / "m.yaml"
    path.write_text(
        "name: ../../escaped\nrobot: {plugin: scripted}\ndetector: {plugin: near}\n"
        "targets: [{id: cup}]\narea: {bounds: {min: [0, 0, 0], max: [3, 3, 1.5]}}\n"
    )
    assert cli.main(["run", str(path), "--quiet"]) == 0
    out = capsys.readouterr().out
    expected = (work / "reports" / "_.._escaped").resolve()
    assert (expected / "report.json").is_file()
    assert f"report: {expected} (report.json" in out
    assert not (tmp_path / "escaped").exists() and not Path(tmp_path.parent / "escaped").exists()


def test_unwritable_report_folder_prints_the_report(tmp_path, monkeypatch, capsys, registry):
    monkeypatch.setattr(manager, "default_registry", lambda: registry)
    monkeypatch.setattr(build, "make_agent", lambda m, *a: FakeAgent([t.id for t in m.targets]))
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    path = tmp_path / "m.yaml"
    path.write_text(
        f"robot: {{plugin: scripted}}\ndetector: {{plugin: near}}\noutput: {blocker / 'out'}\n"
        "targets: [{id: cup}]\narea: {bounds: {min: [0, 0, 0], max: [3, 3, 1.5]}}\n"
    )
    assert cli.main(["run", str(path), "--quiet"]) == 1
    captured = capsys.readouterr()
    assert "cannot write the report to" in captured.err
    assert '"status": "success"' in captured.out
    assert ScriptedDriver.instances[-1].closed == 1


def test_a_hanging_close_does_not_keep_the_report(registry, tmp_path):
    class Hangs(ScriptedDriver):
        def close(self):
            super().close()
            import time

            time.sleep(5.0)  # a driver whose release never comes back (in time)

    class Plugin:
        from genmos.plugins import hookimpl

        @hookimpl
        def genmos_robot_drivers(self):
            return {"hangs": Hangs}

    reg = manager.discover(entry_points=False, plugins=[FakePlugin(), Plugin()])
    m = mission()
    m = m.model_copy(update={"robot": m.robot.model_copy(update={"plugin": "hangs"})})
    import time

    t0 = time.monotonic()
    result = run_mission(
        m, registry=reg, poll_s=0.01, agent_factory=lambda m, *a: FakeAgent(["cup"])
    )
    assert time.monotonic() - t0 < 4.0  # call_timeout_s is 0.5 s in these missions
    assert result.status == "success"
    assert "driver close() did not return within 0.5 s" in result.message
    report.write_report(result, tmp_path, draw=lambda: False)
    assert json.loads((tmp_path / "report.json").read_text())["status"] == "success"


def test_ctrl_c_while_loading_is_a_clean_exit(tmp_path, monkeypatch, capsys):
    from genmos.mission import cli as mission_cli

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(mission_cli, "_load", interrupted)
    assert cli.main(["run", str(tmp_path / "m.yaml")]) == 130
    assert "interrupted (Ctrl-C) before the run started" in capsys.readouterr().err
    assert cli.main(["validate", str(tmp_path / "m.yaml")]) == 130


def test_run_prints_the_plausibility_warnings(tmp_path, monkeypatch, capsys, registry):
    monkeypatch.setattr(manager, "default_registry", lambda: registry)
    monkeypatch.setattr(build, "make_agent", lambda m, *a: FakeAgent([t.id for t in m.targets]))
    path = tmp_path / "m.yaml"
    path.write_text(
        f"robot: {{plugin: scripted}}\ndetector: {{plugin: near}}\noutput: {tmp_path / 'out'}\n"
        "targets: [{id: cup}]\narea: {bounds: {min: [0, 0, 0], max: [3, 3, 1.5]}}\n"
        "search: {camera: {fov_deg: 1.05}}\n"
    )
    assert cli.main(["run", str(path), "--quiet"]) == 0
    assert "m.yaml: warning: search.camera.fov_deg: 1.05 deg" in capsys.readouterr().err
