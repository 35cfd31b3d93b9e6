"""Explore mode (nothing known beyond the area's bounds and what the robot has seen): the known
floor, the hierarchical POUCT search growing its region and keeping belief over unseen space,
a seeded search across two rooms, and its selection from a mission."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from test_frontier import make_floor

from genmos.agent import MoveAction, Observation, RegionRequest
from genmos.bench import floor as bench_floor
from genmos.bench import hier
from genmos.geometry import yaw_pitch_pose
from genmos.global2d.hierarchy import GRAPH_REGROWTH, HierarchicalSearch
from genmos.global2d.known_floor import KEEP_VOXEL, KnownFloor
from genmos.global2d.region2d import SearchRegion2D

FIXTURES = Path(__file__).parent / "fixtures" / "missions"


def two_rooms(seed: int = 0):
    """The 8 x 4 m two-room floor of test_frontier (a wall at x = 4 with a 1 m door), the cat
    on the far room's floor."""
    floor = make_floor(8.0, 4.0, door_x=4.0)
    world = bench_floor.FloorWorld(
        floor, np.array([6.5, 3.0, 0.051]), "far room", np.random.default_rng(seed)
    )
    return floor, world


def fast_config(seed: int, area, sims: int = 200):
    """``bench hier``'s configuration with fewer simulations (a test's time)."""
    cfg = replace(hier.config(seed), area_box=area)
    local = replace(cfg.local, planner=cfg.local.planner.model_copy(update={"num_sims": sims}))
    return replace(cfg, local=local, planner=cfg.planner.model_copy(update={"num_sims": sims}))


