"""MosModel and MosPolicy: the search POMDP's blackbox model and its rollout, on the tables.

:class:`MosModel` (a pomdp-py BlackboxModel) does transition, observation and reward in a single
call; :class:`MosPolicy` gives the actions available in a state and a heuristic rollout in one
of two kinds:

- ``state`` (the paper's): Find when a target of the sampled state is in view, Stay when the
  level has local searches and one covers a target, else a uniform choice among the Moves that
  bring the camera closer to some unfound target of the state. It knows where the targets are,
  so a rollout walks straight to them.
- ``observed``: the rollout knows only what a robot would: Find when the simulated history's
  last observation (``MosState.seen``) holds an unfound target within the Find cone (a detection
  says where its target is); the Moves head for a *goal*, a joint sample of the belief drawn
  independently of the state (one per simulated world, from :attr:`Tables.rollout_goals`), so
  a rollout is a belief-guided search that finds the target only where its views pass it.

With :attr:`Tables.macro_next` (``planner.macro_looks``), a Move to another node takes the node's
next looks in turn while none detects an unfound target, as one action: its cost and steps are
the looks' sum, its observation the last look's.

Both draw from the ``random.Random`` they are given.
"""

from __future__ import annotations

import random

import pomdp_py

from genmos.planning.pomdp import _OBS, FIND, FIND_REWARD, STAY, Find, MosState, Stay, observation
from genmos.planning.tables import Tables


class MosModel(pomdp_py.BlackboxModel):
    """Transition, observation and reward of 3D-MOS in one call: (s', o, r, steps) ~ G(s, a).

    pomdp-py's POUCT unpacks a step count too: 1, or with ``Tables.seconds_per_step`` the
    action's duration in steps (POUCT discounts by ``discount ** steps``).
    """

    def __init__(self, tables: Tables, miss_rate: float = 0.0, rng: random.Random | None = None):
        self.t = tables
        self.miss_rate = miss_rate
        self.rng = rng or random.Random(0)

    def sample(self, state: MosState, action):
        t = self.t
        if state.found == t.all_found:
            return state, _OBS[0], 0.0, 1
        if isinstance(action, Find):
            seen = t.detected(state.view, state.targets, t.find_rows) & ~state.found
            if t.fractional:
                seen &= state.seen  # only what the arrival here really detected
            if seen:
                return (
                    MosState(state.view, state.found | seen, state.targets),
                    _OBS[0],
                    FIND_REWARD,
                    1,
                )
            return state, _OBS[0], -FIND_REWARD, 1
        if isinstance(action, Stay):
            local = t.local_rows[t.node_of[state.view]]
            hits = 0
            for k, tg in enumerate(state.targets):
                if not state.found >> k & 1 and local[tg] and self.rng.random() < t.local_success:
                    hits |= 1 << k
            reward = -t.stay_cost + FIND_REWARD * bin(hits).count("1")
            return (
                MosState(state.view, state.found | hits, state.targets),
                observation(hits),
                reward,
                t.stay_steps,
            )
        view = t.look_view(action.node, state)
        cost = t.view_cost[state.view][view]
        if t.revisit is not None:  # the memory of visits: a return needs a reason
            if t.revisit_by_view:
                cost += t.revisit[view]  # a look taken before, from a Move or a turn
            elif action.node != t.node_of[state.view]:
                cost += t.revisit[action.node]
        bits = self._look(view, state)
        steps = 1 if t.view_steps is None else t.view_steps[state.view][view]
        if t.macro_next is not None and action.node != t.node_of[state.view]:
            # the two-look Move: the node's next looks in turn while nothing is detected (the
            # robot stops turning at a detection, where a Find or a closer look is planned)
            nxt = t.macro_next.get(view)
            while not bits and nxt is not None:
                cost += t.view_cost[view][nxt]
                steps += 1 if t.view_steps is None else t.view_steps[view][nxt]
                view, nxt = nxt, t.macro_next.get(nxt)
                bits = self._look(view, state)
        return (
            MosState(view, state.found, state.targets, bits),
            observation(bits),
            -cost,
            steps,
        )

    def _look(self, view: int, state: MosState) -> int:
        """The unfound targets of ``state`` a look from ``view`` detects (bits), with the
        model's misses."""
        t = self.t
        bits = t.detected(view, state.targets, rng=self.rng if t.fractional else None)
        bits &= ~state.found
        if bits and self.miss_rate > 0:
            for k in range(t.n_targets):
                if bits >> k & 1 and self.rng.random() < self.miss_rate:
                    bits &= ~(1 << k)
        return bits


class MosPolicy(pomdp_py.RolloutPolicy):
    """Actions available in a state, and a heuristic rollout (``kind``: state or observed)."""

    def __init__(self, tables: Tables, rng: random.Random | None = None, kind: str = "state"):
        if kind not in ("state", "observed"):
            raise ValueError(f"planner.rollout: expected 'state' or 'observed', got {kind!r}")
        self.t = tables
        self.rng = rng or random.Random(0)
        self.kind = kind

    def get_all_actions(self, state=None, history=None):
        t = self.t
        actions = t.actions[t.node_of[state.view]]
        if state.view == t.no_find_view:
            return tuple(a for a in actions if not isinstance(a, Find))
        return actions

    def rollout(self, state: MosState, history=None):
        if self.kind == "observed":
            return self._observed_rollout(state)
        t = self.t
        unfound = [tg for k, tg in enumerate(state.targets) if not state.found >> k & 1]
        if state.view == t.no_find_view:
            pass
        elif t.fractional:
            if state.seen & ~state.found:
                return FIND
        else:
            row = t.find_rows[state.view]
            for tg in unfound:
                if row[tg]:
                    return FIND
        return self._stay_or_closer(state.view, unfound)

    def _observed_rollout(self, state: MosState):
        """The ``observed`` rollout: Find from the last observation, else head for the goal."""
        t = self.t
        pending = state.seen & ~state.found
        if pending and state.view != t.no_find_view:
            if t.fractional:
                return FIND
            row = t.find_rows[state.view]
            for k, tg in enumerate(state.targets):
                if pending >> k & 1 and row[tg]:
                    return FIND
        goal = t.rollout_goal(state.targets)
        unfound = [g for k, g in enumerate(goal) if not state.found >> k & 1]
        return self._stay_or_closer(state.view, unfound)

    def _stay_or_closer(self, view: int, unfound: list[int]):
        """Both rollouts' last resort: Stay if a local search at ``view``'s node would cover a
        cell of ``unfound``, else a Move closer to them."""
        t = self.t
        node = t.node_of[view]
        if t.local_rows is not None:
            local = t.local_rows[node]
            for tg in unfound:
                if local[tg]:
                    return STAY
        return self._closer(node, unfound)

    def _closer(self, node: int, unfound: list[int]):
        """A uniform choice among the Moves from ``node`` closer to some of ``unfound``."""
        t = self.t
        key = (node, *unfound)
        closer = t.closer_moves.get(key)
        if closer is None:
            here = t.node_dist[node]
            closer = [
                t.moves[j]
                for j in t.neighbors[node]
                if any(t.node_dist[j][tg] < here[tg] for tg in unfound)
            ]
            if not closer:
                closer = [t.moves[j] for j in t.neighbors[node]] or [FIND]
            t.closer_moves[key] = closer
        return closer[int(self.rng.random() * len(closer))]
