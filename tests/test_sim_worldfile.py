"""World files: the schema's errors, the shipped scenes against the Python scenes they replace,
doorways, a user's world relative to the mission file, and ``genmos world check / show``."""

from __future__ import annotations

import dataclasses
import textwrap

import numpy as np
import pytest
from scene_reference import REFERENCE

from genmos import cli
from genmos.sim import worldfile
from genmos.sim.worldfile import WorldError, get_scenario, parse_world, read_world

SMALL = """\
description: one room, a door to a corridor
floor: {min: [0, 0], max: [6, 4]}
walls:
  - {start: [4, 0], end: [4, 4], doors: [{at: 2.0, width: 1.0}]}
furniture:
  - name: desk
    table: {min: [0.5, 2.8], max: [2.0, 3.6], height: 0.75}
  - name: crate
    boxes: [{min: [5.2, 3.2, 0], max: [5.8, 3.8, 0.5]}]
spots:
  - {name: on the desk, on_top_of: desk}
  - {name: under the desk, under: desk, at: [1.0, 3.2]}
  - {name: in the corridor, position: [5.0, 1.0, 0]}
placements:
  - {cat: on the desk, mug: under the desk, duck: in the corridor}
surfaces:
  - {min: [0.6, 2.9], max: [1.9, 3.5], on_top_of: desk}
start: {position: [2.0, 1.0], yaw: 90}
"""


