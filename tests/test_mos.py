"""The 3D-MOS POMDP: transition, reward and observation (with occlusion), and the rollout policy.

A hand-made scene: a 3.2 m cube (16^3 voxels of 0.2 m) with a wall across the middle and three
view-graph nodes (west and east of the wall, and south of its end). Expected values come from
the geometry (node positions, path lengths, camera poses, :meth:`FrustumCamera.visible_volume`),
not from the tables under test.
"""

from __future__ import annotations

import random
from collections import Counter

import numpy as np
import pytest

from genmos.geometry import look_at
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import MotionModel
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.view_graph import connect, free_space
from genmos.local3d.views import DIRECTIONS_PER_NODE, build_views
from genmos.planning.model import MosModel, MosPolicy
from genmos.planning.pomdp import (
    FIND,
    FIND_REWARD,
    LOOK_COST,
    Find,
    JointBelief,
    MosObservation,
    MosState,
    Move,
    observation,
)
from genmos.planning.tables import Tables

CAMERA = FrustumCamera(fov=60.0, aspect=1.0, near=0.2, far=2.0)
MOTION = MotionModel(speed=0.5, turn_speed=0.87)
D = DIRECTIONS_PER_NODE
GRID = VoxelGrid((0.0, 0.0, 0.0), 0.2, 16)
WEST, EAST, SOUTH = 0, 1, 2
POSITIONS = np.array([[0.9, 1.7, 1.1], [2.9, 1.7, 1.1], [1.7, 0.3, 1.1]])
BEHIND = (2.3, 1.7, 1.1)  # east of the wall: hidden from the west node
SOUTHERN = (1.1, 0.5, 0.7)  # near the south node


class Scene:
    def __init__(self):
        self.occ = OccupancyOctree(GRID)
        lo, hi = GRID.to_voxel(np.array([[1.6, 0.8, 0.0], [1.79, 2.39, 2.39]]))[0]
        box = np.stack(
            np.meshgrid(*[np.arange(a, b + 1) for a, b in zip(lo, hi)], indexing="ij"), -1
        )
        self.occ.add_voxels(box.reshape(-1, 3))
        self.graph = connect(POSITIONS, (1, 2), self.occ, free_space(GRID, self.occ, 0.0))
        current = look_at(POSITIONS[WEST], [2.0, 1.7, 1.1])
        self.views = build_views(self.graph, CAMERA, GRID, self.occ, current, 0)
        side = GRID.side(0)
        centers = GRID.center(np.argwhere(np.ones((side,) * 3, bool)), 0)
        self.tables = Tables(self.graph, self.views, MOTION, 2, centers)

    def voxel(self, point) -> int:
        return int(self.views.flat_index(GRID.to_voxel(np.array([point]))[0])[0])

    def sees(self, view: int, point) -> bool:
        """Ground truth: does the camera of ``view`` see the voxel of ``point``?"""
        volume = CAMERA.visible_volume(
            self.views.poses[view], GRID, self.occ, level=0, surface=True
        )
        return bool(volume.contains(GRID.to_voxel(np.array([point]))[0])[0])

    def center(self, flat: int) -> np.ndarray:
        return GRID.center(np.array(np.unravel_index(flat, (GRID.size,) * 3))[None])[0]


@pytest.fixture(scope="module")
def scene() -> Scene:
    s = Scene()
    # the graph the tests assume: the west-east edge goes through the wall, the tree avoids it
    assert s.graph.neighbors == [(SOUTH,), (SOUTH,), (WEST, EAST)]
    return s


def view_facing(scene: Scene, node: int, direction) -> int:
    dirs = scene.views.directions[node * D : (node + 1) * D]
    return node * D + int(np.argmax(dirs @ np.asarray(direction, float)))


