"""Peak cover (#18): a view-graph node for the belief peak no view sees. The peak's selection
against hand-made masses, the proposed node against a brute-force line-of-sight check on a
shelf whose top only a camera above it sees, and the agent's option (off: the graph as
sampled; on: a node that sees a shelf-top peak a resampled graph missed, the first graph
left as sampled)."""

from __future__ import annotations

import numpy as np
import pytest

from genmos.geometry import Pose, look_at
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import LocalSearchConfig, TargetSpec, ViewGraphConfig
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.peak_cover import peak_node, unseen_peak
from genmos.local3d.view_graph import free_space
from genmos.scene import boxes_points

CAMERA = FrustumCamera(fov=60.0, aspect=1.0, near=0.2, far=2.0)
GRID = VoxelGrid((0.0, 0.0, 0.0), 0.1, 32)
SIDE = 32
SHELF = ((1.0, 1.0, 0.0), (2.0, 1.6, 1.9))  # a block whose top is at 1.9 m
TOP = (15, 13, 19)  # the free voxel on the middle of its top (centre 1.55, 1.35, 1.95)
CONFIG = ViewGraphConfig(height_range=(0.3, 2.3), inflation=0.1)


def flat_index(v) -> int:
    return (v[0] * SIDE + v[1]) * SIDE + v[2]


def shelf_occupancy() -> OccupancyOctree:
    occ = OccupancyOctree(GRID)
    floor = ((0.0, 0.0, -0.05), (3.2, 3.2, 0.0))
    occ.add_points(boxes_points([SHELF, floor], spacing=0.03))
    return occ


def test_unseen_peak_keeps_the_unseen_voxels_near_the_highest():
    mass = np.array([0.1, 0.4, 0.3, 0.2, 0.0])
    seen = np.array([False, True, False, False, False])
    np.testing.assert_array_equal(unseen_peak(mass, seen), [0.0, 0.0, 0.3, 0.2, 0.0])
    np.testing.assert_array_equal(unseen_peak(mass, seen, share=0.9), np.zeros(5))
    np.testing.assert_array_equal(unseen_peak(np.zeros(3), np.zeros(3, bool)), np.zeros(3))


def test_the_node_for_a_shelf_top_sees_it_from_above():
    occ = shelf_occupancy()
    mass = np.zeros(SIDE**3)
    mass[flat_index(TOP)] = 1.0
    mass[flat_index((5, 5, 0))] = 0.2  # below the peak's share: ignored
    free = free_space(GRID, occ, CONFIG.inflation)  # the region: the whole grid
    seen = np.zeros(SIDE**3, bool)
    for seed in range(5):
        pos = peak_node(GRID, occ, free, mass, seen, 0, CAMERA, CONFIG, np.random.default_rng(seed))
        assert pos is not None
        top = GRID.center(np.array([TOP]), 0)[0]
        assert CAMERA.near <= np.linalg.norm(top - pos) <= CAMERA.far
        # seen (brute force: a camera there looking at it), and only from above the top
        assert CAMERA.sees(look_at(pos, top), GRID, occ, top[None], surface=True)[0]
        assert pos[2] > 1.9
        lo, hi = np.array(SHELF[0]) - 0.1, np.array(SHELF[1]) + 0.1
        assert not np.all((lo <= pos) & (pos <= hi))  # free, off the inflated shelf
        assert 0.3 <= pos[2] <= 2.3


