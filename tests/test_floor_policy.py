"""The hierarchical search's policy across rooms: graph nodes picked by greedy coverage (against
a brute-force greedy, and a room the score selection leaves without a node), and local
searches that end once their steps stop paying (``local_leave_share``)."""

from __future__ import annotations

import numpy as np
import pytest
from hierarchy_helpers import START, ScriptedPlanner, answer, make_search, step
from test_global2d_graph import occupancy_region, room_with_wall

from genmos.agent import FindAction, Observation
from genmos.bench import floor as bench_floor
from genmos.bench.hier import make_lobby
from genmos.global2d.config import GraphConfig2D
from genmos.global2d.graph2d import coverage_nodes, sample_topo_graph
from genmos.global2d.handover import LEAVE_WINDOW, yield_dropped
from genmos.planning.pomdp import FIND, STAY


@pytest.fixture(scope="module")
def world():
    return make_lobby(1)


# ----------------------------------------------------------------------------- yield_dropped
def test_yield_dropped_needs_two_windows_of_steps():
    shares = [0.5, 0.4, 0.3, 0.2, 0.2, 0.2]  # 5 drops: the last ones clear nothing
    assert not yield_dropped(shares, 0.5, window=3)
    assert yield_dropped([*shares, 0.2], 0.5, window=3)


def test_yield_dropped_compares_the_last_window_with_the_first():
    first = [1.0, 0.9, 0.8, 0.7]  # drops of 0.1
    assert yield_dropped([*first, 0.66, 0.62, 0.58], 0.5, window=3)  # 0.04 < 0.05
    assert not yield_dropped([*first, 0.64, 0.58, 0.52], 0.5, window=3)  # 0.06 >= 0.05
    # as much as at first (drops of 1/8, exact in binary)
    assert not yield_dropped([1.0, 0.875, 0.75, 0.625, 0.5, 0.375, 0.25], 1.0, window=3)


def test_yield_dropped_goes_on_when_the_first_steps_cleared_nothing():
    assert not yield_dropped([0.3] * 10, 0.5, window=3)
    assert not yield_dropped([0.3, 0.3, 0.3, 0.3, 0.31, 0.31, 0.31], 0.9, window=3)


# ----------------------------------------------------------------------------- coverage
def brute_coverage(region, cand, mass, start, config) -> np.ndarray:
    """Greedy coverage by loops over cells and candidates."""
    centers = region.centers().reshape(region.shape + (2,))
    covered = np.zeros(region.shape, bool)
    chosen = [np.asarray(start, float)]

    def cover(p):
        for i in range(region.shape[0]):
            for j in range(region.shape[1]):
                if np.sum((centers[i, j] - p) ** 2) <= config.score_radius**2:
                    covered[i, j] = True

    cover(chosen[0])
    while len(chosen) < config.num_nodes:
        best, best_gain = None, -1.0
        for c in cand:
            if min(np.linalg.norm(c - q) for q in chosen) < config.min_separation:
                continue
            gain = 0.0
            for i in range(region.shape[0]):
                for j in range(region.shape[1]):
                    if not covered[i, j] and np.sum((centers[i, j] - c) ** 2) <= (
                        config.score_radius**2
                    ):
                        gain += mass[i, j]
            if gain > best_gain:
                best, best_gain = c, gain
        if best is None:
            break
        chosen.append(best)
        cover(best)
    return np.array(chosen)


@pytest.mark.parametrize("seed", range(4))
def test_coverage_nodes_match_a_brute_force_greedy(seed):
    rng = np.random.default_rng(seed)
    region = occupancy_region(room_with_wall(), (0.45, 0.45), radius=0.25)
    mass = rng.random(region.shape) ** 4 * region.reachable
    cells = np.argwhere(region.reachable)
    cand = region.centers(cells[rng.choice(len(cells), 60)]) + rng.normal(0, 0.05, (60, 2))
    config = GraphConfig2D(num_nodes=6, score_radius=0.8, min_separation=0.5)
    got = coverage_nodes(region, cand, mass, (0.45, 0.45), config)
    want = brute_coverage(region, cand, mass, (0.45, 0.45), config)
    assert np.allclose(got, want)


def two_rooms_mass(region) -> np.ndarray:
    """Much mass in one corner of the west room, a little in the far corner of the east."""
    mass = np.zeros(region.shape)
    mass[2:7, 8:13] = 1.0  # west room, 25 cells
    mass[17, 10] = 2.0  # east room, behind the wall
    return mass * region.reachable


