"""The 3D multi-object-search POMDP (3D-MOS) on pomdp-py, shaped for fast planning.

- State: the robot's view (an index into a :class:`~genmos.local3d.views.ViewSet`), the set of
  found targets (a bit mask) and each target's voxel (a flat index at the planning level).
  Targets are static; the robot state is observable.
- Actions: ``Move(j)`` to a neighbouring view-graph node or to the robot's own node (a turn in
  place), followed by the implicit Look that faces the nearest unfound target of the state;
  ``Find``. Without the turn in place, looking another way at the same node would take a trip
  to a neighbour and back, and the robot was seen shuttling between two nodes to do just that.
- Observation: a bit mask of the targets detected from the new view; a target is detected when
  its voxel is in the view's occlusion-aware visible volume (with an optional miss rate).
- Reward: Find +1000 if it finds a new target (one in view, within ``find_angle_deg`` of the
  view axis), -1000 otherwise; Move costs
  1 (the look) plus its travel and turn time in seconds.

One :class:`MosModel` (a pomdp-py BlackboxModel) does transition, observation and reward in a
single call, and :class:`MosPolicy` gives the actions and the paper's heuristic rollout: a
uniform choice among the Moves that bring the camera closer to some unfound target, or Find
when a target is in view. Per-simulation Python cost is what limits POUCT, so both work on
precomputed tables (plain lists and bytes) rather than on geometry.
"""

from __future__ import annotations

import random

import numpy as np
import pomdp_py

from genmos.local3d.config import MotionModel
from genmos.local3d.view_graph import ViewGraph
from genmos.local3d.views import ViewSet

FIND_REWARD = 1000.0
LOOK_COST = 1.0


class Move(pomdp_py.Action):
    """Move the camera to view-graph node ``node`` (then look at an unfound target)."""

    def __init__(self, node: int):
        self.node = node
        self.name = f"move-{node}"
        self._hash = hash(("move", node))

    def __hash__(self):
        return self._hash

    def __eq__(self, other):
        return isinstance(other, Move) and other.node == self.node

    def __repr__(self):
        return f"Move({self.node})"


class Find(pomdp_py.Action):
    """Declare found every target in the current view."""

    name = "find"

    def __hash__(self):
        return 7919

    def __eq__(self, other):
        return isinstance(other, Find)

    def __repr__(self):
        return "Find()"


FIND = Find()


class Stay(pomdp_py.Action):
    """Stay here and search locally (the 2D global model's hand-over to a 3D local search)."""

    name = "stay"

    def __hash__(self):
        return 7927

    def __eq__(self, other):
        return isinstance(other, Stay)

    def __repr__(self):
        return "Stay()"


STAY = Stay()


class MosState(pomdp_py.State):
    """(view, found bit mask, target voxels, seen bit mask). Hashable, compared by value.

    ``seen`` holds the targets detected on arriving at this view: with fractional rows
    (detection is a draw) Find counts those, not every target the view could have shown.
    """

    __slots__ = ("view", "found", "targets", "seen")

    def __init__(self, view: int, found: int, targets: tuple[int, ...], seen: int = 0):
        self.view, self.found, self.targets, self.seen = view, found, targets, seen

    def __hash__(self):
        return hash((self.view, self.found, self.targets, self.seen))

    def __eq__(self, other):
        return (
            isinstance(other, MosState)
            and self.view == other.view
            and self.found == other.found
            and self.targets == other.targets
            and self.seen == other.seen
        )

    def __repr__(self):
        return (
            f"MosState(view={self.view}, found={self.found:b}, targets={self.targets}, "
            f"seen={self.seen:b})"
        )


class MosObservation(pomdp_py.Observation):
    """Bit mask of the targets detected in one view."""

    __slots__ = ("bits",)

    def __init__(self, bits: int):
        self.bits = bits

    def __hash__(self):
        return self.bits

    def __eq__(self, other):
        return isinstance(other, MosObservation) and other.bits == self.bits

    def __repr__(self):
        return f"MosObservation({self.bits:b})"


_OBS = [MosObservation(b) for b in range(64)]


def observation(bits: int) -> MosObservation:
    return _OBS[bits] if bits < 64 else MosObservation(bits)


