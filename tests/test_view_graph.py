"""View-position graph (paper IV-C): where the nodes may be, how they are joined, resampling.

The properties are checked against independent computations (distances to obstacle voxel
centres, breadth-first search over the adjacency lists, brute-force coverage) rather than
against the module's own helpers.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest

from genmos.local3d.config import ViewGraphConfig
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.prior import region_belief, region_mask
from genmos.local3d.view_graph import ViewGraph, connect, coverage, free_space, sample_view_graph
from genmos.scene import boxes_points, shelf, table

GRID = VoxelGrid((0.0, 0.0, 0.0), 0.1, 32)  # a 3.2 m cube of 0.1 m voxels
ROBOT = np.array([0.45, 0.45, 1.0])
CONFIG = ViewGraphConfig(inflation=0.2, height_range=(0.3, 1.2))


@pytest.fixture(scope="module")
def occupancy() -> OccupancyOctree:
    occ = OccupancyOctree(GRID)
    boxes = table(1.6, 1.4, 1.2, 0.8, 0.75) + shelf(2.6, 2.6, 0.8, 0.4, 1.6)
    occ.add_points(boxes_points(boxes, spacing=0.04))
    assert occ.count() > 100
    return occ


@pytest.fixture(scope="module")
def uniform(occupancy):
    return [region_belief(region_mask(GRID))]


def bfs_reachable(neighbors: list[tuple[int, ...]]) -> set[int]:
    seen, todo = {0}, deque([0])
    while todo:
        i = todo.popleft()
        for j in neighbors[i]:
            if j not in seen:
                seen.add(j)
                todo.append(j)
    return seen


def min_obstacle_distance(points: np.ndarray, occupancy: OccupancyOctree) -> np.ndarray:
    """Distance from each point's voxel centre to the nearest occupied voxel centre."""
    coords, inside = GRID.to_voxel(points)
    assert inside.all()
    centers = GRID.center(coords)
    occ = GRID.center(occupancy.occupied_voxels())
    return np.sqrt(((centers[:, None, :] - occ[None, :, :]) ** 2).sum(axis=2)).min(axis=1)


def check_structure(graph: ViewGraph, degree: tuple[int, int]) -> None:
    """Symmetric adjacency without self loops, connected, degrees within bounds when possible."""
    k = len(graph)
    for i, ns in enumerate(graph.neighbors):
        assert i not in ns, f"node {i} is its own neighbour"
        assert len(set(ns)) == len(ns)
        for j in ns:
            assert i in graph.neighbors[j], f"edge {i}-{j} is one-way"
    assert bfs_reachable(graph.neighbors) == set(range(k)), "the graph must be connected"
    assert graph.is_connected()
    deg = np.array([len(ns) for ns in graph.neighbors])
    lo, hi = degree
    assert deg.max() <= hi, f"degrees {deg.tolist()} exceed {hi}"
    for i in range(k):
        if deg[i] < lo:  # only allowed when every node it is not joined to is already full
            others = [j for j in range(k) if j != i and j not in graph.neighbors[i]]
            assert all(deg[j] >= hi for j in others), (
                f"node {i} has degree {deg[i]} < {lo} needlessly"
            )
    # path lengths: symmetric, zero on the diagonal, never shorter than the straight line
    pl = graph.path_length
    dist = np.linalg.norm(graph.positions[:, None] - graph.positions[None], axis=2)
    assert np.allclose(pl, pl.T) and np.allclose(np.diag(pl), 0.0)
    assert np.all(pl >= dist - 1e-9)
    for i, j in graph.edges:  # an edge costs its length, or double through an obstacle
        assert pl[i, j] <= 2 * dist[i, j] + 1e-9


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sampled_graph_respects_free_space_band_and_separation(seed, occupancy, uniform):
    graph = sample_view_graph(GRID, occupancy, uniform, ROBOT, CONFIG, np.random.default_rng(seed))
    assert len(graph) == CONFIG.num_nodes, "a 3.2 m room has room for 10 nodes 0.75 m apart"
    assert np.array_equal(graph.positions[0], ROBOT), "node 0 is the robot's position"
    nodes = graph.positions[1:]
    assert np.all((nodes[:, 2] >= 0.3) & (nodes[:, 2] <= 1.2)), "nodes must lie in the height band"
    assert GRID.contains(nodes).all()
    assert np.all(min_obstacle_distance(nodes, occupancy) > CONFIG.inflation - 1e-9), (
        "inside the inflated obstacles"
    )
    dist = np.linalg.norm(graph.positions[:, None] - graph.positions[None], axis=2)
    assert dist[np.triu_indices(len(graph), 1)].min() >= CONFIG.min_separation
    check_structure(graph, CONFIG.degree)