# ----------------------------------------------------------------------------- transition
def test_move_goes_to_the_node_and_faces_the_nearest_unfound_target(scene):
    t = scene.tables
    targets = (scene.voxel(BEHIND), scene.voxel(SOUTHERN))
    dist = [np.linalg.norm(scene.center(v) - POSITIONS[SOUTH]) for v in targets]
    assert dist[1] < dist[0]  # SOUTHERN is the nearer one from the south node
    model = MosModel(t)
    state = MosState(scene.views.current, 0, targets)
    nxt, obs, _, steps = model.sample(state, Move(SOUTH))
    assert steps == 1 and t.node_of[nxt.view] == SOUTH
    assert nxt.found == 0 and nxt.targets == targets, "targets are static"
    assert scene.sees(nxt.view, SOUTHERN), "the look must face (and see) the nearest target"
    assert nxt.view == scene.views.best_view[SOUTH, targets[1]]
    # with the nearer one found, the look turns to the other one
    state = MosState(scene.views.current, 0b10, targets)
    nxt, obs, _, _ = model.sample(state, Move(SOUTH))
    assert t.node_of[nxt.view] == SOUTH and nxt.found == 0b10
    assert scene.sees(nxt.view, BEHIND) and obs.bits & 0b01
    assert nxt.view == scene.views.best_view[SOUTH, targets[0]]


def test_find_adds_exactly_the_targets_in_view(scene):
    model = MosModel(scene.tables)
    targets = (scene.voxel(BEHIND), scene.voxel(SOUTHERN))
    view = scene.views.best_view[EAST, targets[0]]  # east node, facing BEHIND
    assert scene.sees(view, BEHIND) and not scene.sees(view, SOUTHERN)
    state = MosState(view, 0, targets)
    nxt, obs, reward, _ = model.sample(state, FIND)
    assert (nxt.view, nxt.found, nxt.targets) == (view, 0b01, targets)
    assert reward == FIND_REWARD == 1000.0 and obs == MosObservation(0)
    # both in view: both found at once
    both = (scene.voxel(BEHIND), scene.voxel((2.3, 1.5, 1.1)))
    assert scene.sees(view, (2.3, 1.5, 1.1))
    nxt, _, reward, _ = model.sample(MosState(view, 0, both), FIND)
    assert nxt.found == 0b11 and reward == FIND_REWARD
    # nothing new in view: -1000 and nothing changes
    nxt, _, reward, _ = model.sample(MosState(view, 0b01, targets), FIND)
    assert nxt == MosState(view, 0b01, targets) and reward == -FIND_REWARD
    west_view = view_facing(scene, WEST, [1, 0, 0])
    nxt, _, reward, _ = model.sample(MosState(west_view, 0, targets), FIND)
    assert nxt.found == 0 and reward == -1000.0


def test_nothing_happens_once_every_target_is_found(scene):
    model = MosModel(scene.tables)
    state = MosState(3, 0b11, (scene.voxel(BEHIND), scene.voxel(SOUTHERN)))
    for action in (FIND, Move(SOUTH), Move(EAST)):
        assert model.sample(state, action) == (state, MosObservation(0), 0.0, 1)


def turn_angle(scene: Scene, a: int, b: int) -> float:
    za, zb = scene.views.poses[a].rotation[:, 2], scene.views.poses[b].rotation[:, 2]
    return float(np.arccos(np.clip(za @ zb, -1.0, 1.0)))


@pytest.mark.parametrize("node", [SOUTH, EAST])
def test_move_cost_is_look_plus_travel_and_turn_time(scene, node):
    model = MosModel(scene.tables)
    targets = (scene.voxel(BEHIND), scene.voxel(SOUTHERN))
    state = MosState(scene.views.current, 0, targets)
    nxt, _, reward, _ = model.sample(state, Move(node))
    # travel along the graph: west -> south directly, west -> east around the wall via south
    w, e, s = POSITIONS
    travel = (
        np.linalg.norm(s - w) if node == SOUTH else np.linalg.norm(s - w) + np.linalg.norm(e - s)
    )
    expected = (
        LOOK_COST
        + travel / MOTION.speed
        + turn_angle(scene, state.view, nxt.view) / MOTION.turn_speed
    )
    assert LOOK_COST == 1.0
    assert reward == pytest.approx(-expected)
    # a move between views of the same node costs only the look and the turn
    a, b = view_facing(scene, SOUTH, [1, 0, 0]), view_facing(scene, SOUTH, [0, 1, 0])
    assert scene.tables.view_cost[a][b] == pytest.approx(1.0 + (np.pi / 2) / MOTION.turn_speed)


