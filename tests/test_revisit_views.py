"""The memory of views taken (``planner.revisit_by: view``): with ``revisit_cost`` S, any
planned action that lands on a view already taken (a frame within ``REFUSED_M`` of its position,
its axis within the camera's half field of view of the view's) costs S more, a Move or a turn in
place; a visited node's other views cost what they did. ``node``, the default, is
:mod:`tests.test_revisit`'s memory.

The model's tests on the scene of :mod:`tests.test_planners`; the agent's on `genmos bench
paper`'s room.
"""

from __future__ import annotations

import argparse
import dataclasses
import random

import numpy as np
import pytest

from genmos.bench import paper
from genmos.local3d.agent import REFUSED_M
from genmos.local3d.config import PlannerConfig
from genmos.local3d.prior import region_belief
from genmos.planning.model import MosModel
from genmos.planning.planners import POUCTPlanner
from genmos.planning.pomdp import MosState, Move
from genmos.planning.tables import Tables
from tests.test_planners import Scene
from tests.test_revisit import search as revisit_search


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene()


def _sample(t, state, action, taken=None, cost=0.0):
    """MosModel's sample of ``action`` with the view memory ``taken`` at ``cost`` (or none)."""
    t.revisit, t.revisit_by_view = None, False
    if taken is not None:
        t.set_revisits(taken, cost, "view")
    try:
        return MosModel(t, rng=random.Random(1)).sample(state, action)
    finally:
        t.revisit, t.revisit_by_view = None, False


def test_a_taken_view_costs_the_key_more_and_a_visited_nodes_other_views_nothing(scene):
    t, views = scene.tables, scene.views
    n, n_views = len(scene.graph), len(t.node_of)
    per_node = [np.flatnonzero(views.node_of[:-1] == j) for j in range(n)]
    looks = [int(v[0]) for v in per_node]  # where a Move to each node lands
    taken = np.zeros(n_views, bool)
    taken[per_node[1][3]] = True  # node 1 visited, but looking another way than its look
    taken[looks[4]] = True  # node 4's look was taken
    taken[per_node[6][[0, 2]]] = True  # node 6's look and another
    cost = 7.25
    t.belief_looks = looks
    try:
        rng = np.random.default_rng(0)
        starts = rng.choice(n_views, size=12, replace=False).tolist() + [views.current, looks[4]]
        for view in starts:
            state = MosState(view, 0, (3, 40))
            for node in range(n):
                before = _sample(t, state, Move(node))
                after = _sample(t, state, Move(node), taken, cost)
                landed = after[0].view
                assert landed == looks[node]
                extra = cost if node in (4, 6) else 0.0  # turns in place included
                assert after[2] == before[2] - extra
                assert before[2] == -t.view_cost[view][landed]  # today's: the travel
                assert after[0] == before[0] and after[1] == before[1] and after[3] == before[3]
        # a turn in place at node 4, from its taken look, pays S: it looks that way again
        state = MosState(looks[4], 0, (3, 40))
        assert _sample(t, state, Move(4), taken, cost)[2] == _sample(t, state, Move(4))[2] - cost
    finally:
        t.belief_looks = None


def test_view_flags_are_checked_and_the_mode_is_named_when_wrong(scene):
    t = scene.tables
    n, n_views = len(scene.graph), len(t.node_of)
    try:
        t.set_revisits(np.zeros(n_views, bool), 5.0, "view")
        assert t.revisit is None
        t.set_revisits(np.eye(n_views, dtype=bool)[5], 2.0, "view")
        assert t.revisit_by_view and t.revisit == [2.0 if v == 5 else 0.0 for v in range(n_views)]
        with pytest.raises(ValueError, match="one flag per view"):
            t.set_revisits(np.ones(n, bool), 1.0, "view")
        with pytest.raises(ValueError, match="planner.revisit_by"):
            t.set_revisits(np.ones(n, bool), 1.0, "views")
        with pytest.raises(ValueError, match="revisit_cost"):
            t.set_revisits(np.ones(n_views, bool), -1.0, "view")
        t.set_revisits(np.eye(n, dtype=bool)[2], 3.0)  # the default is the node memory
        assert not t.revisit_by_view and len(t.revisit) == n
    finally:
        t.revisit, t.revisit_by_view = None, False
    assert PlannerConfig().revisit_by == "node"
    assert PlannerConfig(revisit_by="view").revisit_by == "view"
    for bad in ("views", "", 1):
        with pytest.raises(ValueError, match="revisit_by"):
            PlannerConfig(revisit_by=bad)


