"""Belief looks (#18): views per node aimed where the belief mass in line of sight is. The axes
against hand-made beliefs (one heavy voxel, two clusters, mass behind a wall), the extra views'
table rows against the camera's own visible volume, and the agent's option (off: 40 views)."""

from __future__ import annotations

import numpy as np
import pytest

from genmos.geometry import Pose
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import LocalSearchConfig, TargetSpec, ViewGraphConfig
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.view_graph import connect, free_space
from genmos.local3d.views import (
    DIRECTIONS_PER_NODE,
    MAX_LOOK_PITCH,
    belief_look_directions,
    build_views,
)

CAMERA = FrustumCamera(fov=60.0, aspect=1.0, near=0.2, far=2.0)
GRID = VoxelGrid((0.0, 0.0, 0.0), 0.1, 32)
SIDE = 32
CENTERS = GRID.center(np.argwhere(np.ones((SIDE,) * 3, bool)), 0)
NODE = np.array([[1.05, 1.05, 1.05]])


def flat(*voxels) -> np.ndarray:
    mass = np.zeros(SIDE**3)
    for v, w in voxels:
        mass[(v[0] * SIDE + v[1]) * SIDE + v[2]] = w
    return mass


def looks(mass, occ=None, m=2, node=NODE):
    occ = np.zeros((SIDE,) * 3, bool) if occ is None else occ
    return belief_look_directions(node, CENTERS, mass, occ, GRID.lo, 0.1, CAMERA, m)


def unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def test_the_first_look_aims_at_the_heaviest_voxel_in_sight():
    target = (20, 14, 8)
    axes = looks(flat((target, 1.0), ((2, 2, 2), 0.1)))
    np.testing.assert_allclose(
        axes[0, 0], unit(GRID.center(np.array([target]))[0] - NODE[0]), atol=1e-12
    )
    # the second look goes to the mass the first one left out
    np.testing.assert_allclose(
        axes[0, 1], unit(GRID.center(np.array([[2, 2, 2]]))[0] - NODE[0]), atol=1e-12
    )


def test_a_cluster_in_one_cone_takes_one_look_and_the_rest_repeat_it():
    cluster = [((20, 10 + i, 10), 1.0) for i in range(3)]
    axes = looks(flat(*cluster), m=3)
    assert np.all(axes[0, 0] @ unit(GRID.center(np.array([[20, 11, 10]]))[0] - NODE[0]) > 0.99)
    np.testing.assert_array_equal(axes[0, 1], axes[0, 0])
    np.testing.assert_array_equal(axes[0, 2], axes[0, 0])


def test_mass_behind_a_wall_or_out_of_range_draws_no_look():
    occ = np.zeros((SIDE,) * 3, bool)
    occ[15, :, :] = True  # a wall at x = 1.5 m
    hidden, seen = (20, 10, 10), (10, 18, 10)
    axes = looks(flat((hidden, 5.0), (seen, 1.0)), occ, m=1)
    np.testing.assert_allclose(
        axes[0, 0], unit(GRID.center(np.array([seen]))[0] - NODE[0]), atol=1e-12
    )
    far = (31, 31, 31)  # 3.4 m away, past the camera's 2 m
    axes = looks(flat((far, 5.0), (seen, 1.0)), m=1)
    np.testing.assert_allclose(
        axes[0, 0], unit(GRID.center(np.array([seen]))[0] - NODE[0]), atol=1e-12
    )


def test_looks_tilt_no_more_than_the_fixed_views():
    below = (10, 11, 0)  # nearly straight down from the node
    axes = looks(flat((below, 1.0)), m=1)
    assert -np.arcsin(axes[0, 0, 2]) == pytest.approx(MAX_LOOK_PITCH)
    assert np.linalg.norm(axes[0, 0]) == pytest.approx(1.0)


