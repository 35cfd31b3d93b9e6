"""Local searches past ``max_local_searches``: the least recently used is dropped (not the
oldest made), its time stays in the totals, the belief of record is untouched by the drop, and a
return to a dropped region makes a fresh search whose belief still holds what the dropped one
learnt (it was folded into the record, and the 2D belief, frame by frame)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from hierarchy_helpers import SEED, START, ScriptedPlanner, answer, far_node, make_search, step

from genmos.agent import Observation, RegionRequest
from genmos.bench.hier import make_lobby
from genmos.geometry import Box3D
from genmos.local3d.observation import Detection
from genmos.planning.pomdp import STAY


@pytest.fixture(scope="module")
def world():
    return make_lobby(SEED)


def test_the_least_recently_used_search_is_dropped_and_its_time_kept(world):
    hs = make_search(world, max_local_searches=2)
    record = {k: v.copy() for k, v in hs.area_belief.log3d.items()}
    fake = {k: SimpleNamespace(planning_s=1.0 + k, update_s=0.5 * k) for k in range(4)}
    loc = hs.locals
    loc.activate((0, 0), fake[0], 1.0, 0)
    loc.activate((1, 0), fake[1], 1.0, 0)
    loc.activate((0, 0), fake[0], 1.0, 0)  # used again: now (1, 0) is the least recent
    loc.activate((2, 0), fake[2], 1.0, 0)
    assert list(loc.agents) == [(0, 0), (2, 0)]
    assert loc.dropped_planning_s == 2.0 and loc.dropped_update_s == 0.5
    loc.activate((3, 0), fake[3], 1.0, 0)
    assert set(loc.agents) == {(2, 0), (3, 0)} and loc.active is fake[3]
    assert hs.planning_s == pytest.approx(hs._global_planning_s + sum(1.0 + k for k in range(4)))
    assert hs.update_s == pytest.approx(hs._global_update_s + sum(0.5 * k for k in range(4)))
    for k, v in hs.area_belief.log3d.items():  # dropping writes nothing into the record
        assert np.array_equal(v, record[k])


def test_a_dropped_regions_return_starts_from_what_it_learnt(world):
    hs = make_search(world, local_max_steps=1, max_local_searches=1)
    hs.planner = ScriptedPlanner([STAY, far_node, STAY, STAY])
    hs.update(Observation(START, world.detect(START)))
    answer(hs, world, hs.plan())
    agent = hs.active
    step(hs, world, hs.plan())  # one local step
    seen = agent.camera.visible_volume(hs.camera_pose, agent.grid, agent.occupancy).coords
    seen = seen[agent.region[tuple(seen.T)]]
    mark = agent.grid.center(seen[len(seen) // 2][None], 0)[0]
    hs.update(Observation(hs.camera_pose, [Detection("cat", Box3D(mark, (0.05,) * 3))]))
    away = hs.plan()  # the step budget is spent: the global planner moves away
    step(hs, world, away)
    answer(hs, world, hs.plan())  # a Stay over there: the first search is dropped
    assert len(hs.local_agents) == 1 and agent not in hs.local_agents.values()
    planning = hs.planning_s
    assert planning >= agent.planning_s
    hs.active = None  # as if that local search had ended, and the robot came back
    hs.update(Observation(START, world.detect(START)))
    request = hs.plan()
    assert isinstance(request, RegionRequest)  # made afresh: the old one is gone
    answer(hs, world, request)
    fresh = hs.active
    assert fresh is not agent and len(hs.local_agents) == 1 and hs.planning_s >= planning
    peak = fresh.beliefs()["cat"].peak_position
    assert np.linalg.norm(np.subtract(peak, mark)) < 0.1  # the mark is in the record
