"""How a hierarchical search counts its time: a resumed local search's first plan, made inside
the global plan, counts once; bench floor's trials report their CPU time beside wall time."""

from __future__ import annotations

import types

import pytest
from hierarchy_helpers import SEED, START, ScriptedPlanner, answer, far_node, make_search, step

import genmos.global2d.hierarchy as hierarchy
import genmos.local3d.agent as local_agent
from genmos.agent import Observation, RegionRequest
from genmos.bench import floor as bench_floor
from genmos.bench.hier import make_lobby
from genmos.planning.pomdp import STAY


class TickClock:
    """A clock that moves one second at every reading."""

    def __init__(self):
        self.now = 0.0

    def perf_counter(self) -> float:
        self.now += 1.0
        return self.now


def test_a_resumed_local_search_plan_counts_once(monkeypatch):
    world = make_lobby(SEED)
    hs = make_search(world, local_max_steps=1)
    hs.planner = ScriptedPlanner([STAY, far_node, STAY, STAY])
    hs.update(Observation(START, world.detect(START)))
    request = hs.plan()
    answer(hs, world, request)
    agent = hs.active
    step(hs, world, hs.plan())  # one local step, then back to the global level
    step(hs, world, hs.plan())  # away
    answer(hs, world, hs.plan())  # a second local search over there
    hs.active = None
    hs.update(Observation(START, world.detect(START)))  # back at the first one's region
    # the agents read a clock that moves 1 s per reading: the resuming plan reads it 4 times
    # (global start, local start and end, global end), so it takes 3 s, 1 s of them local
    clock = TickClock()
    fake = types.SimpleNamespace(perf_counter=clock.perf_counter)
    monkeypatch.setattr(hierarchy, "time", fake)
    monkeypatch.setattr(local_agent, "time", fake)
    before, local_before = hs.planning_s, agent.planning_s
    resumed = hs.plan()
    assert not isinstance(resumed, RegionRequest) and hs.active is agent
    assert clock.now == 4.0
    assert agent.planning_s - local_before == pytest.approx(1.0)
    assert hs.planning_s - before == pytest.approx(3.0)  # not 4: the local second once


def test_bench_floor_trials_report_their_cpu_time():
    row = bench_floor.run_trial(50.0, "pouct", "prior", 0, max_steps=3)
    assert 0.0 < row["cpu_s"]
    (summary,) = bench_floor.summarise([row, {**row, "cpu_s": 3 * row["cpu_s"]}])
    assert summary["cpu_s"] == pytest.approx(2 * row["cpu_s"])
