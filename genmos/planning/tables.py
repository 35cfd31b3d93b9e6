"""Tables: the precomputed look-up tables the search model reads, built from a level's views.

One set per view graph: per view its table rows (what it sees, what Find counts), its node, the
best view at each node for each cell, the cost of going from view to view, and the actions at
each node (Move to a neighbour or in place, Find, and Stay when the level has local searches).
Any level that provides :class:`~genmos.planning.protocols.Views` over a
:class:`~genmos.planning.protocols.Graph` can be planned on.
"""

from __future__ import annotations

import random
from array import array

import numpy as np

from genmos.planning.pomdp import FIND, LOOK_COST, STAY, MosState, Move
from genmos.planning.protocols import Graph, Motion, Views


def _view_cost(graph: Graph, views: Views, motion: Motion, rows) -> np.ndarray:
    """Cost of going from views ``rows`` to every view: look + travel time + turn time, the
    turn being the angle between the two view axes."""
    # The axis angle underrates a heading change with the camera tilted (the simulated robots
    # charge the rotation angle: 180 deg, not 120, to turn about at 30 deg down). Charging the
    # rotation angle was measured (40 trials each) and did not help: occupancy-32 31.5 s
    # against 33.7 s, bench hier 80% against 87.5%.
    cos = np.clip(views.directions[rows] @ views.directions.T, -1.0, 1.0)
    travel = graph.path_length[views.node_of[rows]][..., views.node_of] / motion.speed
    return LOOK_COST + travel + np.arccos(cos) / motion.turn_speed


class _ViewAxes:
    """The views' axes and nodes as they are now (copies: the current view's change in place),
    what :func:`_view_cost` reads of a view set."""

    __slots__ = ("directions", "node_of")

    def __init__(self, views: Views):
        self.directions = np.array(views.directions, dtype=float, order="C")
        self.node_of = np.array(views.node_of)


def _rows(a: np.ndarray, code: str) -> list[array]:
    """The rows of a 2D array as compact ``array.array`` rows: indexed like lists of Python
    numbers (the search model's scalar look-ups), 8 (``d``), 4 (``i``) or 2 (``h``) bytes an entry, not a
    boxed object each (lists of lists of floats were most of a server session's memory)."""
    return [array(code, row.tobytes()) for row in np.ascontiguousarray(a)]


