"""Interruptible planning: a CancelToken's flag and deadline stop POUCT between simulations,
``planning_time`` is a hard cap even with ``num_sims`` set, and one-simulation-at-a-time search
builds exactly the tree of pomdp-py's single call (so seeded plans are unchanged)."""

from __future__ import annotations

import functools
import random
import threading
import time

import pomdp_py
import pytest
from pomdp_py.problems.tiger.tiger_problem import TigerProblem

from genmos import interrupt
from genmos.bounded_pouct import bounded_plan


def tiger_agent():
    return TigerProblem.create("tiger-left", 0.5, 0.15).agent


def make(**kw):
    base = dict(max_depth=30, discount_factor=0.95, exploration_const=50.0, planning_time=-1.0)
    base["rollout_policy"] = tiger_agent().policy_model
    return functools.partial(pomdp_py.POUCT, **(base | kw))


def tree_of(agent):
    root = agent.tree
    return sorted((str(a), root[a].num_visits, round(root[a].value, 6)) for a in root.children)


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_one_simulation_at_a_time_builds_pomdp_pys_tree(seed):
    make_pouct = make()
    random.seed(seed)
    whole = tiger_agent()
    action_whole = make_pouct(num_sims=300).plan(whole)
    random.seed(seed)
    chunked = tiger_agent()
    action_chunked, sims, _ = bounded_plan(make_pouct, chunked, 300, -1.0)
    assert sims == 300
    assert action_chunked == action_whole
    assert tree_of(chunked) == tree_of(whole)
    assert sum(v for _, v, _ in tree_of(chunked)) >= 290  # the first one only expands the root


def test_planning_time_caps_a_plan_with_num_sims_set():
    t0 = time.monotonic()
    action, sims, seconds = bounded_plan(make(max_depth=60), tiger_agent(), 10**8, 0.3)
    wall = time.monotonic() - t0
    assert action is not None and 0 < sims < 10**8
    assert 0.3 <= seconds < 0.3 + 0.5 and wall < 1.5


def test_a_deadline_returns_the_best_action_so_far():
    token = interrupt.CancelToken.after(0.2)
    t0 = time.monotonic()
    with interrupt.scope(token):
        action, sims, _ = bounded_plan(make(), tiger_agent(), 10**8, -1.0)
    assert action is not None and sims >= 1
    assert time.monotonic() - t0 < 1.0


def test_a_passed_deadline_still_runs_one_simulation():
    with interrupt.scope(interrupt.CancelToken.after(0.0)):
        action, sims, _ = bounded_plan(make(), tiger_agent(), 10**8, -1.0)
    assert action is not None and sims == 1


def test_cancel_from_another_thread_stops_the_plan_promptly():
    token = interrupt.CancelToken()
    result = {}

    def run():
        try:
            with interrupt.scope(token):
                bounded_plan(make(max_depth=60), tiger_agent(), 10**8, -1.0)
        except interrupt.Cancelled as exc:
            result["cancelled"] = (str(exc), time.monotonic())

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    time.sleep(0.3)
    t_cancel = time.monotonic()
    token.cancel("the session was reset")
    worker.join(5.0)
    assert not worker.is_alive()
    reason, t_stopped = result["cancelled"]
    assert reason == "the session was reset"
    assert t_stopped - t_cancel < 1.0


def test_token_basics():
    assert interrupt.current().remaining() == float("inf")
    token = interrupt.CancelToken.after(10)
    assert 9 < token.remaining() <= 10 and not token.expired() and not token.cancelled
    inner = interrupt.CancelToken.after(100)
    with interrupt.scope(token), interrupt.scope(inner) as got:
        assert got is inner and interrupt.current() is inner
        assert inner.remaining() <= 10  # the enclosing deadline applies
    assert interrupt.current().deadline is None
    token.cancel("x")
    token.cancel("y")  # the first reason stays
    with pytest.raises(interrupt.Cancelled, match="^x$"):
        token.check()