def test_the_planner_hands_the_mode_over_for_its_plan_only(scene, monkeypatch):
    ctx = scene.context([region_belief(scene.mask), region_belief(scene.mask)], seed=2)
    calls = []
    real = Tables.set_revisits

    def spy(self, visited, cost, by="node"):
        real(self, visited, cost, by)
        calls.append((by, self.revisit_by_view, self.revisit))

    monkeypatch.setattr(Tables, "set_revisits", spy)
    taken = np.zeros(len(scene.tables.node_of), bool)
    taken[[0, 7]] = True
    config = PlannerConfig(
        kind="pouct", num_sims=100, max_depth=6, revisit_cost=4.0, revisit_by="view"
    )
    POUCTPlanner(config).plan(dataclasses.replace(ctx, visited=taken))
    assert calls[0][:2] == ("view", True)
    assert calls[0][2] == [4.0 if v in (0, 7) else 0.0 for v in range(len(taken))]
    assert scene.tables.revisit is None and not scene.tables.revisit_by_view


def test_bench_paper_takes_revisit_by():
    parser = argparse.ArgumentParser()
    paper.add_search_arguments(parser)
    args = parser.parse_args(["--revisit-cost", "5", "--revisit-by", "view"])
    search = paper.search_overrides(args)
    assert search == {"revisit_cost": 5.0, "revisit_by": "view"}
    setting = paper.BY_NAME["occupancy-32-pouct"]
    room = paper.make_room(1, paper.CAMERA)
    assert paper.agent_config(setting, room.targets, 1, search=search).planner.revisit_by == "view"
    assert paper.agent_config(setting, room.targets, 1).planner.revisit_by == "node"
    with pytest.raises(SystemExit):
        parser.parse_args(["--revisit-by", "pose"])


def search(seed, steps, search=None, zero_memory=False, monkeypatch=None):
    """test_revisit's few steps of occupancy-16's search, the flags being the taken views."""
    return revisit_search(seed, steps, search, zero_memory, monkeypatch, lambda a: a._taken_views())


VIEW = {"revisit_cost": 5.0, "revisit_by": "view"}


def test_the_view_memory_alone_changes_nothing_and_is_deterministic(monkeypatch):
    base, _, _ = search(4, 5)
    zero, _, zflags = search(4, 5, VIEW, zero_memory=True, monkeypatch=monkeypatch)
    assert any(f is not None and f.any() for f in zflags)  # the memory was there...
    assert zero == base  # ...and at 0 s it changes no action: the cost is all it adds
    monkeypatch.undo()
    a, agent, _ = search(4, 5, VIEW)
    b, _, _ = search(4, 5, VIEW)
    assert a == b
    # the taken views by brute force: a frame within REFUSED_M, its axis within half the fov
    views = agent._views
    cos_half = np.cos(np.arctan(min(agent.camera.tan_h, agent.camera.tan_v)))
    frames = [p for _, p in agent.history]
    brute = [
        any(
            np.linalg.norm(views.poses[v].position - f.position) <= REFUSED_M
            and float(views.directions[v] @ f.rotation[:, 2]) >= cos_half
            for f in frames
        )
        for v in range(len(views.node_of))
    ]
    taken = agent._taken_views()
    assert taken.tolist() == brute and taken[views.current]  # the last frame's own view
    assert taken.sum() < len(taken)  # not every view at the nodes visited
