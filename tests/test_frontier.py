"""Frontier exploration (planner.kind: frontier): the frontier cells, a closed room explored
completely, a cat found in a two-room world, determinism, and its selection from a mission."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from genmos.agent import FindAction, MoveAction, Observation
from genmos.bench import floor as bench_floor
from genmos.bench import hier
from genmos.geometry import yaw_pitch_pose
from genmos.global2d.fov2d import fan_visible
from genmos.global2d.frontier import FrontierSearch, frontier_mask, nearest_frontier
from genmos.global2d.graph2d import floor_distances
from genmos.local3d.config import PlannerConfig
from genmos.scene import boxes_points

H, T = 1.2, 0.1  # wall height and thickness


def room_boxes(width: float, depth: float, door_x: float | None = None) -> list:
    """A closed room [0, width] x [0, depth] with a table; with ``door_x``, a wall across at
    x = door_x with a 1 m door in its middle (two rooms)."""
    boxes = [
        ((-T, -T, -0.05), (width + T, depth + T, 0.0)),
        ((-T, -T, 0), (width + T, 0, H)),
        ((-T, depth, 0), (width + T, depth + T, H)),
        ((-T, 0, 0), (0, depth, H)),
        ((width, 0, 0), (width + T, depth, H)),
        ((1.0, 2.2, 0.0), (1.8, 3.0, 0.7)),  # a table
    ]
    if door_x is not None:
        mid = depth / 2
        boxes += [
            ((door_x - T / 2, 0, 0), (door_x + T / 2, mid - 0.5, H)),
            ((door_x - T / 2, mid + 0.5, 0), (door_x + T / 2, depth, H)),
        ]
    return boxes


def make_floor(width, depth, door_x=None) -> bench_floor.Floor:
    pts = boxes_points(room_boxes(width, depth, door_x), 0.03)
    start = yaw_pitch_pose([0.8, 0.8, 1.0], 0.0, np.radians(20))
    area = ((0.0, 0.0, 0.0), (width, depth, 1.5))
    return bench_floor.Floor(pts, area, [], start, width * depth)


def frontier_agent(floor: bench_floor.Floor, seed: int = 0) -> FrontierSearch:
    cfg = replace(hier.config(seed), area_box=floor.area, planner=PlannerConfig(kind="frontier"))
    return FrontierSearch(cfg, floor.points, floor.start)


def test_frontier_mask_matches_a_cell_by_cell_reference():
    rng = np.random.default_rng(3)
    for _ in range(20):
        shape = tuple(rng.integers(1, 12, size=2))
        seen, reach, unknown = (rng.random(shape) < p for p in (0.5, 0.7, 0.8))
        want = np.zeros(shape, bool)
        for i in range(shape[0]):
            for j in range(shape[1]):
                if not (seen[i, j] and reach[i, j]):
                    continue
                for di in (-1, 0, 1):
                    for dj in (-1, 0, 1):
                        a, b = i + di, j + dj
                        if 0 <= a < shape[0] and 0 <= b < shape[1]:
                            want[i, j] |= unknown[a, b] and not seen[a, b]
        np.testing.assert_array_equal(frontier_mask(seen, reach, unknown), want)


def test_nearest_frontier_is_nearest_along_the_floor_not_in_a_straight_line():
    # two rooms: the cell just behind the wall is near in a straight line, far through the door
    floor = make_floor(8.0, 4.0, door_x=4.0)
    agent = frontier_agent(floor)
    region = agent.region
    robot = region.cell_of(np.array([[3.5, 0.6]]))[0][0]
    behind = region.cell_of(np.array([[4.5, 0.6]]))[0][0]
    far_same_room = region.cell_of(np.array([[1.5, 0.6]]))[0][0]
    cand = np.zeros(region.shape, bool)
    cand[tuple(behind)] = cand[tuple(far_same_room)] = True
    cell, dist = nearest_frontier(region, robot, cand)
    np.testing.assert_array_equal(cell, far_same_room)
    full = floor_distances(region, robot[None])[0].reshape(region.shape)
    assert dist == pytest.approx(full[tuple(far_same_room)])
    assert full[tuple(behind)] > dist  # the door is farther than the room's far corner
    assert nearest_frontier(region, robot, np.zeros(region.shape, bool)) is None


def drive(agent: FrontierSearch, world=None, max_steps: int = 3000) -> list:
    """Run the agent (no detections without a world) until it is done or exhausted."""
    actions = []
    pose = agent.camera_pose
    for _ in range(max_steps):
        if agent.done or agent.exhausted:
            break
        try:
            action = agent.plan()
        except RuntimeError:
            assert agent.exhausted
            break
        actions.append(action)
        if isinstance(action, MoveAction):
            pose = action.viewpoint
        dets = world.detect(pose) if world is not None else []
        agent.update(Observation(pose, dets, action_id=action.action_id, elapsed_s=1.0))
    return actions


def test_frontier_explores_a_closed_room_completely_and_terminates():
    floor = make_floor(4.0, 4.0)
    agent = frontier_agent(floor)
    actions = drive(agent)
    assert agent.exhausted and not agent.done
    assert agent.region.reachable.sum() > 50
    unseen = agent.region.reachable & ~agent.seen
    assert not unseen.any(), f"reachable cells never seen: {np.argwhere(unseen)[:5]}"
    # it moved around, and every move stays on reachable floor
    assert agent.frontiers_visited >= 2 and len(actions) < 3000
    cells, inside = agent.region.cell_of(np.array([a.viewpoint.position for a in actions]))
    assert inside.all() and agent.region.reachable[tuple(cells.T)].all()
    # a plan once exhausted says why, and changes nothing
    with pytest.raises(RuntimeError, match="frontier exploration is complete"):
        agent.plan()
    assert agent.found() == {}


def test_a_turn_in_place_covers_every_heading_that_sees_something_new():
    floor = make_floor(4.0, 4.0)
    agent = frontier_agent(floor)
    xy = np.array([2.0, 1.0])
    agent.seen[:] = False  # nothing seen: every heading is kept
    looks = agent._look_around(xy)
    assert {tuple(np.round(p.position, 6)) for p in looks} == {(2.0, 1.0, 1.0)}
    n = int(np.ceil(360 / agent.hfov_deg))
    assert len(looks) == n * len(agent.pitches)
    yaws = np.sort([np.arctan2(p.rotation[1, 2], p.rotation[0, 2]) % (2 * np.pi) for p in looks])
    gaps = np.diff(np.concatenate([yaws, yaws[:1] + 2 * np.pi]))
    assert gaps.max() <= np.radians(agent.hfov_deg) + 1e-6
    # with the room's west half seen, only headings that see some of the east half are kept
    agent.seen[:] = agent.region.centers().reshape(*agent.region.shape, 2)[..., 0] < 2.0
    kept = agent._look_around(xy)
    assert 0 < len(kept) < len(looks)
    for p in kept:
        yaw = np.arctan2(p.rotation[1, 2], p.rotation[0, 2])
        fan = fan_visible(
            agent.region, xy, yaw, agent.hfov_deg, agent.camera.far, agent.camera.near
        )
        assert (fan & agent.unknown & ~agent.seen).any()
    # with everything seen, none
    agent.seen[:] = True
    assert agent._look_around(xy) == []


def two_room_world(seed: int):
    floor = make_floor(8.0, 4.0, door_x=4.0)
    target = np.array([6.5, 3.0, 0.051])  # on the floor of the far room
    return bench_floor.FloorWorld(floor, target, "far room", np.random.default_rng(seed))


def test_frontier_finds_a_cat_in_the_other_room():
    world = two_room_world(0)
    agent = frontier_agent(world.floor)
    result = bench_floor.search(world, agent, budget=600.0)
    assert result["success"], result
    assert result["outcome"] == "found"
    found = agent.found()["cat"]
    assert np.linalg.norm(np.asarray(found.position) - world.target) < 0.2
    # it went through the door: the path is longer than the straight line from the start
    assert result["length_m"] >= np.linalg.norm(world.target[:2] - [0.8, 0.8]) - 1.5
    # the time is the robot's plus planning and updates
    assert agent.elapsed_s == pytest.approx(agent.robot_s + agent.planning_s + agent.update_s)
    assert agent.robot_s > 0 and agent.planning_s > 0


def test_frontier_declares_a_detection_with_find():
    world = two_room_world(0)
    agent = frontier_agent(world.floor)
    actions = drive(agent, world)
    assert isinstance(actions[-1], FindAction) and agent.done
    assert not any(isinstance(a, FindAction) for a in actions[:-1])


def test_frontier_search_is_deterministic_per_seed():
    runs = []
    for _ in range(2):
        world = two_room_world(5)
        result = bench_floor.search(world, frontier_agent(world.floor, 5), 600.0, poses=True)
        runs.append(result)
    a, b = runs
    assert a["poses"] == b["poses"] and a["length_m"] == b["length_m"]
    assert a["steps"] == b["steps"] and a["area_covered_m2"] == b["area_covered_m2"]


def test_world_moves_take_the_path_along_the_floor():
    world = two_room_world(0)
    a = yaw_pitch_pose([3.5, 0.6, 1.0], 0.0, 0.3)
    b = yaw_pitch_pose([4.5, 0.6, 1.0], 0.0, 0.3)
    # through the door at y = 1.5..2.5: at least up to the door and back down
    assert world.floor_length(a.position, b.position) > 2 * (1.5 - 0.6)
    assert world.move(a, b) == pytest.approx(world.length_m / bench_floor.SPEED)


def test_a_mission_selects_frontier_as_its_global_planner():
    from genmos import factory
    from genmos.spec import MissionError

    floor = make_floor(4.0, 4.0)
    sections = {
        "targets": [{"id": "cat", "size": [0.1, 0.1, 0.1]}],
        "area": {"bounds": {"min": [0, 0, 0], "max": [4, 4, 1.5]}},
        "search": {
            "mode": "hierarchical",
            "hierarchical": {
                "planner": {"kind": "frontier"},
                "frontier": {"look_pitches_deg": [30.0]},
            },
        },
    }
    spec = factory.agent_spec(sections)
    agent = factory.agent_for(spec, factory.local_config(spec), floor.points, floor.start)
    assert isinstance(agent, FrontierSearch)
    assert agent.pitches == [pytest.approx(np.radians(30.0))]
    action = agent.plan()
    assert isinstance(action, MoveAction)
    # the default global planner is still the 2D POMDP
    del sections["search"]["hierarchical"]
    spec = factory.agent_spec(sections)
    other = factory.agent_for(spec, factory.local_config(spec), floor.points, floor.start)
    assert not isinstance(other, FrontierSearch)
    # frontier is no 3D planner, and a bad pitch names its field
    for search, where in (
        ({"planner": {"kind": "frontier"}}, "search.planner.kind: frontier is a global planner"),
        (
            {"mode": "hierarchical", "hierarchical": {"frontier": {"look_pitches_deg": [95]}}},
            "search.hierarchical.frontier.look_pitches_deg: expected pitches from -90 to 90",
        ),
    ):
        with pytest.raises(MissionError) as err:
            factory.agent_spec({**sections, "search": search})
        assert where in str(err.value), str(err.value)


def test_bench_floor_rows_and_its_errors(tmp_path):
    from genmos.cli import main

    out = tmp_path / "floor.json"
    rc = main(
        [
            "bench",
            "floor",
            "--area",
            "50",
            "--trials",
            "1",
            "--planner",
            "frontier",
            "--json",
            str(out),
        ]
    )
    assert rc == 0
    import json

    result = json.loads(out.read_text())
    (row,) = result["rows"]
    assert set(row) == {
        "area_m2",
        "planner",
        "map",
        "frame_every_s",
        "camera_far",
        "camera_fov",
        "trials",
        "success_rate",
        "total_s",
        "length_m",
        "planning_s",
        "area_covered_m2",
        "wall_s",
        "cpu_s",
        "total_s_failed_at_budget",
    }
    assert (row["area_m2"], row["planner"], row["map"], row["trials"]) == (
        50.0,
        "frontier",
        "prior",
        1,
    )
    (trial,) = result["per_trial"]
    assert trial["error"] is None and trial["total_s"] == pytest.approx(row["total_s"])
    at_budget = trial["total_s"] if trial["success"] else bench_floor.budget_s(50.0)
    assert row["total_s_failed_at_budget"] == pytest.approx(at_budget)
    assert trial["floor_m2"] == pytest.approx(50.0, rel=0.05)
    assert 0 < trial["area_covered_m2"] <= trial["floor_m2"]
    with pytest.raises(SystemExit):  # not a --map choice
        main(["bench", "floor", "--map", "guess", "--trials", "1"])
    assert main(["bench", "floor", "--area", "20", "--trials", "1"]) == 2  # below the generator's
    with pytest.raises(ValueError, match="--area: the generator makes floors of"):
        bench_floor.floor_for_trial(5000.0, 0)


def test_floor_for_trial_is_the_seeded_generated_floor():
    a, b = bench_floor.floor_for_trial(100, 3), bench_floor.floor_for_trial(100, 3)
    assert a.area_m2 == pytest.approx(100.0, rel=0.05) and len(a.spots) >= 3
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.start.position, b.start.position)
    c = bench_floor.floor_for_trial(100, 4)
    assert len(c.points) != len(a.points) or not np.array_equal(c.points, a.points)
    # every spot lies inside the area, and the robot starts on reachable floor
    lo, hi = np.asarray(a.area[0]), np.asarray(a.area[1])
    assert all(np.all((p >= lo - 1e-9) & (p <= hi)) for _, p in a.spots)
    world = bench_floor.FloorWorld(
        a, a.spots[0][1] + [0, 0, 0.051], a.spots[0][0], np.random.default_rng(0)
    )
    cell, inside = world.region.cell_of(a.start.position[None])
    assert inside[0] and world.region.reachable[tuple(cell[0])]


def explore_agent(floor: bench_floor.Floor, seed: int = 0) -> FrontierSearch:
    cfg = replace(hier.config(seed), area_box=floor.area, planner=PlannerConfig(kind="frontier"))
    return FrontierSearch(cfg, None, floor.start, explore=True)


def test_explore_knows_only_what_it_saw_and_explores_a_closed_room_completely():
    floor = make_floor(4.0, 4.0)
    world = bench_floor.FloorWorld(
        floor, np.array([9.0, 9.0, 0.05]), "nowhere", np.random.default_rng(0)
    )
    agent = explore_agent(floor)
    assert agent.known_m2 < 1.0  # the robot's footprint: nothing else is known
    known = []
    pose = floor.start
    agent.update(Observation(pose, [], world.frame_points(pose)))
    for _ in range(3000):
        if agent.exhausted:
            break
        try:
            action = agent.plan()
        except RuntimeError:
            break
        pose = action.viewpoint
        agent.update(Observation(pose, [], world.frame_points(pose), action_id=action.action_id))
        known.append(agent.known_m2)
    assert agent.exhausted
    # the known floor grew as the robot observed, to at least about the real reachable floor
    # (a little more: wall parts no frame showed do not keep the robot away), inside the room
    real = world.region.reachable.sum() * 0.09
    assert known[0] < 0.5 * known[-1] and 0.9 * real <= known[-1] <= 16.0
    # every cell the robot can really reach was seen, and every move went to real free floor
    unseen = world.region.reachable & ~agent.seen
    assert not unseen.any(), f"reachable cells never seen: {np.argwhere(unseen)[:5]}"
    cells, inside = world.region.cell_of(np.array([a[:3] for a in agent.view_graph_positions()]))
    assert inside.all() and world.region.reachable[tuple(cells.T)].all()


def test_explore_finds_a_cat_in_the_other_room_and_is_deterministic():
    runs = []
    for _ in range(2):
        world = two_room_world(2)
        agent = explore_agent(world.floor, 2)
        runs.append(bench_floor.search(world, agent, budget=600.0, poses=True))
    a, b = runs
    assert a["success"], a
    assert a["poses"] == b["poses"] and a["length_m"] == b["length_m"]


def test_bench_floor_explore_runs_frontier():
    result = bench_floor.run([50.0], ["frontier"], "explore", trials=1, seed=0, max_steps=20)
    (row,) = result["rows"]
    assert (row["map"], row["planner"]) == ("explore", "frontier")
    assert result["per_trial"][0]["error"] is None
    with pytest.raises(ValueError, match="--map: expected one of"):
        bench_floor.run([50.0], ["pouct", "frontier"], "guess", trials=1)


def test_speed_ratio_counts_a_miss_as_the_budget():
    rows = bench_floor.summarise(
        [
            {
                "area_m2": 100.0,
                "planner": p,
                "map": "prior",
                "success": ok,
                "total_s": t,
                "length_m": 0.0,
                "planning_s": 0.0,
                "area_covered_m2": 0.0,
                "wall_s": 0.0,
            }
            for p, ok, t in (
                ("pouct", True, 100.0),
                ("pouct", True, 200.0),
                ("frontier", True, 100.0),
                ("frontier", False, 50.0),  # gave up early: counts as 600 s
            )
        ]
    )
    assert [r["success_rate"] for r in rows] == [1.0, 0.5]
    assert bench_floor.speed_ratios(rows) == {100.0: pytest.approx((100 + 600) / 2 / 150)}
