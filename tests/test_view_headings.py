"""The fixed views' headings per node (#14, ``view_graph.headings``): the default's views are
today's bit for bit, 16 headings hold the 8 at every other index and frame the lobby's small
table where 8 do not (the detector's own check), bad values are clear errors, and the server's
memory estimate and a real agent's view count follow the key."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pydantic
import pytest

from genmos.agent import Observation
from genmos.geometry import Pose, yaw_pitch_pose
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import LocalSearchConfig, TargetSpec, ViewGraphConfig
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.view_graph import connect, free_space
from genmos.local3d.views import (
    DIRECTIONS_PER_NODE,
    PITCHES,
    YAWS,
    build_views,
    directions_per_node,
    node_orientations,
    yaws,
)
from genmos.server.memory import MIB, agent_spec_bytes, local_agent_bytes

CAMERA = FrustumCamera(fov=60.0, aspect=1.0, near=0.2, far=2.0)
GRID = VoxelGrid((0.0, 0.0, 0.0), 0.1, 32)


def _scene():
    """A floor, a wall and a box: three nodes in free space, connected."""
    occ = OccupancyOctree(GRID)
    pts = [[x, y, 0.05] for x in np.arange(0.05, 3.2, 0.1) for y in np.arange(0.05, 3.2, 0.1)]
    pts += [[2.05, y, z] for y in np.arange(0.05, 2.0, 0.1) for z in np.arange(0.05, 1.5, 0.1)]
    pts += [[x, y, z] for x in (0.55, 0.65) for y in (2.45, 2.55) for z in (0.15, 0.25, 0.35)]
    occ.add_points(np.array(pts))
    positions = np.array([[1.05, 1.05, 1.05], [0.65, 1.85, 0.55], [2.65, 2.65, 0.85]])
    graph = connect(positions, (1, 2), occ, free_space(GRID, occ, 0.1))
    return graph, occ


def test_the_default_headings_are_todays_views():
    """8 headings: the yaws 0, 45, ..., 315 deg exactly (the literal the views were built from),
    40 views a node, and build_views' default is headings=8 bit for bit."""
    assert ViewGraphConfig().headings == 8
    assert YAWS == tuple(np.radians(np.arange(0, 360, 45)))
    assert DIRECTIONS_PER_NODE == directions_per_node(8) == 40
    graph, occ = _scene()
    current = Pose([1.05, 1.05, 1.05])
    a = build_views(graph, CAMERA, GRID, occ, current, 0, 30.0)
    b = build_views(graph, CAMERA, GRID, occ, current, 0, 30.0, headings=8)
    assert len(a.poses) == len(graph) * 40 + 1
    np.testing.assert_array_equal(a.visible, b.visible)
    np.testing.assert_array_equal(a.find_bits, b.find_bits)
    np.testing.assert_array_equal(a.best_view, b.best_view)
    np.testing.assert_array_equal(a.directions, b.directions)
    quats, dirs = node_orientations()
    want = [yaw_pitch_pose((0.0, 0.0, 0.0), y, p).quaternion for p in PITCHES for y in YAWS]
    np.testing.assert_array_equal(quats, np.array(want))


def test_sixteen_headings_hold_the_eight_at_every_other_index():
    """At 16 headings each node's view (tilt t, heading 2j) is today's view (t, j): the same
    axis and the same visible row; the odd headings lie halfway between them and see voxels
    none of today's views of that node sees."""
    graph, occ = _scene()
    current = Pose([1.05, 1.05, 1.05])
    old = build_views(graph, CAMERA, GRID, occ, current, 0, 30.0)
    new = build_views(graph, CAMERA, GRID, occ, current, 0, 30.0, headings=16)
    assert len(new.poses) == len(graph) * 80 + 1
    np.testing.assert_allclose(yaws(16)[::2], YAWS, atol=0, rtol=0)
    for n in range(len(graph)):
        o = old.visible[n * 40 : (n + 1) * 40].reshape(5, 8, -1)
        w = new.visible[n * 80 : (n + 1) * 80].reshape(5, 16, -1)
        np.testing.assert_array_equal(w[:, ::2], o)
        np.testing.assert_allclose(
            new.directions[n * 80 : (n + 1) * 80].reshape(5, 16, 3)[:, ::2],
            old.directions[n * 40 : (n + 1) * 40].reshape(5, 8, 3),
            atol=1e-15,
        )
        assert (w[:, 1::2].any(axis=(0, 1)) & ~o.any(axis=(0, 1))).any()
        assert new.best_view[n].min() >= n * 80 and new.best_view[n].max() < (n + 1) * 80
    np.testing.assert_array_equal(new.visible[-1], old.visible[-1])  # the current view