# ----------------------------------------------------------------------------- observation
def test_a_target_behind_the_wall_is_not_detected(scene):
    model = MosModel(scene.tables)
    hidden = scene.voxel(BEHIND)
    targets = (hidden, scene.voxel(SOUTHERN))
    state = MosState(SOUTH * D, 0b10, targets)  # at the south node, SOUTHERN already found
    nxt, obs, _, _ = model.sample(state, Move(WEST))
    assert scene.tables.node_of[nxt.view] == WEST
    pose = scene.views.poses[nxt.view]
    assert CAMERA.in_frustum(pose, scene.center(hidden)[None])[0], "the look faces the target..."
    assert not scene.sees(nxt.view, BEHIND) and not obs.bits & 0b01, "...but the wall hides it"
    nxt, obs, _, _ = model.sample(state, Move(EAST))
    assert scene.sees(nxt.view, BEHIND) and obs.bits & 0b01


def test_observations_agree_with_the_camera_for_random_states(scene):
    rng = np.random.default_rng(8)
    voxels = np.arange(GRID.size**3)  # free and occupied (a target may share a surface voxel)
    model = MosModel(scene.tables)
    checked = detected = 0
    for _ in range(40):
        targets = tuple(int(v) for v in rng.choice(voxels, 2, replace=False))
        found = int(rng.integers(0, 3))
        state = MosState(int(rng.integers(len(scene.views.poses))), found, targets)
        for node in range(3):
            nxt, obs, _, _ = model.sample(state, Move(node))
            assert nxt.targets == targets and nxt.found == found
            truth = sum(  # found targets are not observed again (no needless tree branches)
                1 << k
                for k, v in enumerate(targets)
                if not found >> k & 1 and scene.sees(nxt.view, scene.center(v))
            )
            assert obs.bits == truth
            checked += 1
            detected += truth != 0
    assert checked == 120 and detected >= 10, "the sample must include detections"


def test_miss_rate_drops_detections(scene):
    targets = (scene.voxel(BEHIND), scene.voxel(SOUTHERN))
    state = MosState(SOUTH * D, 0b10, targets)
    sure = MosModel(scene.tables, miss_rate=0.0)
    assert all(sure.sample(state, Move(EAST))[1].bits == 1 for _ in range(20))
    blind = MosModel(scene.tables, miss_rate=1.0, rng=random.Random(1))
    assert all(blind.sample(state, Move(EAST))[1].bits == 0 for _ in range(20))
    half = MosModel(scene.tables, miss_rate=0.5, rng=random.Random(2))
    hits = sum(half.sample(state, Move(EAST))[1].bits for _ in range(400))
    assert 150 < hits < 250


def test_states_actions_observations_are_hashable_values():
    assert MosState(1, 2, (3, 4)) == MosState(1, 2, (3, 4))
    assert hash(MosState(1, 2, (3, 4))) == hash(MosState(1, 2, (3, 4)))
    assert MosState(1, 2, (3, 4)) != MosState(1, 0, (3, 4))
    assert Move(3) == Move(3) and Move(3) != Move(4) and hash(Move(3)) == hash(Move(3))
    assert Find() == FIND and Move(0) != FIND
    assert observation(5) == MosObservation(5) and observation(200) == MosObservation(200)
    assert len({observation(1), MosObservation(1), observation(2)}) == 2


def test_joint_belief_hands_out_its_samples_in_turn():
    samples = np.array([[1, 2], [3, 4], [5, 6]])
    belief = JointBelief(view=7, found=0b01, target_samples=samples)
    drawn = [belief.random() for _ in range(6)]
    assert [s.targets for s in drawn] == [(1, 2), (3, 4), (5, 6)] * 2
    assert all(s.view == 7 and s.found == 0b01 for s in drawn)


# ----------------------------------------------------------------------------- rollout
def test_actions_are_the_moves_to_neighbours_a_turn_in_place_and_find(scene):
    policy = MosPolicy(scene.tables)
    targets = (0, 1)
    assert policy.get_all_actions(MosState(SOUTH * D + 3, 0, targets)) == (
        Move(WEST),
        Move(EAST),
        Move(SOUTH),
        FIND,
    )
    assert policy.get_all_actions(MosState(scene.views.current, 0, targets)) == (
        Move(SOUTH),
        Move(WEST),
        FIND,
    )


