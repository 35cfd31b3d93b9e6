"""POUCT search that stops on time: a hard ``planning_time`` cap, a deadline and a cancel flag.

pomdp-py's ``POUCT.plan`` runs its whole loop in compiled code: with ``num_sims`` set it ignores
``planning_time``, and nothing can stop it from outside. :func:`bounded_plan` drives the same
planner one simulation at a time instead (each ``plan`` call adds one simulation to the
agent's tree, so the tree, the random draws and the chosen action are those of one long call)
and, between simulations, checks:

- ``num_sims`` (a ``planning_time`` > 0 plans by time instead, as pomdp-py does, and is a hard
  cap: at most one simulation past it);
- the deadline of the :func:`genmos.interrupt.current` token: stop and return the best action
  of the tree so far;
- its cancel flag: raise :class:`genmos.interrupt.Cancelled`.

At least one simulation runs, so there is always an action to return.
"""

from __future__ import annotations

import time
from typing import Any

import pomdp_py

from genmos import interrupt


def bounded_plan(
    make_pouct: Any, agent: pomdp_py.Agent, num_sims: int, planning_time: float
) -> tuple[Any, int, float]:
    """(action, simulations, seconds) of a POUCT plan made by ``make_pouct(num_sims=1)``."""
    token = interrupt.current()
    pouct = make_pouct(num_sims=1)
    t0 = time.monotonic()
    by_time = planning_time > 0
    stop_at = t0 + planning_time if by_time else None
    sims, action = 0, None
    while True:
        token.check()
        action = pouct.plan(agent)
        sims += 1
        now = time.monotonic()
        if by_time:
            if now >= stop_at:
                break
        elif sims >= num_sims:
            break
        if token.deadline is not None and now >= token.deadline:
            break
    return action, sims, time.monotonic() - t0