def test_sixteen_headings_frame_the_small_table_from_the_start_node():
    """The lobby's start node (every first local graph's node 0, 1.0 m high, 1.2 m from the cat
    on the small table, dev seed 43): none of its 40 views sees the cat (the detector's own
    ``CAMERA.sees`` on the true boxes), one of the 80 at 16 headings does, and no pose of the
    8 headings is lost at 16."""
    from genmos.bench.hier import CAMERA as SPOT
    from genmos.bench.hier import make_lobby

    world = make_lobby(43)
    assert world.spot == "on the small table"
    eye = np.array([2.8, 0.45, 1.0])

    def seen(headings):
        quats, _ = node_orientations(headings)
        poses = [Pose(eye, q) for q in quats]
        return [
            bool(SPOT.sees(p, world.grid, world.occupancy, world.target[None])[0]) for p in poses
        ]

    eight, sixteen = seen(8), seen(16)
    assert not any(eight)
    assert any(sixteen)
    # the ones that see it are odd headings, near 22.5 deg (the cat lies 22 deg off +x)
    hits = [i for i, s in enumerate(sixteen) if s]
    assert all(i % 16 in (1, 15) for i in hits) and any(i % 16 == 1 for i in hits)


@pytest.mark.parametrize("bad", [0, 33, -8, 2.5, "x", True, None])
def test_bad_headings_are_clear_errors(bad):
    with pytest.raises(pydantic.ValidationError, match="headings"):
        ViewGraphConfig(headings=bad)


@pytest.mark.parametrize("bad", [0, 33, 2.5, True])
def test_build_views_refuses_bad_headings_by_name(bad):
    graph, occ = _scene()
    with pytest.raises(ValueError, match=r"view_graph\.headings"):
        build_views(graph, CAMERA, GRID, occ, Pose([1.05, 1.05, 1.05]), 0, headings=bad)


def test_the_memory_estimate_follows_the_headings():
    """The view tables are one row per view: 16 headings add 40 rows a node; a mission's spec
    is estimated with its own view_graph.headings."""
    from genmos.mission.build import agent_spec_from_dict

    row = 32**3 * 4
    assert local_agent_bytes(32, 1, 10, 16) - local_agent_bytes(32, 1, 10) == 10 * 40 * row
    assert local_agent_bytes(32, 1, 10, 8) == local_agent_bytes(32, 1, 10)
    assert local_agent_bytes(32, 1, 10, 8, 2) - local_agent_bytes(32, 1, 10) == 10 * 2 * row
    spec8 = agent_spec_from_dict(_mission(32, 8))
    spec16 = agent_spec_from_dict(_mission(32, 16))
    assert agent_spec_bytes(spec8) == local_agent_bytes(32, 1, 10)
    assert agent_spec_bytes(spec16) == local_agent_bytes(32, 1, 10, 16)


def _mission(octree: int, headings: int) -> dict:
    side = octree * 0.1
    return {
        "targets": [{"id": "c0", "size": [0.12, 0.12, 0.12]}],
        "search": {
            "octree_size": octree,
            "resolution": 0.1,
            "planner": {"kind": "greedy"},
            "view_graph": {
                "num_candidates": 100,
                "height_range": [0.3, 1.2],
                "headings": headings,
            },
        },
        "area": {"bounds": {"min": [0, 0, 0], "max": [side, side, side]}, "point_cloud": "none"},
    }


def test_an_agent_with_sixteen_headings_builds_80_views_a_node_within_its_estimate():
    """A mission's view_graph.headings reaches the agent's views, and the server's estimate
    bounds the agent's measured peak (tracemalloc) from above, as for today's views."""
    from genmos.local3d.agent import LocalSearchAgent
    from genmos.mission.build import agent_config_from_dict

    config = agent_config_from_dict(_mission(32, 16))
    assert config.view_graph.headings == 16
    tracemalloc.start()
    try:
        agent = LocalSearchAgent(config, None, Pose([0.2, 0.2, 1.0]))
        action = agent.plan()
        agent.update(Observation(action.viewpoint, [], action_id=action.action_id))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert len(agent.views.poses) == len(agent.views.node_of) == 10 * 80 + 1
    estimate = local_agent_bytes(32, 1, config.view_graph.num_nodes, 16)
    assert peak <= estimate <= 3 * peak, (peak / MIB, estimate / MIB)


def test_a_local_agent_takes_its_headings_from_the_config():
    floor = np.array([[x, y, 0.0] for x in np.arange(0, 3.2, 0.1) for y in np.arange(0, 3.2, 0.1)])
    config = LocalSearchConfig(
        targets=(TargetSpec("cup", prior="occupancy"),),
        origin=(0.0, 0.0, 0.0),
        view_graph=ViewGraphConfig(num_nodes=4, num_candidates=100, headings=12),
        seed=3,
    )
    from genmos.local3d.agent import LocalSearchAgent

    agent = LocalSearchAgent(config, floor, Pose([1.6, 1.6, 1.0]))
    agent.plan()
    views = agent.views
    assert len(views.poses) == len(agent._graph) * 60 + 1
    _, dirs = node_orientations(12)
    np.testing.assert_allclose(views.directions[:60], dirs, atol=1e-12)
