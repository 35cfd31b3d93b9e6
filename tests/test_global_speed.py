"""The fast paths of a global plan give the old numbers: box masses from a summed-area table
against per-box sums, box centres against the brute-force search; the tiled lobby's rooms are
joined by their doors."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from genmos.agent import FindAction, MoveAction, Observation
from genmos.geometry import yaw_pitch_pose
from genmos.global2d.region2d import SearchRegion2D
from genmos.global2d.views2d import BoxMass, best_box_center, local_box_cells, local_box_center
from genmos.local3d.config import TargetSpec


def brute_best_box_center(robot_xy, extent, region, mass, area_lo, area_hi, margin=0.3):
    """The search as it was: every candidate box's mass summed over all cells."""
    robot = np.asarray(robot_xy, float)[:2]
    reach = max(extent / 2 - margin, 0.0)
    offsets = np.arange(-reach, reach + 1e-9, region.cell_size)
    offsets = np.unique(np.concatenate([offsets, -offsets, [0.0]]))
    cand = robot + np.stack(np.meshgrid(offsets, offsets, indexing="ij"), -1).reshape(-1, 2)
    cand = np.array([local_box_center(c, extent, area_lo, area_hi) for c in cand])
    centers = region.centers()
    inside = np.all(np.abs(centers[None, :, :] - cand[:, None, :]) <= extent / 2, axis=2)
    held = inside.astype(float) @ np.asarray(mass, float).ravel()
    dist = np.linalg.norm(cand - robot, axis=1)
    return cand[np.lexsort((dist, -np.round(held, 12)))[0]]


def region_of(nx: int, ny: int, cell: float, origin=(0.0, 0.0)) -> SearchRegion2D:
    return SearchRegion2D.from_occupancy_grid(
        np.zeros((nx, ny), bool), origin, cell, (origin[0] + cell / 2, origin[1] + cell / 2)
    )