class Tables:
    """The precomputed look-up tables both models read (one per view graph).

    Works for any level's :class:`~genmos.planning.protocols.Views` (the 3D views of a local
    octree, the 2D global views of a floor plan). With
    ``local_rows`` (per node, the cells a local search there would cover) the model gains Stay.
    """

    def __init__(
        self,
        graph: Graph,
        views: Views,
        motion: Motion,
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
        self._views = views  # find_rows, what Find counts from each view, is read on first use
        self.node_of = views.node_of.tolist()
        best = np.asarray(views.best_view)
        short = best.size == 0 or int(best.max()) < 2**15  # a view index fits 2 bytes
        self.best_view = _rows(best.astype(np.int16 if short else np.int32), "h" if short else "i")
        self.neighbors = graph.neighbors
        self.moves = [Move(j) for j in range(len(graph))]
        # view_cost and view_steps (V x V) are built on first use (see __getattr__): the greedy
        # and random planners never read them. What they are built from is kept as it is now
        # (the views' axes and nodes, small), so they hold what building them now would.
        self._cost_source = (graph, _ViewAxes(views), motion)
        self._refreshed_costs: dict[int, np.ndarray] = {}
        # Distance from every node to every planning voxel (for "closer to a target").
        d = np.linalg.norm(graph.positions[:, None, :] - voxel_centers[None, :, :], axis=2)
        self.node_dist = _rows(d, "d")
        self.belief_looks: list[int] | None = None  # see look_view
        # per look at a node, the node's next look: a turn in place after it (see look_view)
        self.next_look: dict[int, int] | None = None
        # the two-look Move (one plan's, planner.macro_looks): per node look, the look a Move
        # there takes next when the ones before it detected nothing; None: one look a Move
        self.macro_next: dict[int, int] | None = None
        # the memory of visits (one plan's, see set_revisits): per node, the seconds a Move
        # there from another node costs more (the robot was there before), or with
        # revisit_by_view per view, the seconds any action landing on it costs more; else None
        self.revisit: list[float] | None = None
        self.revisit_by_view = False
        # a view from which Find is not offered: the robot's, after a Find there found nothing
        # (the planning cone judges voxel centres, the real one the object: at the cone's edge
        # they can disagree, and the planner would Find forever)
        self.no_find_view = -1
        self.blocked: set[int] = set()
        # the rollout's Moves toward the unfound targets, by (node, *targets): the rollout
        # asked for the same few thousand sampled states over and over
        self.closer_moves: dict[tuple, list] = {}
        # the observed rollout's goals: joint belief samples, handed to simulated worlds in turn
        self.rollout_goals: list[tuple[int, ...]] = []
        self._goal_of: dict[tuple[int, ...], tuple[int, ...]] = {}
        self.local_rows = local_rows
        self.stay_cost, self.local_success = stay_cost, local_success
        # With seconds_per_step, an action counts as (its duration / seconds_per_step) steps for
        # the discount and the depth (a semi-Markov model): a Stay that runs a whole local search
        # is then discounted like the many steps it takes, not like one glance.
        self.seconds_per_step = seconds_per_step
        self.stay_steps = self.steps_for(stay_cost)
        if not seconds_per_step:
            self.view_steps = None  # else steps_for of every view_cost, built with view_cost
        extra = (FIND, STAY) if local_rows is not None else (FIND,)
        here = [(self.moves[i],) if turn_in_place else () for i in range(len(graph))]
        self.actions = [
            tuple(self.moves[j] for j in graph.neighbors[i]) + here[i] + extra
            for i in range(len(graph))
        ]

    def __getattr__(self, name: str):
        """Tables made the first time they are read: ``find_rows`` (per view, what Find counts:
        in view and near its axis), ``view_cost`` (per view, the cost of going to every view:
        compact rows) and ``view_steps`` (their ``steps_for``, looked up rather than computed in
        each simulation). The greedy and random planners read none of them."""
        if name == "find_rows" and "_views" in self.__dict__:
            views = self.__dict__["_views"]
            # what Find counts from each view (in view and near its axis); read from the views
            # the first time (the byte rows of a view set that packs them are made then)
            self.find_rows = list(views.rows if views.find_rows is None else views.find_rows)
            return self.find_rows
        if name not in ("view_cost", "view_steps") or "_cost_source" not in self.__dict__:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        graph, axes, motion = self.__dict__.pop("_cost_source")
        cost = _view_cost(graph, axes, motion, slice(None))
        for v, row in self._refreshed_costs.items():
            cost[v] = row
        self._refreshed_costs = {}
        self.view_cost = _rows(cost, "d")
        if self.seconds_per_step:
            self.view_steps = self._steps_rows(cost)
        return getattr(self, name)

    def set_revisits(self, visited, cost: float, by: str = "node") -> None:
        """The memory of visits for the next plan (``planner.revisit_cost`` and ``revisit_by``).

        ``by`` ``node``: ``visited`` is one flag per node; a Move to a flagged node, from
        another node, costs ``cost`` seconds more than its travel (a turn in place at the node
        does not: it is no return). ``by`` ``view``: ``visited`` is one flag per view (the
        views already taken); any action landing on a flagged view, a Move or a turn in place,
        costs ``cost`` more, and a Move to a visited node's other views nothing more.
        :class:`~genmos.planning.model.MosModel` adds it, so the tree and the rollout both pay
        it. ``cost`` 0 or nothing flagged: no memory (:attr:`revisit` None, today's costs)."""
        if not (cost >= 0.0 and np.isfinite(cost)):
            raise ValueError(f"planner.revisit_cost: expected seconds >= 0, got {cost}")
        if by not in ("node", "view"):
            raise ValueError(f"planner.revisit_by: expected 'node' or 'view', got {by!r}")
        visited = np.asarray(visited, dtype=bool)
        size = len(self.moves) if by == "node" else len(self.node_of)
        if visited.shape != (size,):
            raise ValueError(f"revisits: expected one flag per {by} ({size}), got {visited.shape}")
        self.revisit_by_view = by == "view"
        if cost == 0.0 or not visited.any():
            self.revisit = None
        else:
            self.revisit = np.where(visited, float(cost), 0.0).tolist()

    def set_rollout_goals(self, samples: list[tuple[int, ...]]) -> None:
        """The belief samples the ``observed`` rollout heads for (one plan's), forgetting the
        goals handed out before."""
        self.rollout_goals = list(samples)
        self._goal_of = {}

    def rollout_goal(self, targets: tuple[int, ...]) -> tuple[int, ...]:
        """The goal of the simulated world whose targets are ``targets``: the next unused
        sample the first time it is asked, the same one after (a rollout keeps its goal).
        Without goals, the targets themselves."""
        goal = self._goal_of.get(targets)
        if goal is None:
            if not self.rollout_goals:
                return targets
            goal = self.rollout_goals[len(self._goal_of) % len(self.rollout_goals)]
            self._goal_of[targets] = goal
        return goal

    def _steps_rows(self, costs: np.ndarray) -> list:
        """``steps_for`` of every cost, at once (np.rint rounds half to even, as round does):
        rows of 4-byte ints (a 1D ``costs``: one such row)."""
        steps = np.maximum(1, np.rint(np.asarray(costs, dtype=float) / self.seconds_per_step))
        if not (np.isfinite(steps).all() and steps.max(initial=1) < 2**31):
            return steps.astype(int).tolist()  # an unreachable view: Python ints, as before
        steps = np.atleast_2d(steps.astype(np.int32))
        rows = _rows(steps, "i")
        return rows if np.ndim(costs) == 2 else rows[0]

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

    def refresh_view(self, v: int, graph: Graph, views: Views, motion: Motion) -> None:
        """Update what depends on view ``v`` (the current camera view) after it changed."""
        self.rows[v] = views.rows[v]
        if "find_rows" in self.__dict__:  # else read from the views when first used
            self.find_rows[v] = (views.rows if views.find_rows is None else views.find_rows)[v]
        self.node_of[v] = int(views.node_of[v])
        cost = _view_cost(graph, views, motion, v)
        if "_cost_source" in self.__dict__:  # not built yet: this row replaces the build's
            self._refreshed_costs[v] = cost
            return
        self.view_cost[v] = array("d", np.ascontiguousarray(cost).tobytes())
        if self.view_steps is not None:
            self.view_steps[v] = self._steps_rows(cost)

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
        implicit Look), or, when ``belief_looks`` is set, the view the robot will really take;
        with ``next_look``, a turn in place from one of a node's chained looks takes the next."""
        if self.next_look is not None and node == self.node_of[state.view]:
            nxt = self.next_look.get(state.view)
            if nxt is not None:
                return nxt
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
