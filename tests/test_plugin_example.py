"""The minimal plugin of docs/plugins.md (docs/examples/minimal_plugin), exactly as shipped:
its module registered as its entry point would register it, a real mission run with it, and
(slow) the folder pip-installed and listed by `genmos plugins`."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from genmos.mission.runner import run_mission
from genmos.mission.schema import Mission, parse
from genmos.plugins import builtin
from genmos.plugins.interfaces import RobotDriver
from genmos.plugins.manager import discover

EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "minimal_plugin"
CUP = [2.1, 1.2, 0.76]


def load_example():
    project = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())
    (module_name,) = project["project"]["entry-points"]["genmos"].values()
    assert project["tool"]["setuptools"]["py-modules"] == [module_name]
    spec = importlib.util.spec_from_file_location(module_name, EXAMPLE / f"{module_name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_docs_include_the_example_files_verbatim():
    docs = (EXAMPLE.parents[1] / "plugins.md").read_text()
    for name in ("pyproject.toml", "genmos_toyrobot.py"):
        text = (EXAMPLE / name).read_text().strip()
        assert text in docs, f"docs/plugins.md does not show {name} as it is"


def test_a_mission_with_the_example_plugin_finds_the_cup(tmp_path):
    module = load_example()
    # the agent looks its targets' priors up in the registry: the built-in ones are a plugin too
    registry = discover(entry_points=False, plugins=[module, builtin])
    assert {"toyrobot", "toydetector"} <= {info.name for info in registry.all()}
    mission = parse(
        {
            "name": "toy",
            "seed": 2,
            "robot": {
                "plugin": "toyrobot",
                "params": {"boxes": [[[1.6, 0.8, 0.0], [2.6, 1.6, 0.74]]], "targets": {"cup": CUP}},
            },
            "detector": {"plugin": "toydetector"},
            "targets": [{"id": "cup", "size": [0.1, 0.1, 0.1]}],
            "area": {"bounds": {"min": [0, 0, 0], "max": [3, 3, 2]}},
            "search": {
                "octree_size": 16,
                "resolution": 0.2,
                "view_graph": {"height_range": [0.5, 1.5]},
                "planner": {"kind": "greedy"},
            },  # no camera: the driver's camera_model() is used
            "budget": {"time_s": 600, "steps": 40},
        },
        Mission,
    )
    result = run_mission(mission, registry=registry, poll_s=0.01)
    assert result.status == "success", (result.message, result.stats.events)
    assert np.linalg.norm(np.asarray(result.found["cup"].position) - CUP) < 0.2
    assert result.ground_truth is not None  # the optional ground_truth() was used


def test_the_example_driver_implements_exactly_the_required_methods():
    module = load_example()
    assert issubclass(module.ToyRobot, RobotDriver)
    required = set(RobotDriver.__abstractmethods__)
    assert required == {
        "connect",
        "camera_pose",
        "camera_model",
        "point_cloud",
        "move_to",
        "capture",
    }
    with pytest.raises(ValueError, match="unknown params"):
        module.ToyRobot({"speed": 2})


@pytest.mark.slow
def test_pip_installing_the_example_makes_genmos_list_it(tmp_path):
    target = tmp_path / "site"
    source = shutil.copytree(EXAMPLE, tmp_path / "minimal_plugin")  # the build writes beside it
    pip = [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target)]
    out = subprocess.run([*pip, str(source)], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    env = {**os.environ, "PYTHONPATH": str(target)}
    listed = subprocess.run(
        [sys.executable, "-m", "genmos.cli", "plugins", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    rows = json.loads(listed.stdout)["plugins"]
    mine = {r["name"]: r for r in rows if r.get("distribution") == "genmos-toyrobot"}
    assert set(mine) == {"toyrobot", "toydetector"}, rows


def test_the_docs_say_truly_where_each_type_lives():
    import importlib
    import re

    docs = (EXAMPLE.parents[1] / "plugins.md").read_text()
    table = docs.split("## The types a plugin uses")[1].split("\n## ")[0]
    rows = re.findall(r"^\| (`[^|]+`) \| `([\w.]+)` \|", table, re.MULTILINE)
    names = {n: mod for cell, mod in rows for n in re.findall(r"`(\w+)`", cell)}
    for name in ("Pose", "Box3D", "FrustumCamera", "MoveStatus", "MoveResult", "CameraFrame"):
        assert name in names, name
    assert {"RobotError", "Detection", "RobotDriver", "hookimpl"} <= set(names)
    for name, mod in names.items():
        assert hasattr(importlib.import_module(mod), name), f"{name} is not in {mod}"