def test_nodes_stay_in_the_region_footprint_and_the_reachable_set(occupancy, uniform):
    box = ((0.2, 0.2, 0.0), (2.0, 3.0, 3.2))
    mask = region_mask(GRID, box)
    cfg = ViewGraphConfig(inflation=0.1, min_separation=0.5)
    graph = sample_view_graph(
        GRID,
        occupancy,
        [region_belief(mask)],
        ROBOT,
        cfg,
        np.random.default_rng(3),
        region_mask=mask,
    )
    nodes = graph.positions[1:]
    assert len(nodes) >= 5
    coords, _ = GRID.to_voxel(nodes)
    assert mask.any(axis=2)[coords[:, 0], coords[:, 1]].all(), (
        "a node outside the region's footprint"
    )

    def west(points: np.ndarray) -> np.ndarray:
        return points[:, 0] < 1.0

    graph = sample_view_graph(
        GRID, occupancy, uniform, ROBOT, cfg, np.random.default_rng(3), reachable=west
    )
    assert len(graph) >= 3 and np.all(graph.positions[1:, 0] < 1.0)
    check_structure(graph, cfg.degree)


def test_nodes_go_where_the_belief_is(occupancy):
    """Scoring: with all the mass in one corner, the best node is near that corner."""
    mask = region_mask(GRID)
    belief = region_belief(mask)
    corner = np.array([[28, 28, 5]])
    belief.set_values(0, corner, 1e9)
    peak = GRID.center(corner)[0]
    cfg = ViewGraphConfig(inflation=0.1, score_radius=1.0)
    graph = sample_view_graph(GRID, occupancy, [belief], ROBOT, cfg, np.random.default_rng(0))
    assert np.linalg.norm(graph.positions[1] - peak) <= cfg.score_radius + GRID.voxel_size(2)
    assert np.linalg.norm(ROBOT - peak) > 3.0  # the robot itself is far from it


def test_same_seed_same_graph_and_resampling_draws_fresh_candidates(occupancy, uniform):
    a = sample_view_graph(GRID, occupancy, uniform, ROBOT, CONFIG, np.random.default_rng(11))
    b = sample_view_graph(GRID, occupancy, uniform, ROBOT, CONFIG, np.random.default_rng(11))
    assert np.array_equal(a.positions, b.positions) and a.neighbors == b.neighbors
    rng = np.random.default_rng(11)
    first = sample_view_graph(GRID, occupancy, uniform, ROBOT, CONFIG, rng)
    second = sample_view_graph(GRID, occupancy, uniform, ROBOT, CONFIG, rng)  # same generator again
    assert np.array_equal(first.positions, a.positions)
    assert not np.any(
        np.all(np.isclose(second.positions[1:, None], first.positions[None, 1:]), axis=2)
    ), "a resample must not reuse the previous candidates"


def test_height_band_outside_the_octree_is_refused(occupancy, uniform):
    cfg = ViewGraphConfig(height_range=(3.5, 4.0))
    with pytest.raises(ValueError, match="height_range"):
        sample_view_graph(GRID, occupancy, uniform, ROBOT, cfg, np.random.default_rng(0))


def test_free_space_inflates_by_whole_voxels():
    occ = OccupancyOctree(GRID)
    occ.add_voxels(np.array([[10, 10, 10]]))
    free = free_space(GRID, occ, inflation=0.2)
    coords = np.argwhere(np.ones((32,) * 3, bool))
    d = np.linalg.norm(coords - 10, axis=1).reshape((32,) * 3)
    assert np.array_equal(~free, d <= 2 + 1e-9)
    assert np.array_equal(free_space(GRID, occ, inflation=0.0), ~occ.dense(0))


