"""Surface looks (#14): belief looks aimed at the belief on raised surfaces (table tops, seats,
boards), not at the floor. The raised surfaces of hand-made rooms against their boxes, the
looks' axes against the mass-aimed ones, and the option's validation and wiring."""

from __future__ import annotations

import numpy as np
import pytest

from genmos.geometry import Pose
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import LocalSearchConfig, TargetSpec, ViewGraphConfig
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.prior import support_mask
from genmos.local3d.views import DIRECTIONS_PER_NODE, belief_look_directions, raised_surfaces

CAMERA = FrustumCamera(fov=60.0, aspect=1.0, near=0.2, far=2.0)
GRID = VoxelGrid((0.0, 0.0, 0.0), 0.1, 32)
SIDE = 32
CENTERS = GRID.center(np.argwhere(np.ones((SIDE,) * 3, bool)), 0)


def room() -> np.ndarray:
    """A floor (z = 0) with a 4 x 4 table at z 0-6 (x, y 20-23) and a 2 x 2 stool (x, y 5-6,
    z 0-3)."""
    occ = np.zeros((SIDE,) * 3, bool)
    occ[:, :, 0] = True
    occ[20:24, 20:24, :7] = True
    occ[5:7, 5:7, :4] = True
    return occ


def test_raised_surfaces_are_the_table_top_and_the_stool_not_the_floor():
    occ = room()
    got = raised_surfaces(occ)
    want = np.zeros_like(occ)
    want[20:24, 20:24, 6:8] = True  # the table's top voxels and the ones above
    want[5:7, 5:7, 3:5] = True
    np.testing.assert_array_equal(got, want)
    # a subset of the support prior's voxels: the floor's are what is left out
    assert not (got & ~support_mask(occ)).any()
    assert (support_mask(occ) & ~got)[:, :, :2].sum() == 2 * (SIDE * SIDE - 16 - 4)


def test_a_room_with_only_a_floor_has_no_raised_surface():
    occ = np.zeros((SIDE,) * 3, bool)
    occ[:, :, 0] = True
    assert not raised_surfaces(occ).any()
    assert not raised_surfaces(np.zeros((SIDE,) * 3, bool)).any()


def test_surface_looks_aim_at_the_table_where_mass_looks_aim_at_the_floor():
    occ = room()
    mass = support_mask(occ).ravel().astype(float)  # the support prior: floor >> table top
    node = np.array([[1.55, 1.55, 1.05]])  # 0.8 m from the table's edge, 1.1 m from the stool

    def axes(aim):
        return belief_look_directions(node, CENTERS, mass, occ, GRID.lo, 0.1, CAMERA, 2, aim=aim)

    surfaces = axes("surfaces")[0]
    table = GRID.center(np.array([[21.5, 21.5, 6.0]]))[0] - node[0]
    stool = GRID.center(np.array([[5.5, 5.5, 3.0]]))[0] - node[0]
    table, stool = table / np.linalg.norm(table), stool / np.linalg.norm(stool)
    # the table top (16 voxels) first, the stool (4) with the second look
    assert surfaces[0] @ table > np.cos(np.radians(10))
    assert surfaces[1] @ stool > np.cos(np.radians(10))
    # aimed at all of the mass, neither look frames the table: the floor holds more
    plain = axes("mass")[0]
    assert np.all(plain @ table < np.cos(np.radians(10)))


def test_look_aim_is_validated():
    with pytest.raises(ValueError, match="look_aim"):
        ViewGraphConfig(look_aim="floor")
    occ = room()
    with pytest.raises(ValueError, match="view_graph.look_aim"):
        belief_look_directions(
            np.array([[1.0, 1.0, 1.0]]), CENTERS, np.ones(SIDE**3), occ, GRID.lo, 0.1, CAMERA, 1,
            aim="floor",
        )  # fmt: skip


def test_the_agent_aims_its_looks_at_the_table_with_look_aim_surfaces():
    xs = np.arange(0.0, 3.2, 0.05)
    floor = np.array([[x, y, 0.0] for x in xs for y in xs])
    top = np.array(
        [[x, y, 0.6] for x in np.arange(2.0, 2.4, 0.05) for y in np.arange(2.0, 2.4, 0.05)]
    )
    cloud = np.vstack([floor, top])

    def looks(aim):
        config = LocalSearchConfig(
            targets=(TargetSpec("cup", prior="support"),),
            origin=(0.0, 0.0, 0.0),
            view_graph=ViewGraphConfig(
                num_nodes=3, num_candidates=100, belief_looks=1, look_aim=aim
            ),
            seed=3,
        )
        agent = LocalSearchAgent(config, cloud, Pose([1.4, 1.4, 1.0]))
        agent.plan()
        d = DIRECTIONS_PER_NODE + 1
        assert len(agent._views.poses) == len(agent._graph) * d + 1
        return agent._graph.positions, agent._views.directions[DIRECTIONS_PER_NODE:-1:d]

    positions, axes = looks("surfaces")
    to_table = np.array([2.2, 2.2, 0.65]) - positions
    to_table /= np.linalg.norm(to_table, axis=1, keepdims=True)
    near = np.linalg.norm(positions[:, :2] - 2.2, axis=1) < 1.3  # the table within range
    assert near.any()
    assert np.all(np.einsum("kc,kc->k", axes[near], to_table[near]) > np.cos(np.radians(15)))
    positions_m, axes_m = looks("mass")
    np.testing.assert_array_equal(positions_m, positions)  # same graph, other looks
    assert not np.allclose(axes_m, axes)
