"""`genmos --help`, every sub-command's help and `genmos --version`, as a user reads them."""

from __future__ import annotations

import platform
import subprocess
import sys
from importlib import metadata

import pytest

from genmos.cli import build_parser, main

COMMANDS = ["bench", "run", "validate", "show", "plugins", "serve", "sweep", "world"]


def help_of(capsys, *argv: str) -> str:
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--help"])
    assert exit_.value.code == 0
    return capsys.readouterr().out


def test_top_help_says_what_genmos_does_and_lists_every_command(capsys):
    text = help_of(capsys)
    assert "searches for objects in 3D" in text
    assert "module" not in text and "sub-command per job" not in text  # not a code docstring
    for name in COMMANDS:
        assert f"\n    {name} " in text, name
        assert f"genmos {name}" in text.split("examples:")[1], f"no example of {name}"


def test_the_parser_knows_exactly_the_documented_commands():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert sorted(sub.choices) == sorted(COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
def test_each_command_has_a_description_and_an_example(capsys, command):
    text = help_of(capsys, command)
    usage, _, rest = text.partition("\n\n")
    description = rest.split("\n\n")[0]
    assert len(description.split()) >= 15, description
    assert "example" in text and f"genmos {command}" in text.split("example")[1]
    assert max(map(len, text.splitlines()[:-8] or [""])) <= 100  # wrapped, not one long line


def test_version_names_genmos_python_and_the_key_libraries():
    out = subprocess.run(
        [sys.executable, "-m", "genmos.cli", "--version"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    import genmos

    first, *rest, plugins = out.stdout.splitlines()
    assert first.startswith(f"genmos {genmos.__version__} (Python {platform.python_version()} ")
    table = dict(line.split() for line in rest)
    installed = {
        ep.dist.metadata["Name"]: ep.dist.version
        for ep in metadata.entry_points(group="genmos")
        if ep.dist.metadata["Name"] != "genmos"
    }
    assert plugins == "plugins: " + (
        ", ".join(f"{n} {v}" for n, v in sorted(installed.items())) or "none"
    )
    for dist in ("numpy", "numba", "pomdp-py", "grpcio", "protobuf", "pybullet"):
        assert table[dist] == metadata.version(dist)
    o3d = "open3d-cpu" if "open3d-cpu" in table else "open3d"
    assert table[o3d] == metadata.version(o3d)


def test_a_help_block_splits_into_summary_description_and_examples():
    from genmos.cliutil import split_help

    text = "say hello\n\nSay hello to\nthe world.\n\nSecond paragraph.\n\nexamples:\n  genmos hi\n"
    assert split_help(text) == (
        "say hello",
        "Say hello to\nthe world.\n\nSecond paragraph.",
        "examples:\n  genmos hi",
    )
    with pytest.raises(ValueError, match="summary line"):
        split_help("say hello\n\nno examples here\n")