def _view_cost(graph: ViewGraph, views: ViewSet, motion: MotionModel, rows) -> np.ndarray:
    """Cost of going from views ``rows`` to every view: look + travel time + turn time, the
    turn being the angle between the two view axes."""
    # The axis angle underrates a heading change with the camera tilted (the simulated robots
    # charge the rotation angle: 180 deg, not 120, to turn about at 30 deg down). Charging the
    # rotation angle was measured (40 trials each) and did not help: occupancy-32 31.5 s
    # against 33.7 s, bench hier 80% against 87.5%.
    cos = np.clip(views.directions[rows] @ views.directions.T, -1.0, 1.0)
    travel = graph.path_length[views.node_of[rows]][..., views.node_of] / motion.speed
    return LOOK_COST + travel + np.arccos(cos) / motion.turn_speed


class Tables:
    """The precomputed look-up tables both models read (one per view graph).

    Works for the 3D views (:class:`ViewSet` over a :class:`ViewGraph`) and for the 2D global
    views alike (:mod:`genmos.global2d.views2d`), which have the same attributes. With
    ``local_rows`` (per node, the cells a local search there would cover) the model gains Stay.
    """

    def __init__(
        self,
        graph: ViewGraph,
        views: ViewSet,
        motion: MotionModel,
        n_targets: int,
        voxel_centers: np.ndarray,
        local_rows: list[bytes] | None = None,
        stay_cost: float = 25.0,
        local_success: float = 1.0,
        turn_in_place: bool = True,
        fractional_rows: bool = False,
        seconds_per_step: float | None = None,
    ):
        self.n_targets = n_targets
        self.all_found = (1 << n_targets) - 1
        self.rows = views.rows
        # rows hold detection probabilities x 255 (the 2D views: the seen share of a column)
        self.fractional = fractional_rows
        # what Find counts from each view (in view and near its axis)
        find_rows = getattr(views, "find_rows", None)
        self.find_rows = list(views.rows if find_rows is None else find_rows)
        self.node_of = views.node_of.tolist()
        self.best_view = [row.tolist() for row in views.best_view]
        self.neighbors = graph.neighbors
        self.moves = [Move(j) for j in range(len(graph))]
        self.view_cost = _view_cost(graph, views, motion, slice(None)).tolist()
        # Distance from every node to every planning voxel (for "closer to a target").
        d = np.linalg.norm(graph.positions[:, None, :] - voxel_centers[None, :, :], axis=2)
        self.node_dist = [row.tolist() for row in d]
        self.belief_looks: list[int] | None = None  # see look_view
        # a view from which Find is not offered: the robot's, after a Find there found nothing
        # (the planning cone judges voxel centres, the real one the object: at the cone's edge
        # they can disagree, and the planner would Find forever)
        self.no_find_view = -1
        self.blocked: set[int] = set()
        # the rollout's Moves toward the unfound targets, by (node, *targets): the rollout
        # asked for the same few thousand sampled states over and over
        self.closer_moves: dict[tuple, list] = {}
        self.local_rows = local_rows
        self.stay_cost, self.local_success = stay_cost, local_success
        # With seconds_per_step, an action counts as (its duration / seconds_per_step) steps for
        # the discount and the depth (a semi-Markov model): a Stay that runs a whole local search
        # is then discounted like the many steps it takes, not like one glance.
        self.seconds_per_step = seconds_per_step
        self.stay_steps = self.steps_for(stay_cost)
        # steps_for of every view_cost, looked up rather than computed in each simulation
        self.view_steps = self._steps_rows(self.view_cost) if seconds_per_step else None
        extra = (FIND, STAY) if local_rows is not None else (FIND,)
        here = [(self.moves[i],) if turn_in_place else () for i in range(len(graph))]
        self.actions = [
            tuple(self.moves[j] for j in graph.neighbors[i]) + here[i] + extra
            for i in range(len(graph))
        ]

    def _steps_rows(self, costs: list) -> list:
        """``steps_for`` of every cost, at once (np.rint rounds half to even, as round does)."""
        steps = np.maximum(1, np.rint(np.asarray(costs) / self.seconds_per_step))
        return steps.astype(int).tolist()

    def steps_for(self, seconds: float) -> int:
        """How many steps an action of ``seconds`` counts for (1 without seconds_per_step)."""
        if not self.seconds_per_step:
            return 1
        return max(1, round(seconds / self.seconds_per_step))

    def block(self, nodes: set[int]) -> None:
        """Take Moves to ``nodes`` out of every node's actions (the robot could not reach them)."""
        self.blocked = set(nodes)
        self.actions = [
            tuple(a for a in acts if not (isinstance(a, Move) and a.node in self.blocked))
            for acts in self.actions
        ]
        self.neighbors = [tuple(j for j in ns if j not in self.blocked) for ns in self.neighbors]
        self.closer_moves.clear()

    def refresh_view(self, v: int, graph: ViewGraph, views: ViewSet, motion: MotionModel) -> None:
        """Update what depends on view ``v`` (the current camera view) after it changed."""
        self.rows[v] = views.rows[v]
        find_rows = getattr(views, "find_rows", None)
        self.find_rows[v] = (views.rows if find_rows is None else find_rows)[v]
        self.node_of[v] = int(views.node_of[v])
        self.view_cost[v] = _view_cost(graph, views, motion, v).tolist()
        if self.view_steps is not None:
            self.view_steps[v] = self._steps_rows(self.view_cost[v])

    def detected(
        self,
        view: int,
        targets: tuple[int, ...],
        rows: list[bytes] | None = None,
        rng: random.Random | None = None,
    ) -> int:
        """Bit mask of ``targets`` in ``view``; with ``rng``, a row value r < 255 detects with
        probability r / 255 (fractional rows)."""
        row = (rows or self.rows)[view]
        bits = 0
        for k, t in enumerate(targets):
            r = row[t]
            if r and (rng is None or r >= 255 or rng.random() * 255.0 < r):
                bits |= 1 << k
        return bits

    def look_view(self, node: int, state: MosState) -> int:
        """The view at ``node`` facing the nearest unfound target of ``state`` (the paper's
        implicit Look), or, when ``belief_looks`` is set, the view the robot will really take."""
        if self.belief_looks is not None:
            return self.belief_looks[node]
        dist = self.node_dist[node]
        best_t, best_d = -1, float("inf")
        for k, t in enumerate(state.targets):
            if not state.found >> k & 1 and dist[t] < best_d:
                best_t, best_d = t, dist[t]
        if best_t < 0:
            return self.best_view[node][state.targets[0]]
        return self.best_view[node][best_t]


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
        bits = t.detected(view, state.targets, rng=self.rng if t.fractional else None)
        bits &= ~state.found
        if bits and self.miss_rate > 0:
            for k in range(t.n_targets):
                if bits >> k & 1 and self.rng.random() < self.miss_rate:
                    bits &= ~(1 << k)
        return (
            MosState(view, state.found, state.targets, bits if t.fractional else 0),
            observation(bits),
            -t.view_cost[state.view][view],
            1 if t.view_steps is None else t.view_steps[state.view][view],
        )