@settings(max_examples=60, deadline=None)
@given(
    nx=st.integers(1, 25),
    ny=st.integers(1, 25),
    cell=st.sampled_from([0.1, 0.25, 0.3]),
    extent=st.floats(0.2, 4.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_box_mass_is_the_sum_over_the_box_cells(nx, ny, cell, extent, seed):
    rng = np.random.default_rng(seed)
    region = region_of(nx, ny, cell, origin=(-1.3, 0.7))
    mass = rng.random(nx * ny) * (rng.random(nx * ny) < 0.5)
    lo, hi = region.origin, region.origin + np.array([nx, ny]) * cell
    # box centres anywhere, on cell centres (the boundary case) and off the area
    centers = np.concatenate(
        [
            rng.uniform(lo - extent, hi + extent, (20, 2)),
            region.centers()[rng.integers(nx * ny, size=10)],
            region.centers()[rng.integers(nx * ny, size=5)] + extent / 2,
        ]
    )
    got = BoxMass(region, mass, extent).held(centers)
    want = [mass[local_box_cells(region, c, extent).ravel()].sum() for c in centers]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(4, 30),
    extent=st.sampled_from([1.6, 3.2]),
    prior=st.sampled_from(["random", "uniform", "corner", "sparse"]),
    seed=st.integers(0, 2**31 - 1),
)
def test_best_box_center_matches_the_brute_force_search(n, extent, prior, seed):
    rng = np.random.default_rng(seed)
    region = region_of(n, n, 0.25)
    side = n * 0.25
    if prior == "uniform":  # ties everywhere: the nearest box must win, as before
        mass = np.full(n * n, 1.0 / (n * n))
    elif prior == "corner":
        mass = np.all(region.centers() > side * 0.8, axis=1).astype(float)
    elif prior == "sparse":
        mass = (rng.random(n * n) < 0.05).astype(float)
    else:
        mass = rng.random(n * n)
        mass /= mass.sum()
    for robot in rng.uniform(0, side, (4, 2)):
        fast = best_box_center(robot, extent, region, mass, (0, 0), (side, side), margin=0.3)
        slow = brute_best_box_center(robot, extent, region, mass, (0, 0), (side, side))
        np.testing.assert_array_equal(fast, slow)


def test_one_box_mass_serves_many_calls():
    region = region_of(20, 20, 0.25)
    mass = np.random.default_rng(3).random(400)
    table = BoxMass(region, mass, 3.2)
    for robot in ((1.0, 1.0), (4.0, 2.5), (2.5, 4.9)):
        shared = best_box_center(robot, 3.2, region, mass, (0, 0), (5, 5), box_mass=table)
        np.testing.assert_array_equal(
            shared, brute_best_box_center(robot, 3.2, region, mass, (0, 0), (5, 5))
        )


def test_coverage_dropped_is_relative_to_the_coverage_when_sampled():
    from genmos.global2d.graph2d import coverage_dropped

    assert not coverage_dropped(0.1, 0.12, 0.4)  # a big area: 0.1 of the belief, as sampled
    assert coverage_dropped(0.04, 0.12, 0.4)  # ...less than 0.4 of what it was
    assert coverage_dropped(0.39, 1.0, 0.4) and not coverage_dropped(0.41, 1.0, 0.4)  # as before
    assert coverage_dropped(0.0, 0.0, 0.4)  # seeing none of the belief: a fresh graph may


@pytest.fixture(scope="module")
def tiled_search():
    from genmos.bench import hier
    from genmos.bench.globalplan import tiled_lobby
    from genmos.global2d.hierarchy import HierarchicalSearch

    points, area = tiled_lobby(2, 0.05)
    pose = yaw_pitch_pose([2.8, 0.45, 1.0], np.radians(90), np.radians(20))
    # Stays priced out, so that every plan is a global one; a uniform prior and 3 nodes: in
    # 100 m^2 their views and Stay boxes cover less than resample_threshold of the belief
    cfg = hier.config(0)
    cfg = replace(
        cfg,
        targets=(TargetSpec("cat", (0.1,) * 3),),
        area_box=area,
        stay_cost=1e6,
        graph=cfg.graph.model_copy(update={"num_nodes": 3}),
    )
    hs = HierarchicalSearch(cfg, points, pose)
    hs.update(Observation(pose, []))
    return hs


def global_step(hs) -> None:
    """One global plan (a move or a find, never a Stay) and its empty observation."""
    action = hs.plan()
    assert isinstance(action, (MoveAction, FindAction)) and hs.last_stats["level"] == "global"
    pose = action.viewpoint if isinstance(action, MoveAction) else hs.camera_pose
    hs.update(Observation(pose, [], action_id=action.action_id, elapsed_s=1.0))


def test_the_graph_is_kept_while_its_coverage_holds(tiled_search):
    hs = tiled_search
    for _ in range(3):
        global_step(hs)
    assert hs.graph_samples == 1
    # the old absolute test (coverage < resample_threshold) resampled at each plan
    assert hs._graph_coverage < hs.config.graph.resample_threshold
    hs._graph_coverage = 1.0  # as if the graph had covered everything: now it has dropped
    global_step(hs)
    assert hs.graph_samples == 2


def test_tiled_lobby_rooms_are_joined_by_their_doors():
    from genmos.bench.globalplan import tiled_lobby

    points, area = tiled_lobby(2, 0.05)
    assert np.allclose(area[1][:2], (10.0, 10.0))
    region = SearchRegion2D.from_point_cloud(points, (2.8, 0.45), 0.3, area)
    # the robot's room and the three others are all reachable (through 1 m doors)
    for room in ((2.8, 2.5), (7.8, 2.5), (2.8, 7.5), (7.8, 7.5)):
        cell, inside = region.cell_of(np.array([room]))
        assert inside[0] and region.reachable[tuple(cell[0])], room
    # and the walls between them are there (a cell on a wall, off the door, is not reachable)
    cell, _ = region.cell_of(np.array([[5.0, 1.0]]))
    assert not region.reachable[tuple(cell[0])]


def test_views_from_kept_node_views_are_the_views_built_afresh():
    from test_global2d_graph import wall_room_graph

    from genmos.global2d.views2d import build_views_2d, node_views_2d

    _, region, g = wall_room_graph(num_nodes=6, seed=2)
    pitches = (np.radians(20), np.radians(45))
    nodes = node_views_2d(g, region, 50.0, 2.0, 0.2, 1.0, pitches)
    rng = np.random.default_rng(0)
    for xy, yaw in zip(rng.uniform(0.3, 2.5, (3, 2)), rng.uniform(-np.pi, np.pi, 3)):
        pose = yaw_pitch_pose([xy[0], xy[1], 1.0], yaw, np.radians(20))
        args = (g, region, pose, 50.0, 2.0, 0.2, 1.0, pitches)
        centers = rng.uniform(0, 3, (len(g), 2))
        fresh = build_views_2d(*args, local_extent=1.5, box_centers=centers)
        kept = build_views_2d(*args, local_extent=1.5, box_centers=centers, nodes=nodes)
        for field in ("yaws", "node_of", "directions", "visible", "best_view", "local"):
            np.testing.assert_array_equal(getattr(kept, field), getattr(fresh, field))
        assert kept.rows == fresh.rows and kept.local_rows == fresh.local_rows
        for a, b in zip(kept.poses, fresh.poses):
            np.testing.assert_array_equal(a.position, b.position)
            np.testing.assert_array_equal(a.rotation, b.rotation)


def test_tiled_lobby_refuses_a_size_below_one_room():
    from genmos.bench.globalplan import tiled_lobby_boxes

    with pytest.raises(ValueError, match="rooms per side"):
        tiled_lobby_boxes(0)


def test_bench_global_refuses_bad_sides(capsys):
    from genmos.cli import main

    assert main(["bench", "global", "--sides", "0"]) == 2
    assert "--sides" in capsys.readouterr().out
