"""What ``genmos validate`` adds to the schema: the driver's own params check (the sim plugin's
scenario checks) and plausibility warnings on likely unit mistakes."""

from __future__ import annotations

import pytest

from genmos import cli
from genmos.mission.plausibility import warnings_for
from genmos.mission.schema import Mission, parse
from genmos.sim.params import SimRobotParams, scenario_problems
from genmos.sim.robot import SimRobotDriver

SIM = """
name: checks
robot: {plugin: sim, params: %s}
detector: {plugin: sim}
targets: [{id: cat, size: [0.2, 0.2, 0.15]}]
area: {bounds: {min: [0.5, 0.5, 0.0], max: [3.5, 3.5, 1.5]}}
"""


@pytest.mark.parametrize(
    "params, words",
    [
        (
            "{world: tables, target_placement: 7}",
            "robot.params.target_placement: scenario 'tables' has placements 0..",
        ),
        (
            "{world: lobby, start: [9, 2, 1.0, 0, 20]}",
            "robot.params.start: base (9, 2) is outside the lobby room (x 0..5, y 0..5 m)",
        ),
        (
            "{world: lobby, start: [2, 2, 3.0, 0, 20]}",
            "robot.params.start: camera height 3 m is outside min_height..max_height",
        ),
        (
            "{world: kitchen, targets: [cat, unicorn]}",
            "robot.params.targets: scenario 'kitchen' has no target 'unicorn'",
        ),
    ],
)
def test_validate_runs_the_sim_drivers_own_check(tmp_path, capsys, params, words):
    path = tmp_path / "m.yaml"
    path.write_text(SIM % params)
    assert cli.main(["validate", str(path)]) == 1
    assert words in capsys.readouterr().err
    assert cli.main(["run", str(path), "--quiet"]) == 2  # refused before anything connects
    assert words in capsys.readouterr().err


def test_the_check_agrees_with_connect():
    """Every case the check refuses, connect() refuses too; what it passes, connect() accepts."""
    from genmos.plugins.interfaces import RobotError

    cases = [
        {"world": "tables", "target_placement": 7},
        {"world": "tables", "target_placement": 1},
        {"world": "lobby", "start": [9, 2, 1.0, 0, 20]},
        {"world": "lobby", "start": [2.5, 0.6, 1.0, 90, 20]},
    ]
    for params in cases:
        refused = bool(scenario_problems(SimRobotParams(**params)))
        driver = SimRobotDriver(params)
        try:
            driver.connect()
            connected = True
        except RobotError:
            connected = False
        finally:
            driver.close()
        assert refused != connected, params


def test_the_default_check_is_empty():
    from mission_fakes import ScriptedDriver

    assert ScriptedDriver({}).check_params() == []
    assert SimRobotDriver({"world": "tables"}).check_params() == []


def mission(**search) -> Mission:
    targets = search.pop("targets", [{"id": "cup"}])
    return parse(
        {
            "robot": {"plugin": "x"},
            "detector": {"plugin": "y"},
            "targets": targets,
            "area": {"bounds": {"min": [0, 0, 0], "max": [3, 3, 1.5]}},
            "search": search,
        },
        Mission,
    )


def test_plausibility_warnings():
    assert warnings_for(mission()) == []
    [w] = warnings_for(mission(targets=[{"id": "cup", "size": [10, 10, 12]}]))
    assert w.startswith("targets[0].size: [10, 10, 12] m is larger than the area ([3, 3, 1.5] m)")
    assert "on x, y, z" in w
    [w] = warnings_for(mission(camera={"fov_deg": 1.05}))
    assert w.startswith("search.camera.fov_deg: 1.05 deg") and "60.2 deg" in w
    [w] = warnings_for(mission(resolution=5))
    assert w.startswith("search.resolution: 5 m per voxel")
    [w] = warnings_for(mission(motion={"turn_speed": 0.87}))
    assert w.startswith("search.motion.turn_speed: 0.87 deg/s") and "49.8 deg/s" in w
    # at the thresholds: no warning
    edge = mission(camera={"fov_deg": 5}, resolution=1.0, motion={"turn_speed": 5})
    assert warnings_for(edge) == []
    hier = mission(mode="hierarchical", hierarchical={"local_resolution": 2.0})
    assert [w.split(":")[0] for w in warnings_for(hier)] == ["search.hierarchical.local_resolution"]


def test_validate_and_run_print_the_warnings(tmp_path, capsys):
    path = tmp_path / "m.yaml"
    text = (SIM % "{world: tables}").replace("[0.2, 0.2, 0.15]", "[20, 20, 15]")
    path.write_text(text + "search: {motion: {turn_speed: 0.87}}\n")
    assert cli.main(["validate", str(path)]) == 0
    err = capsys.readouterr().err
    assert "m.yaml: warning: targets[0].size: [20, 20, 15] m is larger than the area" in err
    assert "m.yaml: warning: search.motion.turn_speed: 0.87 deg/s" in err