def test_connect_joins_far_clusters_and_bounds_degrees():
    rng = np.random.default_rng(5)
    left = rng.normal([0.5, 0.5, 1.0], 0.1, (6, 3))
    right = rng.normal([5.0, 5.0, 1.0], 0.1, (6, 3))
    graph = connect(np.vstack([left, right]), (2, 3))
    check_structure(graph, (2, 3))
    # a star: the MST alone already gives the centre many edges, the extra ones must not
    angles = np.linspace(0, 2 * np.pi, 4, endpoint=False)
    star = np.vstack([[0, 0, 1], np.c_[np.cos(angles), np.sin(angles), np.ones(4)]])
    graph = connect(star, (1, 4))
    assert sorted(graph.neighbors[0]) == [1, 2, 3, 4]
    assert all(graph.neighbors[i] == (0,) for i in range(1, 5))
    assert connect(star[:1], (3, 5)).neighbors == [()]


def test_edges_through_obstacles_cost_double():
    occ = OccupancyOctree(GRID)
    wall = np.argwhere(np.ones((1, 32, 32), bool)) + [16, 0, 0]  # a full wall at x = 1.6 m
    occ.add_voxels(wall)
    a, b = np.array([1.0, 1.0, 1.0]), np.array([2.2, 1.0, 1.0])
    free = free_space(GRID, occ, 0.0)
    graph = connect(np.array([a, b]), (1, 1), occ, free)
    assert graph.path_length[0, 1] == pytest.approx(2 * 1.2)
    c = np.array([1.0, 2.0, 1.0])  # same side as a: a-c is free
    graph = connect(np.array([a, b, c]), (2, 2), occ, free)
    assert graph.path_length[0, 2] == pytest.approx(1.0)


def test_coverage_counts_the_mass_within_reach_of_a_node():
    grid = VoxelGrid((0.0, 0.0, 0.0), 0.1, 16)
    level = 2  # 4^3 cells of 0.4 m
    mass = np.zeros((4, 4, 4))
    mass[0, 0, 0] = 3.0  # centre (0.2, 0.2, 0.2)
    mass[3, 3, 3] = 1.0  # centre (1.4, 1.4, 1.4)
    near_first = np.array([[0.3, 0.2, 0.2]])
    assert coverage(near_first, grid, mass, level, radius=0.5) == pytest.approx(0.75)
    both = np.array([[0.3, 0.2, 0.2], [1.4, 1.3, 1.4]])
    assert coverage(both, grid, mass, level, radius=0.5) == pytest.approx(1.0)
    assert coverage(np.array([[0.8, 0.8, 0.8]]), grid, mass, level, radius=0.5) == 0.0


def test_degree_cap_holds_even_where_the_minimum_spanning_tree_breaks_it():
    """Six neighbours around a centre: the MST is a star of degree 6; with a cap of 3 the tree
    must route the other three through the outer nodes (a capped tree exists for any cap >= 2)."""
    axes = np.vstack([np.eye(3), -np.eye(3)])
    plus = np.vstack([[0.0, 0.0, 0.0], axes]) + [1.0, 1.0, 1.0]
    graph = connect(plus, (1, 3))
    check_structure(graph, (1, 3))
    assert len(graph.neighbors[0]) == 3
    graph = connect(plus, (2, 2))  # a path (closed into a ring by the degree-2 floor)
    check_structure(graph, (2, 2))
    assert all(len(ns) == 2 for ns in graph.neighbors)
    # sampled graphs with a tight cap (the MST of 20 nodes often has a node of degree 4)
    occ = OccupancyOctree(GRID)
    belief = [region_belief(region_mask(GRID))]
    cfg = ViewGraphConfig(num_nodes=20, min_separation=0.4, degree=(2, 3))
    for seed in range(8):
        graph = sample_view_graph(GRID, occ, belief, ROBOT, cfg, np.random.default_rng(seed))
        assert len(graph) == 20
        check_structure(graph, cfg.degree)


def test_a_cap_below_two_keeps_the_graph_connected():
    line = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]])
    graph = connect(line, (1, 1))
    assert bfs_reachable(graph.neighbors) == {0, 1, 2, 3} and graph.is_connected()


