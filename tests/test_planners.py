"""Planners: POUCT (Find when a target is in view, a move that leads to it otherwise), Greedy
(toward the belief peak), Random (uniform over nodes), all seeded and deterministic.

The scene: a 3.2 m cube of 0.2 m voxels with a table and a closed hollow box, a sampled view graph
of 8 nodes and its views. Beliefs are concentrated by hand so the right answer is known.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from scipy.stats import chisquare

from genmos.geometry import look_at
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import MotionModel, PlannerConfig, ViewGraphConfig
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.octree_belief import OctreeBelief
from genmos.local3d.prior import region_belief, region_mask
from genmos.local3d.view_graph import sample_view_graph
from genmos.local3d.views import DIRECTIONS_PER_NODE, build_views
from genmos.planning.planners import (
    GreedyPlanner,
    PlanningContext,
    POUCTPlanner,
    RandomPlanner,
    make_planner,
)
from genmos.planning.pomdp import FIND, Find, MosState, Move
from genmos.planning.tables import Tables
from genmos.scene import boxes_points, table
from genmos.sections import MAX_NUM_SIMS

GRID = VoxelGrid((0.0, 0.0, 0.0), 0.2, 16)
CAMERA = FrustumCamera(fov=60.0, aspect=1.0, near=0.2, far=2.0)
ROBOT = np.array([0.5, 0.5, 1.0])
# a closed hollow box up high (above the camera band): its free inside is hidden from every view
SHELL, HOLLOW = np.s_[11:16, 1:6, 11:16], np.s_[12:15, 2:5, 12:15]
D = DIRECTIONS_PER_NODE


class Scene:
    def __init__(self):
        self.occ = OccupancyOctree(GRID)
        self.occ.add_points(boxes_points(table(1.6, 1.8, 1.0, 0.8, 0.7), spacing=0.05))
        shell = np.zeros((16,) * 3, bool)
        shell[SHELL] = True
        shell[HOLLOW] = False
        self.occ.add_voxels(np.argwhere(shell))
        self.mask = region_mask(GRID)
        cfg = ViewGraphConfig(num_nodes=8, min_separation=0.8, inflation=0.2)
        self.graph = sample_view_graph(
            GRID, self.occ, [region_belief(self.mask)], ROBOT, cfg, np.random.default_rng(0)
        )
        self.views = build_views(
            self.graph, CAMERA, GRID, self.occ, look_at(ROBOT, [2.0, 0.5, 0.3]), 0
        )
        centers = GRID.center(np.argwhere(np.ones((16,) * 3, bool)))
        self.tables = Tables(self.graph, self.views, MotionModel(), 2, centers)
        self.centers = centers

    def belief_at(self, flat: int, mass: float = 0.999) -> OctreeBelief:
        """A belief with ``mass`` on one voxel, the rest uniform over the cube."""
        belief = region_belief(self.mask)
        coords = np.array(np.unravel_index(flat, (16,) * 3))[None]
        others = self.mask.sum() - 1
        belief.set_values(0, coords, mass / (1 - mass) * others)
        assert belief.prob(0, coords)[0] == pytest.approx(mass)
        return belief

    def context(self, beliefs, found=0, detected=0, seed=0) -> PlanningContext:
        return PlanningContext(
            self.tables,
            self.graph,
            self.views,
            beliefs,
            found,
            detected,
            self.views.current,
            np.random.default_rng(seed),
        )

    def seen_from(self, node: int) -> np.ndarray:
        return self.views.visible[node * D : (node + 1) * D].any(axis=0)


@pytest.fixture(scope="module")
def scene() -> Scene:
    s = Scene()
    assert len(s.graph) == 8 and s.graph.is_connected()
    return s


def in_current_view(scene: Scene) -> int:
    seen = np.flatnonzero(scene.views.visible[scene.views.current])
    assert seen.size > 20
    return int(seen[seen.size // 2])


POUCT = PlannerConfig(kind="pouct", num_sims=200, max_depth=8, exploration_const=1000.0)


# ----------------------------------------------------------------------------- POUCT
def test_pouct_finds_when_the_belief_is_concentrated_in_view(scene):
    voxel = in_current_view(scene)
    elsewhere = int(np.flatnonzero(~scene.views.visible[scene.views.current])[0])
    beliefs = [scene.belief_at(voxel), scene.belief_at(elsewhere)]
    ctx = scene.context(beliefs)
    assert POUCTPlanner(POUCT).plan(ctx) == FIND
    assert ctx.stats["num_sims"] == 200 and ctx.stats["planning_time"] > 0
    # target 0 already found: the one in view is target 1
    ctx = scene.context([scene.belief_at(elsewhere), scene.belief_at(voxel)], found=0b01)
    assert POUCTPlanner(POUCT).plan(ctx) == FIND


def test_pouct_moves_to_where_the_target_can_be_seen(scene):
    """Belief on a voxel the current view misses but a neighbouring node sees: Move there."""
    here = scene.tables.node_of[scene.views.current]
    current = scene.views.visible[scene.views.current]
    candidates = [
        (j, v)
        for j in scene.graph.neighbors[here]
        for v in np.flatnonzero(scene.seen_from(j) & ~current & ~scene.seen_from(here))[:1]
    ]
    assert candidates, "some neighbour must see what the robot's node cannot"
    j, voxel = candidates[0]
    beliefs = [scene.belief_at(int(voxel)), scene.belief_at(in_current_view(scene))]
    action = POUCTPlanner(POUCT).plan(scene.context(beliefs, found=0b10))
    assert isinstance(action, Move)
    state = MosState(scene.views.current, 0b10, (int(voxel), 0))
    look = scene.tables.look_view(action.node, state)
    assert scene.views.visible[look, voxel], f"{action} does not lead to a view of the target"


def test_pouct_is_deterministic_for_a_seed(scene):
    beliefs = [region_belief(scene.mask), region_belief(scene.mask)]
    runs = []
    for _ in range(2):
        ctx = scene.context(beliefs, seed=42)
        runs.append((POUCTPlanner(POUCT).plan(ctx), ctx.stats["num_sims"], ctx.rng.integers(2**31)))
    assert runs[0] == runs[1]


# ----------------------------------------------------------------------------- Greedy
def greedy_expectation(scene: Scene, voxel: int) -> int:
    """The node nearest the voxel among those with a view that sees it."""
    dist = np.linalg.norm(scene.graph.positions - scene.centers[voxel], axis=1)
    sees = np.array([scene.seen_from(n)[voxel] for n in range(len(scene.graph))])
    assert sees.any()
    return int(np.argmin(np.where(sees, dist, np.inf)))


def visible_somewhere(scene: Scene, far_from: np.ndarray) -> int:
    """A voxel some node sees, far from ``far_from`` (so the nearest node is not the robot's)."""
    seen = scene.views.visible[:-1].any(axis=0)
    d = np.linalg.norm(scene.centers - far_from, axis=1)
    return int(np.argmax(np.where(seen, d, -1)))


def test_greedy_goes_to_the_node_nearest_the_belief_peak(scene):
    peak = visible_somewhere(scene, ROBOT)
    other = in_current_view(scene)
    beliefs = [scene.belief_at(peak, 0.9), scene.belief_at(other, 0.5)]
    ctx = scene.context(beliefs)
    action = GreedyPlanner().plan(ctx)
    expected = greedy_expectation(scene, peak)
    assert action == Move(expected) and expected != 0
    assert scene.views.visible[ctx.stats["look_view"], peak], "the camera must look at the peak"
    assert scene.views.node_of[ctx.stats["look_view"]] == expected
    # the higher peak's target is found: go for the other one
    ctx = scene.context(beliefs, found=0b01)
    assert GreedyPlanner().plan(ctx) == Move(greedy_expectation(scene, other))
    assert scene.views.visible[ctx.stats["look_view"], other]


def test_greedy_ignores_a_peak_no_view_can_see(scene):
    hidden = int(np.ravel_multi_index((13, 3, 13), (16,) * 3))  # the middle of the hollow box
    assert not scene.views.visible[:, hidden].any()
    peak = visible_somewhere(scene, ROBOT)
    beliefs = [scene.belief_at(hidden, 0.99), scene.belief_at(peak, 0.6)]
    assert GreedyPlanner().plan(scene.context(beliefs)) == Move(greedy_expectation(scene, peak))


def test_greedy_breaks_a_tie_of_equal_peaks_by_nearness_to_the_robot(scene):
    """Two voxels of exactly equal belief: greedy heads for the one nearer the robot's node,
    although the farther one comes first in memory order (which argmax alone would take)."""
    here = scene.tables.node_of[scene.views.current]
    seen = np.flatnonzero(scene.views.visible[:-1].any(axis=0))
    dist = np.asarray(scene.tables.node_dist[here])[seen]
    near = int(seen[np.argmin(dist)])
    before = seen < near
    assert before.any(), "some visible voxel must precede the nearest one in memory"
    far = int(seen[before][np.argmax(dist[before])])
    assert greedy_expectation(scene, near) != greedy_expectation(scene, far)
    belief = region_belief(scene.mask)
    coords = np.array(np.unravel_index([far, near], (16,) * 3)).T
    belief.set_values(0, coords, np.full(2, 1e4))
    ctx = scene.context([belief, belief])
    assert GreedyPlanner().plan(ctx) == Move(greedy_expectation(scene, near))
    assert scene.views.visible[ctx.stats["look_view"], near]


def test_greedy_and_random_find_upon_detection(scene):
    beliefs = [region_belief(scene.mask), region_belief(scene.mask)]
    for planner in (GreedyPlanner(), RandomPlanner()):
        assert planner.plan(scene.context(beliefs, detected=0b10)) == FIND
        assert isinstance(planner.plan(scene.context(beliefs, detected=0)), Move)


# ----------------------------------------------------------------------------- Random
def test_random_is_uniform_over_the_nodes(scene):
    beliefs = [region_belief(scene.mask), region_belief(scene.mask)]
    ctx = scene.context(beliefs, seed=9)
    planner = RandomPlanner()
    n = 4000
    counts = np.bincount([planner.plan(ctx).node for _ in range(n)], minlength=len(scene.graph))
    assert counts.size == len(scene.graph) and counts.min() > 0
    assert chisquare(counts).pvalue > 1e-3, f"not uniform: {counts.tolist()}"


def test_random_and_greedy_are_deterministic_for_a_seed(scene):
    beliefs = [region_belief(scene.mask), region_belief(scene.mask)]
    for planner in (RandomPlanner(), GreedyPlanner()):
        a = [planner.plan(scene.context(beliefs, seed=3)) for _ in range(3)]
        ctx = scene.context(beliefs, seed=3)
        b = [planner.plan(ctx) for _ in range(20)]
        assert a == [a[0]] * 3 and b[0] == a[0]
    ctx = scene.context(beliefs, seed=3)
    assert len({RandomPlanner().plan(ctx) for _ in range(20)}) > 1


def test_make_planner_by_name():
    assert isinstance(make_planner(PlannerConfig(kind="pouct")), POUCTPlanner)
    assert isinstance(make_planner(PlannerConfig(kind="random")), RandomPlanner)
    assert isinstance(make_planner(PlannerConfig(kind="greedy")), GreedyPlanner)
    with pytest.raises(
        ValueError, match=r"planner.kind: unknown planner 'astar'.*greedy.*pouct.*random"
    ):
        make_planner(PlannerConfig.model_construct(kind="astar"))  # past the section's check
    with pytest.raises(
        ValueError, match=r"kind\n  Input should be 'pouct', 'random', 'greedy' or 'frontier'"
    ):
        PlannerConfig(kind="astar")
    with pytest.raises(ValueError, match=r"planner.kind: frontier is a global planner"):
        make_planner(PlannerConfig(kind="frontier"))


def test_find_is_a_singleton_value():
    assert Find() == FIND and isinstance(FIND, Find)


def test_random_looks_toward_a_target_sampled_from_the_belief(scene):
    """The paper's implicit Look: the view at the chosen node facing a target of a sampled
    state. With the belief on one voxel, every look faces that voxel (sees it if any view of
    the node can); with a spread belief, the looks vary."""
    target = in_current_view(scene)
    ctx = scene.context([scene.belief_at(target, mass=1 - 1e-12)], seed=4)
    planner = RandomPlanner()
    for _ in range(30):
        move = planner.plan(ctx)
        look = ctx.stats["look_view"]
        assert scene.views.node_of[look] == move.node
        assert look == scene.views.best_view[move.node, target]
        if scene.seen_from(move.node)[target]:
            assert scene.views.visible[look, target]
    ctx = scene.context([region_belief(scene.mask)], seed=4)
    looks = set()
    for _ in range(60):
        planner.plan(ctx)
        looks.add(ctx.stats["look_view"])
    assert len(looks) > 10


def test_pouct_planning_time_is_a_hard_cap_even_with_num_sims_set(scene):
    # pomdp-py plans by num_sims whenever it is set and ignored planning_time (2 s gave 43.8 s)
    # (at the section's bound on simulations, which alone would take far longer than 0.3 s)
    capped = PlannerConfig(kind="pouct", num_sims=MAX_NUM_SIMS, max_depth=8, planning_time=0.3)
    ctx = scene.context([scene.belief_at(in_current_view(scene), 0.5)])
    t0 = time.monotonic()
    POUCTPlanner(capped).plan(ctx)
    assert time.monotonic() - t0 < 1.5
    assert 0 < ctx.stats["num_sims"] < MAX_NUM_SIMS and ctx.stats["planning_time"] >= 0.3
