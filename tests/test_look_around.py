"""Look-around (``planner.look_around``): the chain of looks the planner can take at a node,
each the best at what the looks before it left unseen, and the model's turn in place that
takes the next one. Off (1 look) by default: today's tables and actions.

On the scene of :mod:`tests.test_planners` (a table, a closed box, 8 view nodes).
"""

from __future__ import annotations

import argparse
import dataclasses
import random

import numpy as np
import pytest
import scipy.sparse

from genmos.local3d.config import PlannerConfig
from genmos.local3d.look_around import look_chains
from genmos.local3d.prior import region_belief
from genmos.local3d.views import near_current
from genmos.planning.model import MosModel
from genmos.planning.planners import POUCTPlanner
from genmos.planning.pomdp import MosState, Move
from tests.test_planners import Scene


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene()


def brute_chains(visible, weights, mass, first, k, exclude, share=0.0):
    """The greedy chains by definition: every view of the node scored densely, one at a time;
    a next look below ``share`` of the first look's score ends the chain."""
    n_nodes = len(first)
    d = len(visible) // n_nodes
    out = {}
    for n in range(n_nodes):
        seen = np.zeros(visible.shape[1], bool)
        chain = [first[n]]
        floor = share * float((weights[first[n]] * mass).sum())
        while len(chain) < k:
            seen |= visible[chain[-1]]
            left = np.where(seen, 0.0, mass)
            best, best_score = None, 0.0
            for v in range(n * d, (n + 1) * d):
                if v in chain or exclude[v]:
                    continue
                score = float((weights[v] * left).sum())
                if score > best_score:  # the first of equal scores, as np.argmax
                    best, best_score = v, score
            if best is None or best_score < floor:
                break
            out[chain[-1]] = best
            chain.append(best)
    return out


@pytest.mark.parametrize("seed", range(6))
def test_chains_match_the_greedy_definition(seed):
    rng = np.random.default_rng(seed)
    n_nodes, d, n_vox = 3, 5, 40
    visible = rng.random((n_nodes * d, n_vox)) < 0.3
    find = visible & (rng.random(visible.shape) < 0.5)
    weights = visible.astype(float) + find
    mass = rng.random(n_vox) ** 3
    exclude = rng.random(n_nodes * d) < 0.2
    first = [n * d + int(rng.integers(d)) for n in range(n_nodes)]
    for k in (2, 3, 5):
        got = look_chains(
            scipy.sparse.csr_matrix(weights), visible, mass, first, k, exclude=exclude
        )
        assert got == brute_chains(visible, weights, mass, first, k, exclude)
        for share in (0.2, 0.5, 1.0):
            shared = look_chains(
                scipy.sparse.csr_matrix(weights),
                visible,
                mass,
                first,
                k,
                exclude=exclude,
                min_share=share,
            )
            assert shared == brute_chains(visible, weights, mass, first, k, exclude, share)
            assert set(shared.items()) <= set(got.items())  # a share only cuts chains short
        for look, nxt in got.items():
            assert look // d == nxt // d  # the chain stays at its node
            assert not exclude[nxt] and nxt != look


def test_one_look_is_no_chain_and_a_chain_ends_when_nothing_is_left():
    visible = np.array([[1, 1, 0], [1, 1, 0], [0, 1, 0]], bool)  # one node, 3 views
    m = scipy.sparse.csr_matrix(visible.astype(float))
    mass = np.array([0.5, 0.5, 0.0])
    assert look_chains(m, visible, mass, [0], 1) == {}
    # after view 0 nothing is left for views 1 and 2: the chain stops at one look
    assert look_chains(m, visible, mass, [0], 3) == {}
    assert look_chains(m, visible, np.array([0.5, 0.5, 0.0]), [2], 3) == {2: 0}
    with pytest.raises(ValueError, match="look_around"):
        look_chains(m, visible, mass, [0], 0)


def test_a_share_drops_a_next_look_that_sees_less_than_that_of_the_first():
    # one node, 3 views: view 0 sees 0.6 of the mass, view 1 the next 0.3, view 2 the last 0.1
    visible = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1]], bool)
    m = scipy.sparse.csr_matrix(visible.astype(float))
    mass = np.array([0.6, 0.3, 0.1])
    assert look_chains(m, visible, mass, [0], 3) == {0: 1, 1: 2}
    assert look_chains(m, visible, mass, [0], 3, min_share=0.5) == {0: 1}  # 0.3 >= 0.3
    assert look_chains(m, visible, mass, [0], 3, min_share=0.51) == {}
    for bad in (-0.1, 1.5):
        with pytest.raises(ValueError, match="look_around_share"):
            look_chains(m, visible, mass, [0], 3, min_share=bad)