@pytest.mark.parametrize("selection, reached", [("score", False), ("coverage", True)])
def test_coverage_gives_the_lesser_room_a_node_and_score_does_not(selection, reached):
    region = occupancy_region(room_with_wall(), (0.45, 0.45), radius=0.25)
    mass = two_rooms_mass(region)
    config = GraphConfig2D(
        num_nodes=5, num_candidates=400, score_radius=1.0, min_separation=0.5, selection=selection
    )
    g = sample_topo_graph(region, mass, (0.45, 0.45), config, np.random.default_rng(0))
    east = region.centers(np.array([[17, 10]]))[0]
    near = np.linalg.norm(g.positions - east, axis=1).min() <= config.score_radius
    assert near == reached
    assert len(g) == config.num_nodes and all(g.neighbors)


# ----------------------------------------------------------------------------- leaving
def run_until_handed_back(world, leave_share, max_steps=12) -> int:
    """Local steps until the global level plans again: three real steps, then the robot
    stands still (the same image again clears nothing)."""
    hs = make_search(world, local_max_steps=max_steps, local_leave_share=leave_share)
    hs.planner = ScriptedPlanner([STAY, FIND])
    hs.update(Observation(START, []))
    answer(hs, world, hs.plan())
    for n in range(max_steps + 1):
        action = hs.plan()
        if hs.active is None:
            assert isinstance(action, FindAction) and action.action_id.startswith("g")
            return n
        if n < LEAVE_WINDOW:
            step(hs, world, action)
        else:
            hs.update(Observation(hs.camera_pose, [], action_id=action.action_id))
    raise AssertionError("the local search never handed back")


def test_a_local_search_whose_steps_stop_paying_hands_back_early(world):
    assert run_until_handed_back(world, 0.5) == 2 * LEAVE_WINDOW
    assert run_until_handed_back(world, None) == 12


def test_the_floor_bench_uses_the_policy_across_rooms_and_hier_does_not():
    from genmos.bench.hier import config

    floor = bench_floor.floor_for_trial(100.0, 0)
    agent = bench_floor.make_agent("pouct", floor, 0)
    assert agent.config.graph.selection == bench_floor.GRAPH_SELECTION
    assert agent.config.local_leave_share == bench_floor.LEAVE_SHARE
    assert agent.config.local_max_s == bench_floor.LOCAL_MAX_S
    assert config(0).graph.selection == "score" and config(0).local_leave_share is None
    assert config(0).local_max_s is None


def test_the_floor_bench_passes_its_local_search_shape_into_the_config(monkeypatch):
    from genmos.bench.hier import config

    base = config(0)
    today = bench_floor.floor_policy(base)
    assert today.local == base.local  # None: bench hier's box, steps and simulations
    assert today.local_max_steps == base.local_max_steps == 15
    assert today.stay_reach is None and base.stay_reach is None
    monkeypatch.setattr(bench_floor, "LOCAL_OCTREE_SIZE", 64)
    monkeypatch.setattr(bench_floor, "STAY_REACH", 2.0)
    monkeypatch.setattr(bench_floor, "LOCAL_MAX_STEPS", 8)
    monkeypatch.setattr(bench_floor, "LOCAL_NUM_SIMS", 300)
    cfg = bench_floor.floor_policy(base)
    assert cfg.local.octree_size == 64 and cfg.local.resolution == base.local.resolution
    assert cfg.local_max_steps == 8 and cfg.stay_reach == 2.0
    assert cfg.local.planner.num_sims == 300
    assert cfg.local.planner.model_dump() == base.local.planner.model_dump() | {"num_sims": 300}
    agent = bench_floor.make_agent("pouct", bench_floor.floor_for_trial(100.0, 0), 0)
    assert agent.config.local.octree_size == 64 and agent.config.local_max_steps == 8
    assert agent.config.stay_reach == 2.0


@pytest.mark.parametrize(
    "name, value, field",
    [
        ("LOCAL_OCTREE_SIZE", 48, "octree_size"),
        ("LOCAL_MAX_STEPS", 0, "local_max_steps"),
        ("LOCAL_NUM_SIMS", 0, "num_sims"),
    ],
)
def test_a_bad_local_search_shape_names_the_field(monkeypatch, name, value, field):
    from genmos.bench.hier import config

    monkeypatch.setattr(bench_floor, name, value)
    with pytest.raises(ValueError, match=field):
        bench_floor.floor_policy(config(0))
