"""Signals at every phase of a ``genmos run`` child process: the report is always written
(report.json first, parseable, saying how the run ended) and the robot's close() always called.

Each case starts ``tests/mission_signal_child.py`` (``genmos run`` on a robot that takes real
time), waits for a phase mark, sends the signal(s) and checks the report folder.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).parent
MISSION = """
name: signals
robot: {plugin: slow, params: %s}
detector: {plugin: near}
targets: [{id: cup}]
area: {bounds: {min: [0, 0, 0], max: [3, 3, 1.5]}}
output: %s
"""


def start(tmp_path: Path, params: str) -> tuple[subprocess.Popen, Path, Path]:
    marks, out = tmp_path / "marks", tmp_path / "out"
    marks.mkdir()
    path = tmp_path / "m.yaml"
    path.write_text(MISSION % (params, out))
    env = {**os.environ, "PYTHONPATH": str(HERE) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen(
        [sys.executable, str(HERE / "mission_signal_child.py"), str(path), str(marks)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    return proc, marks, out


def wait_for(proc: subprocess.Popen, path: Path, timeout: float = 90.0) -> None:
    end = time.monotonic() + timeout
    while not path.exists():
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the run ended before {path.name}: {proc.returncode}\n{out}\n{err}")
        if time.monotonic() > end:
            proc.kill()
            pytest.fail(f"no {path.name} mark within {timeout} s")
        time.sleep(0.05)


def finish(proc: subprocess.Popen, timeout: float = 60.0) -> tuple[int, str, str]:
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"the run did not end within {timeout} s after the signal\n{out}\n{err}")
    return proc.returncode, out, err


CASES = {
    # phase, robot params, signals, exit code, status, words in the message
    "sigint-moving": ("move", "{hang: move}", ["SIGINT"], 130, "failed", "interrupted by SIGINT"),
    "sigterm-moving": ("move", "{hang: move}", ["SIGTERM"], 143, "failed", "by SIGTERM"),
    "sighup-moving": ("move", "{hang: move}", ["SIGHUP"], 129, "failed", "by SIGHUP"),
    "double-sigint": ("move", "{hang: move}", ["SIGINT", "SIGINT"], 130, "failed", "SIGINT"),
    "sigterm-connecting": ("connect", "{hang: connect}", ["SIGTERM"], 143, "failed", "SIGTERM"),
    "sigint-pictures": ("pictures", "{}", ["SIGINT"], 130, "success", "all 1 targets found"),
    "double-sigint-pictures": (
        "pictures", "{}", ["SIGINT", "SIGINT"], 130, "success", "all 1 targets found",
    ),
    "sigterm-pictures": ("pictures", "{}", ["SIGTERM"], 143, "success", "all 1 targets found"),
}  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_signal_keeps_the_report_and_releases_the_robot(tmp_path, case):
    phase, params, signals, code, status, words = CASES[case]
    proc, marks, out = start(tmp_path, params)
    wait_for(proc, marks / phase)
    if phase == "pictures":  # report first: it is complete before any picture is drawn
        assert json.loads((out / "report.json").read_text())["status"] == "success"
    for name in signals:
        proc.send_signal(getattr(signal, name))
        time.sleep(0.1)
    rc, stdout, stderr = finish(proc)
    assert rc == code, (stdout, stderr)
    assert "Traceback" not in stderr
    report = json.loads((out / "report.json").read_text())
    assert report["status"] == status and words in report["message"], report
    assert (marks / "closed").read_text() == "x"  # close() called, once
    assert f"genmos: {signals[0]}: stopping" in stderr
    assert not list(out.glob(".*.tmp"))  # no temporary file left behind
    if phase == "pictures":
        assert report["notes"] == [
            "belief_slices.png not drawn: the run was stopped",
            "search.gif not drawn: the run was stopped",
        ]
        assert not (out / "belief_slices.png").exists()
    assert f"report: {out}" in stdout