def test_a_turn_in_place_takes_the_next_look_of_the_chain(scene):
    t = scene.tables
    d = len(scene.views.visible[:-1]) // len(scene.graph)
    node = 2
    first, second = node * d + 1, node * d + 7
    model = MosModel(t, rng=random.Random(0))
    state = MosState(first, 0, (0, 1))
    t.belief_looks = [n * d for n in range(len(scene.graph))]
    try:
        assert model.sample(state, Move(node))[0].view == node * d  # no chain: the look
        t.next_look = {first: second}
        assert model.sample(state, Move(node))[0].view == second
        # a Move elsewhere, or a turn in place from a view off the chain: the node's look
        assert model.sample(state, Move(3))[0].view == 3 * d
        off = MosState(node * d + 3, 0, (0, 1))
        assert model.sample(off, Move(node))[0].view == node * d
    finally:
        t.belief_looks = None
        t.next_look = None


def test_the_planner_sets_the_chains_for_its_plan_only(scene):
    ctx = scene.context([region_belief(scene.mask), region_belief(scene.mask)], seed=2)
    d = len(scene.views.visible[:-1]) // len(scene.graph)
    looks = [n * d for n in range(len(scene.graph))]
    chains = look_chains(
        scene.views.look_matrix,
        scene.views.visible,
        np.ones(scene.views.visible.shape[1]),
        looks,
        3,
        exclude=near_current(scene.views),
    )
    assert len(chains) == 2 * len(scene.graph)
    seen = []

    class Spy(dict):
        def get(self, key, default=None):
            seen.append(key)
            return super().get(key, default)

    ctx = dataclasses.replace(ctx, look_views=looks, next_looks=Spy(chains))
    planner = POUCTPlanner(PlannerConfig(kind="pouct", num_sims=200, max_depth=8))
    planner.plan(ctx)
    assert seen  # the model asked the chains during the plan
    assert scene.tables.next_look is None and scene.tables.belief_looks is None


def test_config_defaults_to_one_look_and_names_the_field_when_wrong():
    assert PlannerConfig().look_around == 1
    assert PlannerConfig(look_around=3).look_around == 3
    for bad in (0, 5, "2", 2.0):
        with pytest.raises(ValueError, match="look_around"):
            PlannerConfig(look_around=bad)
    assert PlannerConfig().look_around_share == 0.0
    assert PlannerConfig(look_around_share=0.5).look_around_share == 0.5
    for bad in (-0.1, 1.5, "half"):
        with pytest.raises(ValueError, match="look_around_share"):
            PlannerConfig(look_around_share=bad)


def test_bench_paper_takes_look_around_and_leaves_the_rows_alone_without_it():
    from genmos.bench import paper

    parser = argparse.ArgumentParser()
    paper.add_search_arguments(parser)
    search = paper.search_overrides(parser.parse_args(["--look-around", "2"]))
    assert search == {"look_around": 2}
    targets = {"t": np.array([1.0, 1.0, 0.06])}
    for name in ("occupancy-32-pouct", "uniform-16-pouct"):
        setting = paper.BY_NAME[name]
        on = paper.agent_config(setting, targets, 1, search=search)
        off = paper.agent_config(setting, targets, 1)
        assert on.planner.look_around == 2 and off.planner.look_around == 1
        assert dataclasses.replace(on, planner=off.planner) == off
    for bad in (["--look-around", "0"], ["--look-around", "5"], ["--look-around", "x"]):
        with pytest.raises(SystemExit):
            parser.parse_args(bad)
    args = parser.parse_args(["--look-around", "3", "--look-around-share", "0.5"])
    search = paper.search_overrides(args)
    assert search == {"look_around": 3, "look_around_share": 0.5}
    on = paper.agent_config(paper.BY_NAME["occupancy-32-pouct"], targets, 1, search=search)
    assert on.planner.look_around_share == 0.5
    for bad in (
        ["--look-around-share", "-1"],
        ["--look-around-share", "2"],
        ["--look-around-share", "x"],
    ):
        with pytest.raises(SystemExit):
            parser.parse_args(bad)


def test_the_agent_hands_the_planner_chains_from_each_nodes_look_only_when_asked():
    from genmos.agent import Observation
    from genmos.bench import paper
    from genmos.local3d.agent import LocalSearchAgent

    setting = paper.BY_NAME["occupancy-16-pouct"]
    room = paper.make_room(3, paper.CAMERA)
    pose = paper.start_pose(3, room)
    contexts = {}
    for k in (1, 3):
        config = paper.agent_config(setting, room.targets, 3, search={"look_around": k})
        agent = LocalSearchAgent(config, room.points, pose)
        agent.update(Observation(pose, room.detect(pose)))
        contexts[k] = agent._context()
    assert contexts[1].next_looks is None
    ctx = contexts[3]
    d = len(ctx.views.visible[:-1]) // len(ctx.graph)
    near = near_current(ctx.views)
    for node, first in enumerate(ctx.look_views):
        second = ctx.next_looks.get(first)
        assert second is not None and second // d == node and not near[second]
        third = ctx.next_looks.get(second)
        assert third is None or (third // d == node and third not in (first, second))
