"""Planners for 3D local search: POUCT (pomdp-py) and the paper's Random and Greedy baselines.

Each planner has one method, ``plan(context) -> Move | Find``, over a :class:`PlanningContext`
(the current tables, beliefs and what the last real frame detected), so the agent can swap them
by name. All randomness comes from the generators they are given: never from Python's global
``random`` (the server plans for several robots on parallel threads). pomdp-py's POUCT draws
from the ``random`` module it imported; that name is bound to :class:`ThreadRandom`, which hands
each planning thread the generator its plan set.

- POUCT with a heuristic rollout of :mod:`genmos.planning.model` (``rollout``: state or observed).
- Random: Find upon detection, else Move to a uniformly chosen view-graph node, looking toward
  a target sampled from the belief.
- Greedy: Find upon detection, else Move to the node closest to the highest-belief location of
  the unfound target whose belief peak is highest.
"""

from __future__ import annotations

import functools
import random
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import pomdp_py
from pomdp_py.algorithms import po_uct
from pomdp_py.algorithms.po_uct import RootVNode

from genmos.bounded_pouct import bounded_plan
from genmos.planning.model import MosModel, MosPolicy
from genmos.planning.pomdp import FIND, Find, JointBelief, Move, observation
from genmos.planning.protocols import CellBelief, Graph, PlannerSettings, Views
from genmos.planning.tables import Tables


class ThreadRandom:
    """Stands in for the ``random`` module inside pomdp-py's POUCT: a thread planning under
    :func:`thread_generator` draws from its own generator; any other caller gets the module."""

    _local = threading.local()

    def __getattr__(self, name: str):
        return getattr(getattr(self._local, "rng", None) or random, name)


@contextmanager
def thread_generator(rng: random.Random) -> Iterator[None]:
    """While planning in this thread, pomdp-py draws from ``rng``."""
    local = ThreadRandom._local
    saved = getattr(local, "rng", None)
    local.rng = rng
    try:
        yield
    finally:
        local.rng = saved


po_uct.random = ThreadRandom()


@dataclass
class PlanningContext:
    """What a planner sees: tables and graph, per-target beliefs, found mask, last detections."""

    tables: Tables
    graph: Graph
    views: Views
    beliefs: list[CellBelief]  # in target order
    found: int  # bit mask over targets
    detected: int  # bit mask of unfound targets detected in the last real frame
    current_view: int
    rng: np.random.Generator
    stats: dict = field(default_factory=dict)
    look_views: list[int] | None = None  # per node, the view the robot would take there
    # the Move the robot took since the last plan (arrived where it was sent), else None: a
    # planner that keeps its tree continues from that Move's branch
    last_move: Move | None = None
    # per look at a node, the node's next look (``planner.look_around``), else None
    next_looks: dict[int, int] | None = None
    # per node, whether the robot has been there (a frame taken from it), or with the
    # planner's ``revisit_by`` view, per view whether it was taken; else None: with the
    # planner's ``revisit_cost``, a return there costs that much more (Tables.set_revisits)
    visited: np.ndarray | None = None
    # per look at a node, the look a Move there takes next when nothing was detected
    # (``planner.macro_looks``, the two-look Move), else None: one look a Move
    macro_looks: dict[int, int] | None = None


