"""The floor generator (genmos.sim.floorgen, ``genmos world generate``): valid world files,
every room reachable from the start, doorways and corridors clear, every spot reachable and
visible, the same bytes for the same seed, the area asked for, and clear errors."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from hypothesis import example, given, settings
from hypothesis import strategies as st

from genmos import cli
from genmos.sim import floorgen, reach
from genmos.sim.worldfile import parse_world, read_world


@pytest.fixture(scope="module")
def floors():
    return {(a, s): floorgen.generate_floor(a, s) for a, s in ((60, 1), (100, 0), (400, 3))}


def _cells(report, rect, res=0.05):
    i0, i1 = int(np.ceil(rect.x0 / res)), int(rect.x1 / res)
    j0, j1 = int(np.ceil(rect.y0 / res)), int(rect.y1 / res)
    return report.reachable[i0:i1, j0:j1]


def test_every_room_and_corridor_is_reachable_from_the_start(floors):
    for floor in floors.values():
        scenario = parse_world(floor.world, "f")
        report = reach.check(scenario)
        assert report.start_ok and report.pockets == []
        for room in floor.rooms:
            assert _cells(report, room.interior).any(), room
        for corridor in floor.corridors:
            # a corridor is clear: its whole centre line is reachable
            c = corridor
            cx, cy = c.centre
            line = (
                floorgen.Rect(c.x0 + 0.3, cy - 0.01, c.x1 - 0.3, cy + 0.01)
                if c.x1 - c.x0 > c.y1 - c.y0
                else floorgen.Rect(cx - 0.01, c.y0 + 0.3, cx + 0.01, c.y1 - 0.3)
            )
            assert _cells(report, line).all(), corridor


def test_doorways_are_within_range_and_not_blocked(floors):
    for floor in floors.values():
        report = reach.check(parse_world(floor.world, "f"))
        assert floor.doors
        for d in floor.doors:
            assert floorgen.DOOR_WIDTH[0] <= d.width <= floorgen.DOOR_WIDTH[1]
            # the doorway's centre and 0.5 m to each side of it are reachable floor
            for off in (-0.5, 0.0, 0.5):
                x, y = (d.x, d.y + off) if d.along == "x" else (d.x + off, d.y)
                assert report.reachable[int(x / 0.05), int(y / 0.05)], (d, off)


def test_no_furniture_in_corridors_or_doorways(floors):
    for floor in floors.values():
        scenario = parse_world(floor.world, "f")
        keep = list(floor.corridors)
        for d in floor.doors:
            h = d.width / 2
            keep.append(
                floorgen.Rect(d.x - h, d.y - 0.9, d.x + h, d.y + 0.9)
                if d.along == "x"
                else floorgen.Rect(d.x - 0.9, d.y - h, d.x + 0.9, d.y + h)
            )
        for piece in scenario.furniture:
            for lo, hi in piece.boxes:
                box = floorgen.Rect(lo[0], lo[1], hi[0], hi[1])
                assert not any(box.overlaps(k) for k in keep), piece.name


def test_every_spot_is_reachable_and_visible_and_the_kinds_are_all_there(floors):
    for floor in floors.values():
        report = reach.check(parse_world(floor.world, "f"))
        assert report.ok_spots.all()
        assert len(floor.world["spots"]) >= 3 and floor.world["placements"]
    spots = floors[400, 3].world["spots"]
    kinds = {k for s in spots for k in ("on_top_of", "under", "behind", "inside") if k in s}
    assert kinds == {"on_top_of", "under", "behind", "inside"}
    pieces = {f["name"].rsplit(" ", 1)[0] for f in floors[400, 3].world["furniture"]}
    assert {"desk", "table", "shelf", "cabinet", "couch", "chair"} <= pieces or {
        "table",
        "shelf",
        "cabinet",
        "couch",
        "chair",
    } <= pieces


def test_the_same_seed_gives_the_same_bytes_and_another_seed_another_floor(floors):
    again = floorgen.generate_floor(100, 0)
    assert again.yaml() == floors[100, 0].yaml()
    assert floorgen.generate_floor(100, 1).yaml() != again.yaml()
    # the generator owns its random numbers: the global ones neither matter nor move
    np.random.seed(5)  # noqa: NPY002 (the legacy global state is what is checked)
    state = np.random.get_state()[1].copy()  # noqa: NPY002
    assert floorgen.generate_floor(100, 0).yaml() == again.yaml()
    assert np.array_equal(np.random.get_state()[1], state)  # noqa: NPY002


@settings(max_examples=6, deadline=None)
@given(area=st.floats(50, 250), seed=st.integers(0, 10_000))
@example(area=85.0, seed=0)  # one band would have been 16.05 x 5.3 m
def test_the_area_is_the_one_asked_for(area, seed):
    floor = floorgen.generate_floor(area, seed)
    (x0, y0), (x1, y1) = floor.world["floor"]["min"], floor.world["floor"]["max"]
    assert abs((x1 - x0) * (y1 - y0) - area) <= 0.01 * area
    assert 0.33 < (x1 - x0) / (y1 - y0) < 3.0  # a floor, not a corridor


def test_a_large_floor_is_generated_and_checked_in_seconds():
    import time

    t = time.perf_counter()
    floor = floorgen.generate_floor(1000, 2)
    scenario = parse_world(floor.world, "f")
    generated = time.perf_counter() - t
    t = time.perf_counter()
    report = reach.check(scenario)
    checked = time.perf_counter() - t
    (x0, y0), (x1, y1) = floor.world["floor"]["min"], floor.world["floor"]["max"]
    assert abs((x1 - x0) * (y1 - y0) - 1000) <= 10
    assert report.ok_spots.all() and len(report.ok_spots) > 100
    assert checked < 15 and generated < 30  # about 3 s each on the loaded 2-core machine


def test_generate_writes_a_file_world_check_accepts(tmp_path, capsys):
    out = tmp_path / "floor.yaml"
    assert cli.main(["world", "generate", "--area", "80", "--seed", "7", "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    floor = floorgen.generate_floor(80, 7)
    assert out.read_text() == floor.yaml()
    assert read_world(out)[0] == floor.scenario("floor")
    assert yaml.safe_load(out.read_text())["floor"]["max"]
    read_world(out)
    assert cli.main(["world", "check", str(out)]) == 0
    png = tmp_path / "plan.png"
    assert cli.main(["world", "show", str(out), "-o", str(png)]) == 0
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    "args, words",
    [
        (["--area", "5"], "makes floors of 50 to 1000 m^2, got 5"),
        (["--area", "1e6"], "makes floors of 50 to 1000 m^2, got 1e+06"),
        (["--area", "nan"], "makes floors of 50 to 1000 m^2"),
        ([], "give --area M2 (50 to 1000)"),
    ],
)
def test_bad_generate_arguments_name_the_range(tmp_path, capsys, args, words):
    out = tmp_path / "f.yaml"
    assert cli.main(["world", "generate", *args, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err
    assert not out.exists()


def test_bad_api_arguments_raise_a_clear_error():
    with pytest.raises(floorgen.FloorGenError, match="--seed: expected an integer >= 0"):
        floorgen.generate_floor(100, -1)
    with pytest.raises(floorgen.FloorGenError, match="--area: expected a number"):
        floorgen.generate_floor("big", 0)


MISSIONS = __import__("pathlib").Path(__file__).resolve().parent.parent / "missions"


@pytest.mark.parametrize(
    "name, area, seed", [("office", 100, 1), ("floor", 400, 3)], ids=["office", "floor"]
)
def test_the_shipped_generated_missions_validate_and_are_the_generators_output(
    name, area, seed, capsys
):
    world = MISSIONS / "worlds" / f"{name}.yaml"
    assert world.read_text() == floorgen.generate_floor(area, seed).yaml()
    assert cli.main(["world", "check", str(world)]) == 0
    assert cli.main(["validate", str(MISSIONS / f"{name}.yaml")]) == 0
    assert "OK" in capsys.readouterr().out
    mission = yaml.safe_load((MISSIONS / f"{name}.yaml").read_text())
    (x0, y0), (x1, y1) = yaml.safe_load(world.read_text())["floor"].values()
    assert mission["area"]["bounds"] == {"min": [x0, y0, 0.0], "max": [x1, y1, 1.5]}


@pytest.mark.slow
def test_the_office_mission_starts_and_runs_a_few_hierarchical_steps():
    from genmos.mission.build import resolve_paths
    from genmos.mission.runner import run_mission
    from genmos.mission.schema import load_mission

    mission = resolve_paths(load_mission(MISSIONS / "office.yaml"), MISSIONS)
    search = mission.search.model_copy(
        update={"planner": mission.search.planner.model_copy(update={"num_sims": 20})}
    )
    mission = mission.model_copy(
        update={"budget": mission.budget.model_copy(update={"steps": 2}), "search": search}
    )
    result = run_mission(mission)
    assert result.stats.steps == 2, result.message
    assert "step budget" in result.message and result.ground_truth is not None
    assert result.ground_truth["cat"] == pytest.approx((9.263, 0.217, 0.795), abs=0.01)


def test_the_rendered_camera_detects_the_cat_from_each_kind_of_spots_witness(tmp_path):
    """The check against the simulator: with the cat on a spot of each kind, the robot moves
    its camera to the check's witness viewpoint, looks at the spot, and the sim detector
    (rendered segmentation, 30 pixels) reports the cat."""
    from genmos.geometry import look_at
    from genmos.sim.detector import SimDetector
    from genmos.sim.robot import SimRobotDriver

    floor = floorgen.generate_floor(60, 1)
    world = dict(floor.world, distractors=0)
    names = [s["name"] for s in world["spots"]]
    kinds = ("on_top_of", "under", "behind", "inside")
    picks = {next((n for s, n in zip(world["spots"], names) if k in s), None) for k in kinds}
    picks |= {n for n in names if "board" in n}
    picks.discard(None)
    assert len(picks) >= 4
    others = [n for n in names if n not in picks][:2]
    world["placements"] = [{"cat": n, "mug": others[0], "duck": others[1]} for n in sorted(picks)]
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump(world, sort_keys=False))
    scenario = parse_world(world, "w")
    report = reach.check(scenario)
    for i, name in enumerate(sorted(picks)):
        k = names.index(name)
        robot = SimRobotDriver(
            {"world": str(path), "target_placement": i, "targets": ["cat"], "distractors": 0}
        )
        robot.connect()
        try:
            centre = np.array(scenario.spots[k].position) + [0, 0, reach.TARGET_HALF_HEIGHT]
            moved = robot.move_to(look_at(np.array(report.witnesses[k]), centre))
            assert moved.ok, (name, moved.message)
            assert SimDetector({"objects": ["cat"]}).detect(robot.capture()), name
        finally:
            robot.close()
