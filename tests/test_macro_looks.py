"""The two-look Move (``planner.macro_looks``): a planned Move to another node takes the node's
first look and, while nothing is detected, its next looks, as one action of the planner's
model; the agent then takes those looks without planning. Off (1) by default: today's tables
and actions.

The model's tests on the scene of :mod:`tests.test_planners` (a table, a closed box, 8 view
nodes); the agent's on `genmos bench paper`'s room.
"""

from __future__ import annotations

import argparse
import random

import numpy as np
import pytest

import genmos.local3d.agent as agent_module
from genmos.bench import paper
from genmos.local3d.config import PlannerConfig
from genmos.planning.model import MosModel
from genmos.planning.planners import POUCTPlanner
from genmos.planning.pomdp import MosState, Move
from tests.test_planners import D, Scene
from tests.test_revisit import search


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene()


def _voxels(scene: Scene, first: int, second: int) -> tuple[int, int, int]:
    """A voxel the first look sees, one only the second sees, one neither sees."""
    seen1, seen2 = scene.views.visible[first], scene.views.visible[second]
    both_not = np.flatnonzero(~seen1 & ~seen2)
    a, b = np.flatnonzero(seen1), np.flatnonzero(seen2 & ~seen1)
    assert a.size and b.size and both_not.size
    return int(a[0]), int(b[0]), int(both_not[0])


def test_a_move_takes_the_next_look_only_while_nothing_is_detected(scene):
    t = scene.tables
    n_nodes = len(scene.graph)
    node = 5
    first, second = node * D, node * D + 3
    at_first, at_second, nowhere = _voxels(scene, first, second)
    start = next(v for v in range(n_nodes * D) if t.node_of[v] != node)
    t.belief_looks = [k * D for k in range(n_nodes)]
    try:
        for targets, found in (
            ((nowhere, nowhere), 0),
            ((at_first, nowhere), 0),
            ((nowhere, at_second), 0),
            ((at_second, at_first), 0),
            ((at_second, nowhere), 0b01),  # found targets are not detected again
        ):
            state = MosState(start, found, targets)
            t.macro_next = None
            one = MosModel(t, rng=random.Random(1)).sample(state, Move(node))
            t.macro_next = {first: second}
            two = MosModel(t, rng=random.Random(1)).sample(state, Move(node))
            bits1 = t.detected(first, targets) & ~found
            assert one[0].view == first and one[2] == -t.view_cost[start][first] and one[3] == 1
            if bits1:  # detected at the first look: it stops there, today's outcome
                assert two == one
            else:  # nothing at the first: the second look too, charged and counted
                bits2 = t.detected(second, targets) & ~found
                assert two[0] == MosState(second, found, targets, bits2)
                assert two[2] == -(t.view_cost[start][first] + t.view_cost[first][second])
                assert two[3] == 2
            # a turn in place is one look, as today
            here = t.node_of[start]
            t.macro_next = {here * D: here * D + 1}
            t.belief_looks[here] = here * D
            inplace = MosModel(t, rng=random.Random(1)).sample(state, Move(here))
            t.macro_next = None
            assert inplace == MosModel(t, rng=random.Random(1)).sample(state, Move(here))
    finally:
        t.belief_looks = None
        t.macro_next = None


def test_a_chain_of_three_looks_ends_at_the_first_detection(scene):
    t = scene.tables
    node = 2
    a, b, c = node * D, node * D + 2, node * D + 5
    seen_ab = scene.views.visible[a] | scene.views.visible[b]
    only_c = np.flatnonzero(scene.views.visible[c] & ~seen_ab)
    nowhere = np.flatnonzero(~seen_ab & ~scene.views.visible[c])
    assert only_c.size and nowhere.size
    start = next(v for v in range(len(t.node_of) - 1) if t.node_of[v] != node)
    t.belief_looks = [k * D for k in range(len(scene.graph))]
    t.macro_next = {a: b, b: c}
    try:
        state = MosState(start, 0, (int(only_c[0]), int(nowhere[0])))
        s, o, r, steps = MosModel(t, rng=random.Random(3)).sample(state, Move(node))
        assert s.view == c and s.seen == 0b01 and steps == 3
        assert r == -(t.view_cost[start][a] + t.view_cost[a][b] + t.view_cost[b][c])
    finally:
        t.belief_looks = None
        t.macro_next = None