def test_the_looks_views_see_what_the_camera_sees_from_their_poses():
    occ = OccupancyOctree(GRID)
    occ.add_voxels(
        np.stack(np.meshgrid([18], range(5, 25), range(0, 14), indexing="ij"), -1).reshape(-1, 3)
    )
    positions = np.array([[1.05, 1.05, 1.05], [1.05, 2.4, 0.6]])
    graph = connect(positions, (1, 1), occ, free_space(GRID, occ, 0.0))
    mass = flat(((22, 10, 3), 1.0), ((14, 28, 12), 2.0), ((5, 5, 5), 0.5))
    axes = belief_look_directions(positions, CENTERS, mass, occ.dense(0), GRID.lo, 0.1, CAMERA, 2)
    current = Pose([1.05, 1.05, 1.05])
    plain = build_views(graph, CAMERA, GRID, occ, current, 0, 30.0)
    views = build_views(graph, CAMERA, GRID, occ, current, 0, 30.0, looks=axes)
    d = DIRECTIONS_PER_NODE + 2
    assert len(views.poses) == 2 * d + 1
    assert views.node_of.tolist() == [0] * d + [1] * d + [0]
    for n in range(2):
        # the fixed views are unchanged, the looks follow them in the node's block
        np.testing.assert_array_equal(
            views.visible[n * d : n * d + DIRECTIONS_PER_NODE],
            plain.visible[n * DIRECTIONS_PER_NODE : (n + 1) * DIRECTIONS_PER_NODE],
        )
        for j in range(2):
            v = n * d + DIRECTIONS_PER_NODE + j
            pose = views.poses[v]
            np.testing.assert_allclose(pose.rotation[:, 2], axes[n, j], atol=1e-12)
            np.testing.assert_allclose(views.directions[v], axes[n, j], atol=1e-12)
            coords = CAMERA.visible_volume(pose, GRID, occ, 0, surface=True).coords
            want = np.zeros(SIDE**3, bool)
            want[(coords[:, 0] * SIDE + coords[:, 1]) * SIDE + coords[:, 2]] = True
            np.testing.assert_array_equal(views.visible[v], want)
    # node 0's first look faces the heaviest mass it has in sight ((22, 10, 3) is behind the wall)
    heavy = GRID.center(np.array([[14, 28, 12]]))[0]
    np.testing.assert_allclose(axes[0, 0], unit(heavy - positions[0]), atol=1e-12)
    assert views.visible[DIRECTIONS_PER_NODE, (14 * SIDE + 28) * SIDE + 12]


@pytest.mark.parametrize("m", [0, 3])
def test_the_agent_builds_its_views_with_the_configured_looks(m):
    floor = np.array([[x, y, 0.0] for x in np.arange(0, 3.2, 0.1) for y in np.arange(0, 3.2, 0.1)])
    config = LocalSearchConfig(
        targets=(TargetSpec("cup", prior="occupancy"),),
        origin=(0.0, 0.0, 0.0),
        view_graph=ViewGraphConfig(num_nodes=4, num_candidates=100, belief_looks=m),
        seed=3,
    )
    agent = LocalSearchAgent(config, floor, Pose([1.6, 1.6, 1.0]))
    agent.plan()
    assert len(agent._views.poses) == len(agent._graph) * (DIRECTIONS_PER_NODE + m) + 1


def test_belief_looks_are_validated():
    with pytest.raises(ValueError, match="belief_looks"):
        ViewGraphConfig(belief_looks=9)


def test_bench_paper_takes_the_search_options_and_leaves_the_rows_alone_without_them():
    import argparse

    from genmos.bench import paper

    parser = argparse.ArgumentParser()
    paper.add_search_arguments(parser)
    args = parser.parse_args(["--line-of-sight", "subrays", "--belief-looks", "3"])
    search = paper.search_overrides(args)
    assert search == {"line_of_sight": "subrays", "belief_looks": 3}
    targets = {"t": np.array([1.0, 1.0, 0.06])}
    setting = paper.BY_NAME["occupancy-32-pouct"]
    on = paper.agent_config(setting, targets, 1, search=search)
    assert on.line_of_sight == "subrays" and on.view_graph.belief_looks == 3
    off = paper.agent_config(setting, targets, 1)
    assert off == paper.agent_config(setting, targets, 1, search={})
    assert off.line_of_sight == "centre" and off.view_graph.belief_looks == 0
    assert paper.search_overrides(parser.parse_args([])) == {}
    with pytest.raises(SystemExit):
        parser.parse_args(["--belief-looks", "9"])