def test_known_floor_keeps_each_voxel_once_and_marks_what_blocks_the_view():
    cfg = hier.config(0)
    area = ((0.0, 0.0, 0.0), (4.0, 4.0, 1.5))
    grid = SearchRegion2D.from_point_cloud(np.zeros((0, 3)), (1, 1), cfg.cell_size, area)
    known = KnownFloor(cfg, area, grid)
    rng = np.random.default_rng(0)
    wall = np.column_stack([np.full(200, 2.01), rng.uniform(0, 4, 200), rng.uniform(0, 1.2, 200)])
    new = known.add_points(wall)
    assert known.dirty and 0 < len(new) <= len(wall)
    # one point per voxel of 0.05 m (heights in the obstacle and occlusion bands: 0.1-1.3 m)
    keys = {tuple(k) for k in np.round(wall[(wall[:, 2] >= 0.1) & (wall[:, 2] <= 1.3)] / 0.05)}
    assert len(known.points) == len(new) == len(keys)
    np.testing.assert_allclose(
        np.sort(np.round(known.points / KEEP_VOXEL), 0), np.sort(list(keys), 0)
    )
    # the same points again bring nothing new
    known.dirty = False
    assert len(known.add_points(wall)) == 0 and not known.dirty
    # the occluders are the cells of the points in the occlusion band (0.8-1.3 m): column x = 2.01
    cells = np.argwhere(known.occluders)
    assert set(cells[:, 0]) == {int(2.01 // cfg.cell_size)}
    # the known region: only floor seen or stood on, connected to the robot
    seen = np.zeros(grid.shape, bool)
    seen[:3, :3] = True
    region = known.region(seen, np.array([0.4, 0.4]))
    assert region.shape == grid.shape and region.reachable.any()
    assert not (region.reachable & ~seen).any()


def test_explore_pouct_starts_knowing_nothing_and_keeps_belief_over_unseen_space():
    floor, world = two_rooms()
    agent = HierarchicalSearch(fast_config(0, floor.area), None, floor.start, explore=True)
    # the region of record is the area's whole grid; the robot may go only where it stood
    assert agent.region.shape == world.region.shape
    assert agent.region.reachable.sum() <= 9 and agent.known_cells().sum() <= 9
    assert not agent.map_occ.dense(0).any()  # nor any 3D map
    # the belief covers the whole area, the unseen included
    p = agent.beliefs2d["cat"].prob
    assert p.sum() == pytest.approx(1.0) and (p > 0).all()
    # the first frame's points grow what is known; the region follows at the next plan
    pose = floor.start
    agent.update(Observation(pose, [], world.frame_points(pose)))
    assert agent.known.dirty and len(agent.known.points) > 0
    assert agent.map_occ.dense(0).any()
    action = agent.plan()
    assert agent.graph_samples == 1
    known = agent.known_cells()
    assert agent.region.reachable.sum() > 9 and not (agent.region.reachable & ~known).any()
    # the graph's nodes lie on the known, truly free floor
    cells, inside = agent.region.cell_of(agent._graph.positions)
    assert inside.all() and agent.region.reachable[tuple(cells.T)].all()
    assert world.region.reachable[tuple(cells.T)].all()
    # what was seen lost belief; the unseen rest of the area holds most of it
    p = agent.beliefs2d["cat"].prob
    assert p[~known].sum() > 0.8 and (p[~known] > 0).all()
    # a move's frame grows the region again; the graph is sampled again once the known floor
    # grew by GRAPH_REGROWTH since it was, or a node left the reachable floor
    assert isinstance(action, MoveAction | RegionRequest)
    pose = yaw_pitch_pose([0.8, 0.8, 1.0], np.pi / 2, np.radians(20))  # a frame facing north
    agent.update(Observation(pose, [], world.frame_points(pose)))
    graph, known0 = agent._graph, agent._graph_known
    agent._refresh_known_region()
    reach = int(agent.region.reachable.sum())
    assert reach > known0
    if reach >= (1 + GRAPH_REGROWTH) * known0:
        assert agent._graph is None and agent._graph_known == reach
    agent._graph, agent._graph_known = graph, reach  # as if sampled on this region
    agent.known.dirty = True
    agent._refresh_known_region()
    assert agent._graph is graph  # nothing grew, every node still reachable
    agent._graph_known = int(reach / (1 + GRAPH_REGROWTH)) - 1
    agent._refresh_known_region()
    assert agent._graph is None and agent._graph_known == reach
    agent._graph = None
    agent._context()  # a fresh graph, on the grown known floor
    assert agent._graph is not graph and agent.graph_samples == 2


@pytest.mark.slow
def test_explore_pouct_finds_a_cat_in_the_other_room():
    floor, world = two_rooms(0)
    cfg = replace(fast_config(0, floor.area, sims=100), local_max_steps=8)
    agent = HierarchicalSearch(cfg, None, floor.start, explore=True)
    # a budget no loaded machine's planning time reaches: the test is of finding, not speed
    result = bench_floor.search(world, agent, budget=5000.0, poses=True)
    assert result["success"], result
    assert result["outcome"] == "found"
    # it went through the door: some camera position lies in the far room
    assert max(p[0] for p in result["poses"]) > 4.0
    # it knows the floor it went over, and not the floor it never saw
    assert agent.known_cells().sum() < world.region.reachable.size
    # time is the robot's plus planning and updates
    assert agent.elapsed_s == pytest.approx(agent.robot_s + agent.planning_s + agent.update_s)


def test_bench_floor_runs_pouct_in_explore_mode():
    row = bench_floor.run_trial(50.0, "pouct", "explore", 0, max_steps=4)
    assert (row["planner"], row["map"]) == ("pouct", "explore")
    assert row["steps"] <= 4 and row["total_s"] > 0
    with pytest.raises(ValueError, match="--map: expected one of"):
        bench_floor.check_map("bogus")


def test_a_mission_selects_explore_with_area_point_cloud():
    from genmos import factory
    from genmos.global2d.frontier import FrontierSearch
    from genmos.mission.schema import load_mission

    m = load_mission(FIXTURES / "valid_explore.yaml")
    assert m.area.point_cloud == "explore" and m.search.mode == "hierarchical"
    floor = make_floor(8.0, 4.0, door_x=4.0)
    sections = {
        "targets": [{"id": "cat", "size": [0.1, 0.1, 0.1]}],
        "area": {"bounds": {"min": [0, 0, 0], "max": [8, 4, 1.5]}, "point_cloud": "explore"},
        "search": {"mode": "hierarchical"},
    }
    spec = factory.agent_spec(sections)
    agent = factory.agent_for(spec, factory.local_config(spec), None, floor.start)
    assert isinstance(agent, HierarchicalSearch) and agent.explore
    sections["search"]["hierarchical"] = {"planner": {"kind": "frontier"}}
    spec = factory.agent_spec(sections)
    agent = factory.agent_for(spec, factory.local_config(spec), None, floor.start)
    assert isinstance(agent, FrontierSearch) and agent.explore
    # a prior map is still the default
    del sections["area"]["point_cloud"]
    spec = factory.agent_spec(sections)
    agent = factory.agent_for(spec, factory.local_config(spec), floor.points, floor.start)
    assert not agent.explore


def test_a_frame_depth_image_gives_its_points():
    from genmos.geometry import yaw_pitch_pose
    from genmos.mission.clouds import from_frame
    from genmos.plugins.interfaces import CameraFrame

    pose = yaw_pitch_pose([1.0, 2.0, 1.0], 0.0, 0.0)  # looking along +x, level
    k = np.array([[50.0, 0, 32], [0, 50.0, 24], [0, 0, 1]])
    depth = np.full((48, 64), 2.0, np.float32)
    depth[:4] = np.nan  # no return
    points = from_frame(CameraFrame(None, depth, k, pose))
    assert len(points) > 10
    np.testing.assert_allclose(points[:, 0], 3.0, atol=0.03)  # 2 m ahead
    assert from_frame(CameraFrame(None, None, k, pose)) is None


def test_explore_region_is_taken_from_the_floor_nearest_a_camera_over_furniture():
    # a local view may hold the camera over a table: the known floor is still the room's, taken
    # from the reachable cell nearest the camera, and never an empty region
    floor, world = two_rooms()
    agent = HierarchicalSearch(fast_config(0, floor.area), None, floor.start, explore=True)
    for yaw in np.radians([0, 90, 180, 270]):
        pose = yaw_pitch_pose([0.8, 0.8, 1.0], yaw, np.radians(20))
        agent.update(Observation(pose, [], world.frame_points(pose)))
    agent._refresh_known_region()
    before = agent.region.reachable.copy()
    assert before.sum() > 20
    over_table = yaw_pitch_pose([1.4, 2.6, 1.0], 0.0, np.radians(50))
    agent.camera_pose = over_table
    agent.update(Observation(over_table, [], world.frame_points(over_table)))
    anchor = agent._floor_anchor()
    a_cell, _ = agent.region.cell_of(anchor[None])
    assert agent.region.reachable[tuple(a_cell[0])]
    agent._refresh_known_region()
    assert agent.region.reachable.sum() >= 0.9 * before.sum()
    # a known region without a reachable cell is not taken: the region stays as it was
    kept = agent.region
    empty = replace(kept, reachable=np.zeros_like(kept.reachable))
    agent.known.region = lambda seen, xy: empty
    agent._refresh_known_region()
    assert agent.region is kept and agent.region.reachable.any()
