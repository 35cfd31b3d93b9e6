"""The memory of visits (``planner.revisit_cost``): a planned Move back to a node the robot has
taken a frame at costs that many seconds more; a turn in place, or a Move to a node never
visited, costs what it did. Off (0) by default: today's tables and actions.

The model's tests on the scene of :mod:`tests.test_planners` (a table, a closed box, 8 view
nodes); the agent's on `genmos bench paper`'s room.
"""

from __future__ import annotations

import argparse
import dataclasses
import random

import numpy as np
import pytest

from genmos.agent import Observation
from genmos.bench import paper
from genmos.local3d.agent import REFUSED_M, LocalSearchAgent
from genmos.local3d.config import PlannerConfig
from genmos.local3d.prior import region_belief
from genmos.planning.model import MosModel
from genmos.planning.planners import POUCTPlanner
from genmos.planning.pomdp import MosState, Move
from genmos.planning.tables import Tables
from tests.test_planners import Scene


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene()


def test_a_move_back_costs_the_key_more_and_nothing_else(scene):
    t = scene.tables
    n = len(scene.graph)
    visited = np.zeros(n, bool)
    visited[[1, 4, 6]] = True
    cost = 7.25
    rng = np.random.default_rng(0)
    views = rng.choice(len(t.node_of), size=12, replace=False).tolist() + [scene.views.current]
    for view in views:
        state = MosState(view, 0, (3, 40))
        for node in range(n):
            t.revisit = None
            before = MosModel(t, rng=random.Random(1)).sample(state, Move(node))
            t.set_revisits(visited, cost)
            try:
                after = MosModel(t, rng=random.Random(1)).sample(state, Move(node))
            finally:
                t.revisit = None
            extra = cost if visited[node] and node != t.node_of[view] else 0.0
            assert after[2] == before[2] - extra  # the reward: minus the cost
            assert before[2] == -t.view_cost[view][after[0].view]  # today's: the travel
            assert after[0] == before[0] and after[1] == before[1] and after[3] == before[3]


def test_no_visit_or_no_cost_is_no_memory_and_bad_values_are_refused(scene):
    t = scene.tables
    n = len(scene.graph)
    try:
        t.set_revisits(np.zeros(n, bool), 5.0)
        assert t.revisit is None
        t.set_revisits(np.ones(n, bool), 0.0)
        assert t.revisit is None
        t.set_revisits(np.eye(n, dtype=bool)[2], 3.0)
        assert t.revisit == [3.0 if j == 2 else 0.0 for j in range(n)]
        for bad in (-1.0, float("nan"), float("inf")):
            with pytest.raises(ValueError, match="revisit_cost"):
                t.set_revisits(np.ones(n, bool), bad)
        with pytest.raises(ValueError, match="one flag per node"):
            t.set_revisits(np.ones(n + 1, bool), 1.0)
    finally:
        t.revisit = None


def test_the_planner_sets_the_memory_for_its_plan_only(scene, monkeypatch):
    ctx = scene.context([region_belief(scene.mask), region_belief(scene.mask)], seed=2)
    calls, read = [], []
    real = Tables.set_revisits

    def spy(self, visited, cost, by="node"):
        calls.append((np.array(visited), cost))
        real(self, visited, cost, by)
        read.append(self.revisit)

    monkeypatch.setattr(Tables, "set_revisits", spy)
    visited = np.zeros(len(scene.graph), bool)
    visited[[0, 3]] = True
    config = PlannerConfig(kind="pouct", num_sims=100, max_depth=6, revisit_cost=4.0)
    POUCTPlanner(config).plan(dataclasses.replace(ctx, visited=visited))
    assert len(calls) == 1 and calls[0][1] == 4.0 and (calls[0][0] == visited).all()
    assert read[0] == [4.0 if j in (0, 3) else 0.0 for j in range(len(scene.graph))]
    assert scene.tables.revisit is None  # only for that plan
    POUCTPlanner(config).plan(ctx)  # no visits handed over (the default): no memory asked
    assert len(calls) == 1 and scene.tables.revisit is None