class POUCTPlanner:
    """POUCT from pomdp-py with a heuristic rollout (``rollout`` in the settings).

    With ``reuse_tree`` set in the settings, the tree of one plan is kept, and the next plan
    starts from its branch of the Move the robot took and the observation it really got
    (pomdp-py's ``update``), when the tables are still the same ones; the branch's simulations
    count toward ``num_sims``, but a plan adds at least :attr:`MIN_NEW_SHARE` of them afresh, so
    the updated belief always has its say. Anything else (a Find, a refused move, an
    observation no simulation met, new tables) plans from a fresh tree.
    """

    MIN_NEW_SHARE = 0.25

    def __init__(self, config: PlannerSettings, num_samples: int = 2048):
        self.config = config
        self.num_samples = num_samples
        self._kept: tuple | None = None  # (tables, action, tree) of the last plan

    def _reused_tree(self, ctx: PlanningContext):
        """The kept tree's branch for ``ctx.last_move`` and the real observation, as a root."""
        kept, self._kept = self._kept, None
        if kept is None or ctx.last_move is None:
            return None
        tables, action, tree = kept
        if tables is not ctx.tables or action != ctx.last_move or tree is None:
            return None
        qnode = tree.children.get(action)
        vnode = None if qnode is None else qnode.children.get(observation(ctx.detected))
        if vnode is None or vnode.num_visits <= 1 or not vnode.children:
            return None
        return RootVNode.from_vnode(vnode, ())

    def plan(self, ctx: PlanningContext) -> Move | Find:
        targets = np.stack(
            [ctx.views.flat_index(b.sample(ctx.rng, self.num_samples)) for b in ctx.beliefs], axis=1
        )
        kind = getattr(self.config, "rollout", "state")
        if kind == "observed":
            # goals drawn apart from the states' targets: the rollout must not know them
            goals = np.stack(
                [ctx.views.flat_index(b.sample(ctx.rng, self.num_samples)) for b in ctx.beliefs],
                axis=1,
            )
            ctx.tables.set_rollout_goals([tuple(row) for row in goals.tolist()])
        seed = int(ctx.rng.integers(2**31))
        py_rng = random.Random(seed)
        ctx.tables.closer_moves.clear()  # the rollout's memo serves one plan's samples
        policy = MosPolicy(ctx.tables, py_rng, kind=kind)
        agent = pomdp_py.Agent(
            JointBelief(ctx.current_view, ctx.found, targets, seen=ctx.detected),
            policy,
            blackbox_model=MosModel(ctx.tables, rng=py_rng),
        )
        cfg = self.config
        reuse = bool(getattr(cfg, "reuse_tree", False))
        tree = self._reused_tree(ctx) if reuse else None
        num_sims, reused = cfg.num_sims, 0 if tree is None else int(tree.num_visits)
        if tree is not None:
            agent.add_attr("tree", tree)
            num_sims = max(cfg.num_sims - reused, int(self.MIN_NEW_SHARE * cfg.num_sims), 1)
        make_pouct = functools.partial(
            pomdp_py.POUCT,
            max_depth=cfg.max_depth,
            planning_time=-1.0,
            discount_factor=cfg.discount,
            exploration_const=cfg.exploration_const,
            rollout_policy=policy,
            show_progress=False,
        )
        ctx.tables.next_look = ctx.next_looks
        ctx.tables.macro_next = ctx.macro_looks
        if ctx.visited is not None:
            ctx.tables.set_revisits(
                ctx.visited,
                float(getattr(cfg, "revisit_cost", 0.0)),
                getattr(cfg, "revisit_by", "node"),
            )
        if cfg.implicit_look == "belief":
            ctx.tables.belief_looks = ctx.look_views
        elif cfg.implicit_look != "target":
            raise ValueError(
                f"planner.implicit_look: expected 'target' or 'belief', got {cfg.implicit_look!r}"
            )
        # pomdp-py's own draws: from a generator of this plan (the same stream a global
        # random.seed(seed) gave), in this thread only
        try:
            # one simulation at a time: planning_time is a hard cap, a deadline or cancel stops it
            with thread_generator(random.Random(seed)):
                action, sims, seconds = bounded_plan(make_pouct, agent, num_sims, cfg.planning_time)
        finally:
            ctx.tables.belief_looks = None
            ctx.tables.next_look = None
            ctx.tables.macro_next = None
            ctx.tables.revisit = None
            ctx.tables.revisit_by_view = False
        if reuse:
            self._kept = (ctx.tables, action, getattr(agent, "tree", None))
        ctx.stats["num_sims"] = sims
        ctx.stats["planning_time"] = seconds
        ctx.stats["reused_visits"] = reused
        return action