class MosPolicy(pomdp_py.RolloutPolicy):
    """Actions available in a state, and the heuristic rollout of the paper."""

    def __init__(self, tables: Tables, rng: random.Random | None = None):
        self.t = tables
        self.rng = rng or random.Random(0)

    def get_all_actions(self, state=None, history=None):
        t = self.t
        actions = t.actions[t.node_of[state.view]]
        if state.view == t.no_find_view:
            return tuple(a for a in actions if not isinstance(a, Find))
        return actions

    def rollout(self, state: MosState, history=None):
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
        node = t.node_of[state.view]
        if t.local_rows is not None:
            local = t.local_rows[node]
            for tg in unfound:
                if local[tg]:
                    return STAY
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


class JointBelief(pomdp_py.GenerativeDistribution):
    """The agent's belief for POUCT: robot state known, targets drawn from their octree beliefs.

    Samples are drawn in one batch per planning call (exact, independent) and handed out in turn.
    """

    def __init__(self, view: int, found: int, target_samples: np.ndarray, seen: int = 0):
        self.view, self.found, self.seen = view, found, seen
        self._targets = [tuple(row) for row in np.asarray(target_samples).tolist()]
        self._i = 0

    def random(self):
        targets = self._targets[self._i % len(self._targets)]
        self._i += 1
        return MosState(self.view, self.found, targets, self.seen)

    def mpe(self):
        return self.random()