def test_config_defaults_to_no_memory_and_names_the_field_when_wrong():
    assert PlannerConfig().revisit_cost == 0.0
    assert PlannerConfig(revisit_cost=5.0).revisit_cost == 5.0
    for bad in (-1.0, 101.0, float("nan"), float("inf"), "5"):
        with pytest.raises(ValueError, match="revisit_cost"):
            PlannerConfig(revisit_cost=bad)


def test_bench_paper_takes_revisit_cost_and_leaves_the_rows_alone_without_it():
    parser = argparse.ArgumentParser()
    paper.add_search_arguments(parser)
    assert paper.search_overrides(parser.parse_args([])) == {}
    search = paper.search_overrides(parser.parse_args(["--revisit-cost", "5"]))
    assert search == {"revisit_cost": 5.0}
    setting = paper.BY_NAME["occupancy-32-pouct"]
    room = paper.make_room(1, paper.CAMERA)
    on = paper.agent_config(setting, room.targets, 1, search=search)
    off = paper.agent_config(setting, room.targets, 1)
    assert on.planner.revisit_cost == 5.0 and off.planner.revisit_cost == 0.0
    for bad in ("-1", "101", "nan", "x"):
        with pytest.raises(SystemExit):
            parser.parse_args(["--revisit-cost", bad])


def search(
    seed: int,
    steps: int,
    search: dict | None = None,
    zero_memory: bool = False,
    monkeypatch=None,
    flags_of=lambda agent: agent._visited_nodes(),
):
    """A few steps of occupancy-16's search (300 simulations a plan) with bench paper's
    ``search`` options: the actions taken, the agent, and per plan the memory's flags
    (``flags_of(agent)``, the visited nodes by default). With ``zero_memory``, the memory is
    set up as asked but adds 0 s (its machinery alone)."""
    setting = paper.BY_NAME["occupancy-16-pouct"]
    room = paper.make_room(seed, paper.CAMERA)
    config = paper.agent_config(setting, room.targets, seed, search=search or {})
    config = dataclasses.replace(
        config, planner=config.planner.model_copy(update={"num_sims": 300, "max_depth": 8})
    )
    if zero_memory:
        real = Tables.set_revisits

        def zero(self, visited, cost, by="node"):
            real(self, visited, cost, by)
            if self.revisit is not None:
                self.revisit = [0.0] * len(self.revisit)

        monkeypatch.setattr(Tables, "set_revisits", zero)
    pose = paper.start_pose(seed, room)
    agent = LocalSearchAgent(config, room.points, pose)
    agent.update(Observation(pose, room.detect(pose)))
    actions, flags = [], []
    for _ in range(steps):
        if agent.done:
            break
        action = agent.plan()
        flags.append(flags_of(agent))
        actions.append((action.action_id, None if not hasattr(action, "viewpoint") else
                        tuple(np.round(action.viewpoint.position, 12))))  # fmt: skip
        pose = paper.act(agent, pose, action, lambda p: (p, room.detect(p)))
    return actions, agent, flags


NODE = {"revisit_cost": 5.0}


def test_default_takes_todays_actions_and_the_memory_alone_changes_nothing(monkeypatch):
    base, agent, flags = search(4, 5)
    assert all(f is None for f in flags)  # the default hands the planner no memory
    assert all(c.planner.revisit_cost == 0.0 for c in [agent.config])
    zero, _, zflags = search(4, 5, NODE, zero_memory=True, monkeypatch=monkeypatch)
    assert any(f is not None and f.any() for f in zflags)  # the memory was there...
    assert zero == base  # ...and at 0 s it changes no action: the cost is all it adds


def test_the_memory_is_deterministic_and_marks_the_nodes_where_frames_were_taken():
    a, agent, flags = search(4, 5, NODE)
    b, _, _ = search(4, 5, NODE)
    assert a == b
    frames = np.array([p.position for _, p in agent.history])
    positions = agent._graph.positions
    brute = [
        any(np.linalg.norm(positions[j] - f) <= REFUSED_M for f in frames)
        for j in range(len(positions))
    ]
    assert agent._visited_nodes().tolist() == brute
    assert agent._visited_nodes().any()
    assert flags[0] is not None  # the start: where the first frame was taken