def write(tmp_path, text: str, name: str = "w.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def errors_of(tmp_path, text: str) -> str:
    with pytest.raises(WorldError) as exc:
        read_world(write(tmp_path, text))
    return "\n".join(exc.value.errors)


@pytest.mark.parametrize("name", sorted(REFERENCE))
def test_the_shipped_world_files_are_todays_scenes_box_by_box(name):
    loaded, reference = get_scenario(name), REFERENCE[name]()
    assert len(loaded.furniture) == len(reference.furniture)
    for a, b in zip(loaded.furniture, reference.furniture):
        assert a.name == b.name and a.color == b.color and a.asset == b.asset
        assert a.boxes == b.boxes, a.name  # exact floats: same images, same search
    for f in dataclasses.fields(reference):
        assert getattr(loaded, f.name) == getattr(reference, f.name), f.name
    assert loaded == reference


def test_the_world_built_from_a_file_matches_the_reference_obstacles():
    from genmos.sim.world import SimWorld

    with (
        SimWorld("tables", distractors=0) as a,
        SimWorld(REFERENCE["tables"](), distractors=0) as b,
    ):
        for x, y in zip(a.obstacle_arrays(), b.obstacle_arrays()):
            assert np.array_equal(np.asarray(x), np.asarray(y))
        assert a.ground_truth() == b.ground_truth()


def test_spots_on_and_under_furniture_and_walls_with_doorways(tmp_path):
    sc, _ = read_world(write(tmp_path, SMALL))
    spots = {s.name: s.position for s in sc.spots}
    assert spots["on the desk"] == (1.25, 3.2, 0.75)  # the footprint's centre, the top's height
    assert spots["under the desk"] == (1.0, 3.2, 0.0)
    assert sc.surfaces[0].z == 0.75
    # the wall x = 4 along y from 0 to 4, a 1 m doorway centred at y = 2: two boxes
    assert sc.walls == (
        ((3.95, 0.0, 0.0), (4.05, 1.5, 2.0)),
        ((3.95, 2.5, 0.0), (4.05, 4.0, 2.0)),
    )
    assert sc.name == "w" and sc.targets == worldfile.DEFAULT_TARGETS
    assert worldfile.check_file(tmp_path / "w.yaml") == []


def test_the_robot_walks_through_the_doorway_and_not_through_the_wall(tmp_path):
    from genmos.sim.navigation import FloorMap
    from genmos.sim.world import SimWorld

    with SimWorld(str(write(tmp_path, SMALL)), distractors=0, targets=["cat"]) as world:
        lo, hi, names = world.obstacle_arrays()
        assert names.count("wall") == 2
        floor = FloorMap(world.scenario.area, lo, hi)
        path = floor.distances_from((2.0, 1.0))[floor.cell_of((5.0, 1.0))]
        # through the door at y 1.5..2.5: longer than the straight 3 m, far shorter than a detour
        assert 3.0 < path < 4.5
    closed = write(tmp_path, SMALL.replace("doors: [{at: 2.0, width: 1.0}]", "doors: []"), "c.yaml")
    with SimWorld(str(closed), distractors=0, targets=["cat"]) as world:
        lo, hi, _ = world.obstacle_arrays()
        floor = FloorMap(world.scenario.area, lo, hi)
        assert np.isinf(floor.distances_from((2.0, 1.0))[floor.cell_of((5.0, 1.0))])


def test_unknown_key_names_the_line_and_a_did_you_mean(tmp_path):
    text = SMALL.replace("  - name: crate\n    boxes:", "  - name: crate\n    boxs:")
    err = errors_of(tmp_path, text)
    assert "w.yaml:9: furniture[1].boxs: unknown key; did you mean 'boxes'?" in err


def test_wrong_type_names_the_field(tmp_path):
    err = errors_of(tmp_path, SMALL.replace("max: [6, 4]", "max: [6, wide]"))
    assert "w.yaml:2: floor.max: expected 2 numbers [x, y] in metres, got [6, 'wide']" in err


@pytest.mark.parametrize(
    "door, words",
    [
        ("{at: 3.8, width: 1.0}", "doors[0].at: the doorway 3.3..4.3 m does not fit in the wall"),
        ("{at: 2.0, width: -1}", "doors[0].width: expected a number > 0"),
        ("{at: 2.0}", "doors[0].width: required key is missing"),
    ],
)
def test_a_bad_doorway_is_refused(tmp_path, door, words):
    err = errors_of(tmp_path, SMALL.replace("{at: 2.0, width: 1.0}", door))
    assert f"w.yaml:4: walls[0].{words}" in err


def test_references_to_unknown_furniture_and_spots_suggest_the_name(tmp_path):
    err = errors_of(tmp_path, SMALL.replace("under: desk", "under: dsk"))
    assert "w.yaml:12: spots[1].under: no piece of furniture 'dsk'; did you mean 'desk'?" in err
    err = errors_of(tmp_path, SMALL.replace("mug: under the desk", "mug: under the dek"))
    assert "placements[0].mug: no spot 'under the dek'; did you mean 'under the desk'?" in err


def test_a_spot_not_over_its_piece_is_refused_with_its_line(tmp_path):
    err = errors_of(tmp_path, SMALL.replace("at: [1.0, 3.2]", "at: [3.0, 1.0]"))
    assert "w.yaml:12: spots[1].at: no box of 'desk' above [3, 1]" in err


def test_on_as_a_key_is_explained_not_misread(tmp_path):
    err = errors_of(tmp_path, SMALL.replace("on_top_of: desk}", "on: desk}", 1))
    assert "spots[0]" in err and "True" in err  # YAML reads 'on' as true: the docs say so


def test_yaml_errors_come_from_the_safe_loader(tmp_path):
    err = errors_of(tmp_path, SMALL + "floor: {min: [0, 0], max: [1, 1]}\n")
    assert "w.yaml:19:1: duplicate key 'floor'" in err


def test_sanity_finds_furniture_outside_and_a_blocked_start(tmp_path):
    text = SMALL.replace("max: [5.8, 3.8, 0.5]", "max: [6.8, 3.8, 0.5]").replace(
        "position: [2.0, 1.0]", "position: [4.0, 0.5]"
    )
    problems = "\n".join(worldfile.check_file(write(tmp_path, text)))
    assert (
        "w.yaml:8: furniture[1]: 'crate' reaches outside the floor (x 0..6, y 0..4 m)" in problems
    )
    assert "w.yaml:18: start.position: [4, 0.5] is not free floor" in problems


def test_a_user_world_is_read_relative_to_the_mission_file(tmp_path, monkeypatch):
    from genmos.mission.build import resolve_paths
    from genmos.mission.schema import load_mission
    from genmos.sim.robot import SimRobotDriver

    (tmp_path / "site").mkdir()
    write(tmp_path / "site", SMALL, "office.yaml")
    mission = write(
        tmp_path / "site",
        """\
        robot: {plugin: sim, params: {world: ./office.yaml, distractors: 0}}
        detector: {plugin: sim}
        targets: [{id: cat}]
        area: {bounds: {min: [0, 0, 0], max: [6, 4, 1.5]}}
        """,
        "m.yaml",
    )
    monkeypatch.chdir(tmp_path)  # elsewhere: the path is the mission file's, not the cwd's
    m = resolve_paths(load_mission(mission), mission.parent)
    assert m.robot.params["world"] == str(tmp_path / "site" / "office.yaml")
    robot = SimRobotDriver(m.robot.params)
    assert robot.check_params() == []
    robot.connect()
    try:
        assert robot.world.scenario.name == "office"
        assert robot.world.placement["cat"] == "on the desk"
    finally:
        robot.close()
    assert cli.main(["validate", str(mission)]) == 0


def test_a_broken_user_world_fails_validate_with_its_line(tmp_path, capsys):
    write(tmp_path, SMALL.replace("height: 0.75", "height: tall"), "office.yaml")
    mission = write(
        tmp_path,
        "robot: {plugin: sim, params: {world: ./office.yaml}}\n"
        "detector: {plugin: sim}\ntargets: [{id: cat}]\n",
        "m.yaml",
    )
    assert cli.main(["validate", str(mission)]) == 1
    assert "office.yaml:7: furniture[0].table.height" in capsys.readouterr().err


def test_an_unknown_scene_name_suggests_one():
    with pytest.raises(ValueError, match="unknown scene 'loby'; did you mean 'lobby'"):
        get_scenario("loby")


def test_parse_world_refuses_a_non_mapping():
    with pytest.raises(WorldError, match="must be a mapping"):
        parse_world([1, 2], "x")


def test_world_check_reports_a_broken_file_with_lines(tmp_path, capsys):
    path = write(tmp_path, SMALL.replace("height: 0.75", "hight: 0.75"))
    assert cli.main(["world", "check", str(path)]) == 1
    err = capsys.readouterr().err
    assert "w.yaml:7: furniture[0].table.height: required key is missing" in err
    assert "furniture[0].table.hight: unknown key; did you mean 'height'?" in err
    assert cli.main(["world", "check", "lobby"]) == 0
    assert "lobby: ok" in capsys.readouterr().out


def test_world_show_writes_a_readable_png(tmp_path, capsys):
    import matplotlib.image

    out = tmp_path / "plan.png"
    assert cli.main(["world", "show", str(write(tmp_path, SMALL)), "-o", str(out)]) == 0
    image = matplotlib.image.imread(out)
    assert min(image.shape[:2]) >= 900
    assert image[..., :3].std() > 0.05  # something is drawn
    assert cli.main(["world", "show", "lobby"]) == 2  # no -o: told how
    assert "-o PNG" in capsys.readouterr().err


def test_the_example_in_the_docs_loads_and_checks(tmp_path):
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "simulation.md").read_text()
    example = text.split("## World files", 1)[1].split("```yaml\n", 1)[1].split("```", 1)[0]
    path = write(tmp_path, example, "office.yaml")
    assert worldfile.check_file(path) == []
    sc, _ = read_world(path)
    assert sc.name == "office" and len(sc.walls) == 2 and len(sc.furniture) == 3
    assert sc.spot("on the desk").position == (1.25, 3.2, 0.75)
