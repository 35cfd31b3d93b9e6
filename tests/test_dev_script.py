"""`./dev`: bare prints its usage (exit 2, like an unknown command), `help` prints it (exit 0),
and `./dev genmos ARGS` runs the venv's genmos with ARGS."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = ("run", "test", "lint", "bench", "genmos", "setup", "help")


def dev(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(ROOT / "dev"), *args],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, **(env or {})},
    )


def test_bare_dev_prints_its_usage_and_runs_nothing():
    out = dev()
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.startswith("usage: ./dev COMMAND")
    for name in COMMANDS:
        assert f"\n  {name}" in out.stderr, name
    assert "source .venv/bin/activate" in out.stderr


@pytest.mark.parametrize("flag", ["help", "-h", "--help"])
def test_help_prints_the_usage_on_stdout(flag):
    out = dev(flag)
    assert out.returncode == 0 and out.stdout.startswith("usage: ./dev COMMAND")


def test_an_unknown_command_is_named():
    out = dev("tset")
    assert out.returncode == 2 and "unknown command 'tset'" in out.stderr
    assert "usage: ./dev COMMAND" in out.stderr


def test_dev_genmos_runs_the_venvs_genmos_with_the_arguments(tmp_path):
    venv = tmp_path / "venv"
    (venv / "bin").mkdir(parents=True)
    for name, body in (("python", "exit 0"), ("genmos", 'echo "genmos got: $*"')):
        script = venv / "bin" / name
        script.write_text(f"#!/usr/bin/env bash\n{body}\n")
        script.chmod(0o755)
    (venv / ".genmos-installed").touch()  # newer than pyproject.toml and dev: nothing to install
    out = dev("genmos", "plugins", "--json", env={"GENMOS_VENV": str(venv)})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "genmos got: plugins --json"