def test_coincident_nodes_stay_connected():
    graph = connect(np.array([[0.5, 0.5, 1.0], [0.5, 0.5, 1.0], [1.5, 0.5, 1.0]]), (1, 2))
    assert graph.is_connected()
    assert graph.path_length[0, 1] == pytest.approx(0.0, abs=1e-9)


def test_visible_scoring_puts_the_best_node_where_it_sees_over_the_shelf(occupancy):
    """All the mass on the shelf top (1.6 m): a node scored by what it has in line of sight must
    be above the top board; scored by mass around it, a low node beside the shelf ranks as high."""
    mask = region_mask(GRID)
    top = occupancy.occupied_voxels()
    top = top[top[:, 2] == top[:, 2].max()] + [0, 0, 1]  # the voxels just above the shelf's top
    assert GRID.center(top)[:, 2].min() > 1.6
    belief = region_belief(mask)
    belief.set_values(0, top, 1e7)
    cfg = ViewGraphConfig(inflation=0.1, height_range=(0.3, 2.2), score_radius=1.5)
    graph = sample_view_graph(GRID, occupancy, [belief], ROBOT, cfg, np.random.default_rng(3))
    assert graph.positions[1][2] > 1.6
    near = ViewGraphConfig(inflation=0.1, height_range=(0.3, 2.2), score_by="near")
    rng = np.random.default_rng(3)
    low = sample_view_graph(GRID, occupancy, [belief], ROBOT, near, rng)
    assert np.any(low.positions[1:, 2] < 1.6)  # the paper's rule keeps low nodes near the top
    with pytest.raises(ValueError, match="score_by"):
        bad = ViewGraphConfig(score_by="closest")
        sample_view_graph(GRID, occupancy, [belief], ROBOT, bad, np.random.default_rng(0))


def _low_belief():
    """All the mass on the floor in a corner: low candidates see it best."""
    belief = region_belief(region_mask(GRID))
    belief.set_values(0, np.array([[x, y, 0] for x in range(24, 31) for y in range(24, 31)]), 1e9)
    return [belief]


@pytest.mark.parametrize("wanted", [4, 7, 9])
def test_high_nodes_keeps_that_many_nodes_at_the_height(occupancy, wanted):
    """view_graph.high_nodes: at least that many nodes at or above high_min_height, where the
    nodes as scored (low ones see the floor mass) have fewer; the others are today's picks."""
    low = ROBOT * [1, 1, 0.4]  # the robot itself below the height
    plain = sample_view_graph(GRID, occupancy, _low_belief(), low, CONFIG, np.random.default_rng(3))
    cfg = CONFIG.model_copy(update={"high_nodes": wanted, "high_min_height": 0.9})
    graph = sample_view_graph(GRID, occupancy, _low_belief(), low, cfg, np.random.default_rng(3))
    assert (plain.positions[:, 2] >= 0.9).sum() < wanted  # the lever has work to do
    assert (graph.positions[:, 2] >= 0.9).sum() >= wanted
    assert len(graph) == len(plain)
    kept = len(graph) - wanted  # the first picks are the scored ones, in the same order
    np.testing.assert_array_equal(graph.positions[:kept], plain.positions[:kept])
    check_structure(graph, cfg.degree)


def test_high_nodes_default_leaves_the_graph_unchanged(occupancy):
    """high_nodes 0 (the default): high_min_height is not read, the graph is today's."""
    a = sample_view_graph(GRID, occupancy, _low_belief(), ROBOT, CONFIG, np.random.default_rng(5))
    cfg = CONFIG.model_copy(update={"high_min_height": 1.1})
    b = sample_view_graph(GRID, occupancy, _low_belief(), ROBOT, cfg, np.random.default_rng(5))
    assert ViewGraphConfig().high_nodes == 0
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.neighbors == b.neighbors


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"high_nodes": 11}, "high_nodes"),
        ({"high_nodes": -1}, "high_nodes"),
        ({"high_nodes": 2, "high_min_height": 1.3}, "high_min_height"),
        ({"high_nodes": 2, "high_min_height": 0.1}, "high_min_height"),
    ],
)
def test_bad_high_nodes_are_clear_errors(kwargs, field):
    import pydantic

    with pytest.raises(pydantic.ValidationError, match=field):
        ViewGraphConfig(**kwargs)