def test_the_planner_sets_the_chain_for_its_plan_only(scene, monkeypatch):
    from genmos.local3d.prior import region_belief

    ctx = scene.context([region_belief(scene.mask), region_belief(scene.mask)], seed=2)
    read = []
    real = MosModel.sample

    def spy(self, state, action):
        read.append(self.t.macro_next)
        return real(self, state, action)

    monkeypatch.setattr(MosModel, "sample", spy)
    chain = {0: 1, 1: 2}
    config = PlannerConfig(kind="pouct", num_sims=50, max_depth=4)
    ctx.macro_looks = chain
    POUCTPlanner(config).plan(ctx)
    assert read and all(m is chain for m in read)
    assert scene.tables.macro_next is None  # only for that plan
    read.clear()
    ctx.macro_looks = None
    POUCTPlanner(config).plan(ctx)
    assert read and all(m is None for m in read)


def _chains_of(agent):
    """Per plan: whether a two-look Move is under way, and whether the plan was its next look."""
    return agent._macro is not None, bool(agent.last_stats.get("macro_look"))


def test_default_takes_todays_actions_and_an_empty_chain_changes_nothing(monkeypatch):
    base, agent, macros = search(4, 5, flags_of=_chains_of)
    assert agent.config.planner.macro_looks == 1
    assert macros and not any(m or f for m, f in macros)  # the default never chains a look
    monkeypatch.setattr(agent_module, "look_chains", lambda *a, **k: {})
    empty, _, _ = search(4, 5, {"macro_looks": 2}, flags_of=_chains_of)
    assert empty == base  # the key's machinery with no next look: today's actions


def test_the_agent_takes_the_planned_next_look_without_planning():
    actions, agent, macros = search(4, 12, {"macro_looks": 2}, flags_of=_chains_of)
    again, _, _ = search(4, 12, {"macro_looks": 2}, flags_of=_chains_of)
    assert actions == again  # seeded
    ids = [a for a, _ in actions]
    follows = [k for k, (_, follow) in enumerate(macros) if follow]
    assert follows, "no two-look Move was taken in 12 steps"
    assert all(k > 0 and macros[k - 1][0] and "move" in ids[k - 1] for k in follows)
    poses = [p for _, p in agent.history[1:]]  # the pose after each action
    for k in follows:
        # the next look: from where the Move arrived, another direction
        assert np.allclose(poses[k].position, poses[k - 1].position)
        assert not np.allclose(poses[k].rotation[:, 2], poses[k - 1].rotation[:, 2])


def test_config_defaults_to_one_look_and_names_the_field_when_wrong():
    assert PlannerConfig().macro_looks == 1 and PlannerConfig().macro_looks_share == 0.0
    assert PlannerConfig(macro_looks=2, macro_looks_share=0.5).macro_looks_share == 0.5
    for bad in (0, 5, "2", True, 1.5):
        with pytest.raises(ValueError, match="macro_looks"):
            PlannerConfig(macro_looks=bad)
    for bad in (-0.1, 1.5, float("nan"), "0.5"):
        with pytest.raises(ValueError, match="macro_looks_share"):
            PlannerConfig(macro_looks_share=bad)


def test_the_share_reaches_the_chains(monkeypatch):
    asked = []
    real = agent_module.look_chains

    def spy(*args, **kwargs):
        asked.append(kwargs.get("min_share"))
        return real(*args, **kwargs)

    monkeypatch.setattr(agent_module, "look_chains", spy)
    search(4, 2, {"macro_looks": 2, "macro_looks_share": 0.5})
    assert asked and all(s == 0.5 for s in asked)


def test_bench_paper_takes_macro_looks_and_leaves_the_rows_alone_without_it():
    parser = argparse.ArgumentParser()
    paper.add_search_arguments(parser)
    assert paper.search_overrides(parser.parse_args([])) == {}
    search = paper.search_overrides(parser.parse_args(["--macro-looks", "2"]))
    assert search == {"macro_looks": 2}
    setting = paper.BY_NAME["occupancy-32-pouct"]
    room = paper.make_room(1, paper.CAMERA)
    on = paper.agent_config(setting, room.targets, 1, search=search)
    off = paper.agent_config(setting, room.targets, 1)
    assert on.planner.macro_looks == 2 and off.planner.macro_looks == 1
    for bad in ("0", "5", "x", "1.5"):
        with pytest.raises(SystemExit):
            parser.parse_args(["--macro-looks", bad])
    both = ["--macro-looks", "2", "--macro-looks-share", "0.5"]
    search = paper.search_overrides(parser.parse_args(both))
    assert search == {"macro_looks": 2, "macro_looks_share": 0.5}
    on = paper.agent_config(setting, room.targets, 1, search=search)
    assert on.planner.macro_looks_share == 0.5 and off.planner.macro_looks_share == 0.0
    for bad in ("-0.1", "1.5", "nan", "x"):
        with pytest.raises(SystemExit):
            parser.parse_args(["--macro-looks-share", bad])