class RandomPlanner:
    """Find upon detection; otherwise Move to a uniformly chosen node.

    The Look after the Move is the paper's implicit one: facing an unfound target of a state,
    here sampled from the belief (Random has no tree to sample it in). It does not borrow the
    most-belief look the other planners take, which would make it a greedy choice of look at
    a random node.
    """

    # (occupancy-32, 20 trials: 100% / 43 s with the most-belief look, 85% / 66 s with this)

    def __init__(self, config: PlannerSettings | None = None):
        self.config = config

    def plan(self, ctx: PlanningContext) -> Move | Find:
        if ctx.detected:
            return FIND
        nodes = [j for j in range(len(ctx.graph)) if j not in ctx.tables.blocked]
        if not nodes:
            return FIND
        node = nodes[int(ctx.rng.integers(len(nodes)))]
        unfound = [b for k, b in enumerate(ctx.beliefs) if not ctx.found >> k & 1]
        target = unfound[int(ctx.rng.integers(len(unfound)))].sample(ctx.rng, 1)
        voxel = int(ctx.views.flat_index(target)[0])  # a voxel, or a cell of the 2D views
        ctx.stats["look_view"] = int(ctx.views.best_view[node, voxel])
        return ctx.tables.moves[node]


class GreedyPlanner:
    """Find upon detection; otherwise Move to the node closest to the best belief peak.

    The peak is taken among the locations some view of the graph can see, "closest" among the
    nodes with a view that sees it (occlusion included), and the camera looks at the peak: a
    peak no view can see would never drop, and the baseline would stay stuck on it. Locations
    of equal belief (a prior is flat over many voxels) are tied: the one nearest the robot's
    node wins, not the first in memory order, which sent the robot across the room and back.
    """

    #: beliefs within this relative margin of the peak count as tied
    TIE_RTOL = 1e-9

    def __init__(self, config: PlannerSettings | None = None):
        self.config = config

    def plan(self, ctx: PlanningContext) -> Move | Find:
        if ctx.detected:
            return FIND
        level = ctx.views.level
        unfound = [b for k, b in enumerate(ctx.beliefs) if not ctx.found >> k & 1]
        observable = np.max([b.dense(level).ravel() for b in unfound], axis=0)
        if ctx.views.seen_by_nodes.any():
            observable = np.where(ctx.views.seen_by_nodes, observable, 0.0)
        tied = np.flatnonzero(observable >= observable.max() * (1.0 - self.TIE_RTOL))
        here = np.asarray(ctx.tables.node_dist[ctx.tables.node_of[ctx.current_view]])
        best = int(tied[np.argmin(here[tied])])
        n_nodes = len(ctx.graph)
        d = len(ctx.views.visible[:-1]) // n_nodes
        sees = ctx.views.visible[: n_nodes * d, best].reshape(n_nodes, d).any(axis=1)
        dist = np.array(
            [
                np.inf if n in ctx.tables.blocked else ctx.tables.node_dist[n][best]
                for n in range(n_nodes)
            ]
        )
        node = int(np.argmin(np.where(sees, dist, np.inf))) if sees.any() else int(np.argmin(dist))
        ctx.stats["look_view"] = int(ctx.views.best_view[node, best])
        return ctx.tables.moves[node]


PLANNERS = {"pouct": POUCTPlanner, "random": RandomPlanner, "greedy": GreedyPlanner}


def make_planner(config: PlannerSettings):
    if config.kind == "frontier":
        raise ValueError(
            "planner.kind: frontier is a global planner (search.hierarchical.planner, built as "
            "genmos.global2d.frontier.FrontierSearch); here choose one of "
            f"{sorted(PLANNERS)}"
        )
    try:
        cls = PLANNERS[config.kind]
    except KeyError:
        raise ValueError(
            f"planner.kind: unknown planner {config.kind!r}; choose one of {sorted(PLANNERS)}"
        ) from None
    return cls(config)
