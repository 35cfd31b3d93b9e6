"""StayModel: the global planner's Stay cost and detection chance, learned from the local
searches that ended (exact values; the detection chance against Bayes' rule by hand), and the
hierarchy feeding it what a local search really took."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_hierarchy import START, ScriptedPlanner, answer, make_search, step, world  # noqa: F401

from genmos.agent import Observation, RegionRequest
from genmos.bench.hier import config
from genmos.global2d.stay_model import StayModel, detection_chance
from genmos.planning.pomdp import STAY


def quick_local():
    """The benchmark's local searches with 50 simulations a step (these tests plan a few)."""
    local = config(1).local
    return replace(local, planner=local.planner.model_copy(update={"num_sims": 50}))


def test_the_detection_chance_inverts_bayes_rule():
    # a box holding mass0 of the belief, frames that multiply "not seen" by L over the box and
    # leave the outside alone: the box then holds mass0 L / (mass0 L + 1 - mass0)
    rng = np.random.default_rng(0)
    for mass0, miss in rng.uniform(0.01, 0.99, size=(200, 2)):
        mass1 = mass0 * miss / (mass0 * miss + 1 - mass0)
        assert detection_chance(mass0, mass1) == pytest.approx(1 - miss, abs=1e-12)
    assert detection_chance(0.5, 0.2) == pytest.approx(0.75, abs=1e-15)


def test_the_detection_chance_is_clipped_and_defined_at_the_edges():
    assert detection_chance(0.2, 0.5) == 0.0  # the box gained mass (a detection there)
    assert detection_chance(0.0, 0.0) == 0.0  # nothing was in the box
    assert detection_chance(1.0, 1.0) == 0.0  # everything still is
    assert detection_chance(0.3, 0.0) == 1.0  # the box was cleared


def test_the_stay_model_is_a_running_mean_with_the_configured_prior():
    m = StayModel(30.0, 0.6)
    assert (m.stay_cost, m.local_success) == (30.0, 0.6)
    m.observe(40.0, 0.5, 0.2)  # 40 s, chance 0.75
    assert m.stay_cost == pytest.approx(35.0, abs=1e-12)
    assert m.local_success == pytest.approx(0.675, abs=1e-12)
    m.observe(60.0, 0.4, 0.4)  # 60 s, saw nothing: chance 0
    assert m.stay_cost == pytest.approx(130.0 / 3, abs=1e-12)
    assert m.local_success == pytest.approx(1.35 / 3, abs=1e-12)


def test_a_fixed_stay_model_keeps_the_configured_values():
    m = StayModel(30.0, 0.6, prior_weight=float("inf"))
    m.observe(40.0, 0.5, 0.2)
    assert (m.stay_cost, m.local_success) == (30.0, 0.6)


def test_the_chance_never_reaches_zero():
    m = StayModel(30.0, 0.6, prior_weight=0.0)
    m.observe(10.0, 0.4, 0.4)
    assert m.local_success == 1e-3


def test_an_ended_local_search_teaches_the_global_planner(world):  # noqa: F811
    hs = make_search(world, local_max_steps=2, local=quick_local())
    hs.planner = ScriptedPlanner([STAY])
    hs.update(Observation(START, world.detect(START)))
    request = hs.plan()
    assert isinstance(request, RegionRequest)
    t0 = hs.elapsed_s  # the Stay starts here: building its local agent is part of its cost
    answer(hs, world, request)
    agent = hs.active
    mass0 = hs._local_mass(agent)
    for _ in range(2):
        step(hs, world, hs.plan())
    t1, mass1 = hs.elapsed_s, hs._local_mass(agent)
    hs.planner = ScriptedPlanner([STAY])
    hs.plan()  # the step budget is spent: the search ends, the global planner plans
    assert len(hs.stay_model.costs) == 1
    # its duration: from the hand-over to the plan that ended it (nothing is timed in between)
    assert hs.stay_model.costs[0] == pytest.approx(t1 - t0, abs=1e-12)
    assert hs.stay_model.chances[0] == pytest.approx(detection_chance(mass0, mass1), abs=1e-12)
    assert 0.0 < hs.stay_model.chances[0] < 1.0
    # and the planner's tables carry the learned values
    assert hs._tables.stay_cost == pytest.approx(hs.stay_model.stay_cost)
    assert hs._tables.local_success == pytest.approx(hs.stay_model.local_success)


def test_a_fixed_stay_model_is_not_taught(world):  # noqa: F811
    hs = make_search(world, local_max_steps=1, stay_model="fixed", local=quick_local())
    hs.planner = ScriptedPlanner([STAY, STAY])
    hs.update(Observation(START, world.detect(START)))
    answer(hs, world, hs.plan())
    step(hs, world, hs.plan())
    hs.plan()
    assert hs._tables.stay_cost == hs.config.stay_cost
    assert hs._tables.local_success == hs.config.local_success