def test_no_node_when_the_peak_is_seen_or_cannot_be():
    occ = shelf_occupancy()
    mass = np.zeros(SIDE**3)
    mass[flat_index(TOP)] = 1.0
    seen = np.zeros(SIDE**3, bool)
    seen[flat_index(TOP)] = True
    rng = np.random.default_rng(0)
    free = free_space(GRID, occ, CONFIG.inflation)
    assert peak_node(GRID, occ, free, mass, seen, 0, CAMERA, CONFIG, rng) is None
    # the middle of a closed crate 3 voxels a side: no line reaches it, no node fits in it
    crate = OccupancyOctree(GRID)
    crate.add_points(boxes_points([((2.5, 2.5, 0.5), (2.8, 2.8, 0.8))], spacing=0.02))
    inside = np.zeros(SIDE**3)
    inside[flat_index((26, 26, 6))] = 1.0
    unseen = np.zeros(SIDE**3, bool)
    crate_free = free_space(GRID, crate, CONFIG.inflation)
    assert peak_node(GRID, crate, crate_free, inside, unseen, 0, CAMERA, CONFIG, rng) is None


def shelf_agent(cover: int) -> LocalSearchAgent:
    # a prior whose peak is the shelf top, beside a heavier but lower block of belief far off
    values = np.zeros((SIDE,) * 3)
    values[24:31, 24:31, 1:8] = 0.8
    values[TOP] = 1.0
    config = LocalSearchConfig(
        targets=(TargetSpec("cup", prior="values", prior_params={"values": values}),),
        origin=(0.0, 0.0, 0.0),
        camera=CAMERA,
        view_graph=ViewGraphConfig(
            num_nodes=3, num_candidates=200, height_range=(0.3, 2.3), cover_peak=cover
        ),
        seed=1,
    )
    floor = ((0.0, 0.0, -0.05), (3.2, 3.2, 0.0))
    cloud = boxes_points([SHELF, floor], spacing=0.03)
    return LocalSearchAgent(config, cloud, look_at(np.array([0.5, 0.5, 1.0]), [2.5, 2.5, 1.0]))


def test_the_agent_adds_a_node_that_sees_the_peak_only_when_asked():
    off, on = shelf_agent(0), shelf_agent(2)
    off.plan()
    on.plan()
    v = flat_index(TOP)
    # the search's first graph (from the prior) is left as sampled, option or not...
    np.testing.assert_array_equal(on._graph.positions, off._graph.positions)
    unfound = list(off.octree_beliefs.values())
    # ...a later one (the same draws either way) misses the shelf top without the option...
    graph, views, _ = off._new_graph(unfound)
    assert len(graph) == 3 and not views.seen_by_nodes[v]
    # ...and with it gains one node, which sees it (then the peak is seen: no second one)
    graph2, views2, _ = on._new_graph(list(on.octree_beliefs.values()))
    np.testing.assert_array_equal(graph2.positions[:3], graph.positions)
    assert len(graph2) == 4 and views2.seen_by_nodes[v]
    assert graph2.neighbors[3]  # connected


def test_cover_peak_is_validated():
    with pytest.raises(ValueError, match="cover_peak"):
        ViewGraphConfig(cover_peak=5)


def test_bench_paper_takes_cover_peak():
    import argparse

    from genmos.bench import paper

    parser = argparse.ArgumentParser()
    paper.add_search_arguments(parser)
    search = paper.search_overrides(parser.parse_args(["--cover-peak", "2"]))
    assert search == {"cover_peak": 2}
    setting = paper.BY_NAME["occupancy-32-pouct"]
    config = paper.agent_config(setting, {"t": np.array([1.0, 1.0, 0.06])}, 1, search=search)
    assert config.view_graph.cover_peak == 2
    assert (
        paper.agent_config(setting, {"t": np.array([1.0, 1.0, 0.06])}, 1).view_graph.cover_peak == 0
    )
    with pytest.raises(SystemExit):
        parser.parse_args(["--cover-peak", "5"])


def test_pose_helper_faces_the_point():
    # the brute-force check above relies on look_at facing the point
    pose = look_at(np.array([0.0, 0.0, 1.0]), [1.0, 0.0, 1.0])
    assert isinstance(pose, Pose)
    np.testing.assert_allclose(pose.rotation[:, 2], [1.0, 0.0, 0.0], atol=1e-12)
