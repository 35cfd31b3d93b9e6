"""The sim plugin is found through the entry point like any plugin; the snapshot tool works."""

from __future__ import annotations

import matplotlib.image
import pytest

from genmos.plugins.manager import default_registry
from genmos.sim import snapshot
from genmos.sim.detector import SimDetector
from genmos.sim.robot import SimRobotDriver


def test_registry_creates_the_sim_robot_and_detector_lightly():
    registry = default_registry()
    robot = registry.robot_driver("sim", {"world": "kitchen"})
    assert isinstance(robot, SimRobotDriver) and robot.world is None  # not connected yet
    assert isinstance(registry.detector("sim", {"miss_rate": 0.1}), SimDetector)


def test_registry_reports_bad_sim_params():
    with pytest.raises(Exception, match="fov"):
        default_registry().robot_driver("sim", {"fov": -1})


def test_snapshot_writes_a_picture(tmp_path, capsys):
    out = tmp_path / "lobby.png"
    assert snapshot.main(["lobby", str(out), "--size", "160", "120"]) == 0
    image = matplotlib.image.imread(out)
    assert image.shape[:2] == (120, 160)
    assert "cat on the tall chair" in capsys.readouterr().out