def test_without_turn_in_place_only_neighbours_and_find():
    s = Scene()
    side = GRID.side(0)
    centers = GRID.center(np.argwhere(np.ones((side,) * 3, bool)), 0)
    tables = Tables(s.graph, s.views, MOTION, 2, centers, turn_in_place=False)
    assert tables.actions[SOUTH] == (Move(WEST), Move(EAST), FIND)


def test_turn_in_place_costs_only_the_turn_and_the_look(scene):
    t = scene.tables
    targets = (scene.voxel(BEHIND), scene.voxel(SOUTHERN))
    start = view_facing(scene, SOUTH, (1.0, 0.0, 0.0))
    nxt, _, reward, _ = MosModel(t).sample(MosState(start, 0, targets), Move(SOUTH))
    assert t.node_of[nxt.view] == SOUTH
    cos = float(np.clip(scene.views.directions[start] @ scene.views.directions[nxt.view], -1, 1))
    assert reward == pytest.approx(-(1.0 + np.arccos(cos) / MOTION.turn_speed))


def test_rollout_finds_when_an_unfound_target_is_in_view(scene):
    policy = MosPolicy(scene.tables, random.Random(0))
    targets = (scene.voxel(BEHIND), scene.voxel(SOUTHERN))
    view = scene.views.best_view[EAST, targets[0]]
    assert all(policy.rollout(MosState(view, 0, targets)) == FIND for _ in range(10))
    # the one in view is already found: no Find, a move
    assert all(isinstance(policy.rollout(MosState(view, 0b01, targets)), Move) for _ in range(10))


def closer_moves(scene: Scene, node: int, targets, found: int) -> set[int]:
    unfound = [scene.center(v) for k, v in enumerate(targets) if not found >> k & 1]
    here = [np.linalg.norm(c - POSITIONS[node]) for c in unfound]
    return {
        j
        for j in scene.graph.neighbors[node]
        if any(np.linalg.norm(c - POSITIONS[j]) < h for c, h in zip(unfound, here))
    }


def test_rollout_moves_only_closer_to_some_unfound_target_uniformly(scene):
    policy = MosPolicy(scene.tables, random.Random(3))
    # at the south node, facing away; one target is closer from the east node only, the
    # other from the west node only
    view = view_facing(scene, SOUTH, [0, -1, 0])
    targets = (scene.voxel((2.9, 0.9, 0.7)), scene.voxel((0.5, 1.1, 0.9)))
    assert not scene.tables.detected(view, targets)
    for found, expected in ((0, {WEST, EAST}), (0b10, {EAST}), (0b01, {WEST})):
        assert closer_moves(scene, SOUTH, targets, found) == expected
        counts = Counter(policy.rollout(MosState(view, found, targets)) for _ in range(400))
        assert set(counts) == {Move(j) for j in expected}
        if len(expected) == 2:
            assert min(counts.values()) > 150, f"not uniform: {counts}"
    # from the west node the only neighbour (south) is farther from a target at the far west:
    # then any neighbour will do
    west_view = view_facing(scene, WEST, [1, 0, 0])  # back to the targets
    far_west = (scene.voxel((0.1, 1.7, 1.1)), scene.voxel((0.1, 1.9, 1.1)))
    assert not scene.tables.detected(west_view, far_west)
    assert closer_moves(scene, WEST, far_west, 0) == set()
    assert policy.rollout(MosState(west_view, 0, far_west)) == Move(SOUTH)


def test_fractional_rows_detect_with_probability_value_over_255(scene):
    """The 2D global views hold detection probabilities (x 255); with an rng, detection is drawn."""
    t = scene.tables
    row = bytearray(len(t.rows[0]))
    row[3], row[5], row[7] = 64, 255, 0
    rows = [bytes(row)]
    rng = random.Random(12)
    n = 20000
    hits = sum(t.detected(0, (3,), rows, rng) for _ in range(n))
    p = 64 / 255
    assert abs(hits / n - p) < 4 * np.sqrt(p * (1 - p) / n)
    assert all(
        t.detected(0, (5, 7), rows, rng) == 0b01 for _ in range(100)
    )  # 255: always, 0: never
    assert t.detected(0, (3, 7), rows) == 0b01  # no rng: any value > 0 is a detection
