"""Every search owns its random generators (#14): planning never touches Python's global
``random`` (pomdp-py's draws included), so two identical seeded searches on two threads at once
choose the same actions as one alone."""

from __future__ import annotations

import random
import threading

import pytest
from test_local_agent import POINTS, START, config

from genmos.agent import Observation
from genmos.local3d.agent import LocalSearchAgent

STEPS = 4


def run_search(seed: int, barrier: threading.Barrier | None = None) -> list[str]:
    agent = LocalSearchAgent(config(seed=seed, targets=("cup", "book")), POINTS, START)
    if barrier is not None:
        barrier.wait()
    actions = []
    for _ in range(STEPS):
        action = agent.plan()
        actions.append(repr(action))
        pose = getattr(action, "viewpoint", agent.camera_pose)
        agent.update(Observation(pose, action_id=action.action_id))
    return actions


def test_planning_never_touches_pythons_global_random(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the global random generator was used")

    for name in (
        "seed",
        "getstate",
        "setstate",
        "random",
        "randint",
        "choice",
        "shuffle",
        "sample",
    ):
        monkeypatch.setattr(random, name, refuse)
    assert len(run_search(3)) == STEPS


def test_two_seeded_searches_on_two_threads_choose_the_actions_of_one_alone():
    alone = run_search(5)
    barrier = threading.Barrier(2)
    results: dict[int, list[str]] = {}
    errors: list[BaseException] = []

    def worker(k: int) -> None:
        try:
            results[k] = run_search(5, barrier)
        except BaseException as e:  # surfaced below
            errors.append(e)

    random.seed(11)
    state = random.getstate()
    threads = [threading.Thread(target=worker, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    if errors:
        raise errors[0]
    assert results[0] == alone and results[1] == alone
    assert random.getstate() == state, "planning changed the caller's global generator"


@pytest.mark.parametrize("seed", [0, 1])
def test_the_same_seed_gives_the_same_search(seed):
    assert run_search(seed) == run_search(seed)
