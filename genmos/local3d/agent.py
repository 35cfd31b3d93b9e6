"""LocalSearchAgent: 3D multi-object search in one local region, behind the SearchAgent facade.

It owns the pieces and their order, nothing else: the occupancy octree (from point clouds), one
:class:`~genmos.local3d.octree_belief.OctreeBelief` per target (from its prior), the view graph
and its views (resampled when the belief mass they cover drops), and a planner. The loop is::

    action = agent.plan()              # MoveAction(viewpoint) or FindAction
    ...the robot executes it...
    agent.update(Observation(camera_pose, detections, action_id=action.action_id))

After a FindAction, every unfound target detected in the following observation within
``find_angle_deg`` of the view axis is declared found at its detection's centre. When the last
frame already holds such a detection, ``plan`` returns Find without asking the planner (its
``last_stats`` is then ``{"sure_find": True}``). With a detector model derived from precision
and recall (:class:`~genmos.local3d.observation.DetectorModel`), a detection counts for Find
(and for the planner) only once the belief confirms it (``find_confidence``), and a frame from
the very pose of the last one is not folded in again. Time is accounted as the paper does:
planning and belief-update wall time plus the robot time reported in ``Observation.elapsed_s``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from genmos.agent import (
    BeliefSummary,
    FindAction,
    FoundObject,
    MoveAction,
    Observation,
    SearchAgent,
    check_action_id,
    check_can_plan,
)
from genmos.geometry import Pose
from genmos.local3d.config import LocalSearchConfig
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.look_around import look_chains
from genmos.local3d.observation import (
    UNCHANGED,
    Detection,
    UpdateReport,
    same_pose,
    update_beliefs,
)
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.octree_belief import OctreeBelief
from genmos.local3d.peak_cover import peak_node
from genmos.local3d.prior import prior_belief, region_mask
from genmos.local3d.view_graph import ViewGraph, connect, free_space, sample_view_graph
from genmos.local3d.views import (
    ViewSet,
    belief_look_directions,
    best_view_per_node,
    build_views,
    find_cone,
    near_current,
    planning_level,
)
from genmos.planning.planners import PlanningContext, make_planner
from genmos.planning.pomdp import FIND, Find, Move
from genmos.planning.tables import Tables
from genmos.types import BeliefGrid

REFUSED_M = 0.15  # a move that ends farther than this from its viewpoint was refused


def grid_for(
    config: LocalSearchConfig, point_cloud: np.ndarray | None, camera_pose: Pose | None
) -> VoxelGrid:
    """Place the octree: ``origin`` if given, else centred (x, y) on the region box, the cloud,
    or the camera, with its bottom at the region's floor (or the cloud's lowest point, or 0)."""
    extent = config.octree_size * config.resolution
    if config.origin is not None:
        return VoxelGrid(config.origin, config.resolution, config.octree_size)
    if config.region_box is not None:
        lo, hi = np.asarray(config.region_box[0], float), np.asarray(config.region_box[1], float)
        center, floor = (lo + hi) / 2, lo[2]
    elif point_cloud is not None and len(point_cloud):
        lo, hi = point_cloud.min(axis=0), point_cloud.max(axis=0)
        center, floor = (lo + hi) / 2, lo[2]
    elif camera_pose is not None:
        center, floor = camera_pose.position, 0.0
    else:
        center, floor = np.zeros(3), 0.0
    return VoxelGrid(
        (center[0] - extent / 2, center[1] - extent / 2, floor),
        config.resolution,
        config.octree_size,
    )


class LocalSearchAgent(SearchAgent):
    """3D multi-object search agent (see the module docstring for the loop).

    Args:
        config: the search configuration (targets, octree, camera, planner...).
        point_cloud: (N, 3) world points of the region (obstacles); more can come later.
        camera_pose: the camera's pose now (world, optical frame).
        beliefs: optional initial beliefs by target id (e.g. from a 2D belief), replacing priors.
        registry: where the targets' priors are looked up by name (a
            :class:`~genmos.plugins.manager.PluginRegistry`; default: the installed plugins).
        grid: where the octree sits (e.g. on the map grid of a larger area, by whole voxels);
            None: placed from the config (:func:`grid_for`).
    """

    def __init__(
        self,
        config: LocalSearchConfig,
        point_cloud: np.ndarray | None = None,
        camera_pose: Pose | None = None,
        *,
        beliefs: Mapping[str, OctreeBelief] | None = None,
        registry: Any = None,
        grid: VoxelGrid | None = None,
    ):
        if not config.targets:
            raise ValueError("targets: a search needs at least one target")
        ids = [t.object_id for t in config.targets]
        if len(set(ids)) != len(ids):
            raise ValueError(f"targets: ids must be unique, got {ids}")
        self.config = config
        self.camera = config.camera
        self.camera_pose = camera_pose or Pose([0.0, 0.0, 1.0])
        points = None if point_cloud is None else np.asarray(point_cloud, dtype=float)
        self.grid = grid if grid is not None else grid_for(config, points, camera_pose)
        if self.grid.size != config.octree_size or self.grid.resolution != config.resolution:
            raise ValueError(
                f"grid: {self.grid.size} voxels of {self.grid.resolution} m, but the config says "
                f"octree_size {config.octree_size}, resolution {config.resolution}"
            )
        self.occupancy = OccupancyOctree(self.grid)
        if points is not None:
            self.occupancy.add_points(points)
        self.region = region_mask(
            self.grid, config.region_box, self.occupancy, config.occupancy_fill_height
        )
        if not self.region.any():
            raise ValueError("region_box: the search region does not overlap the octree")
        self.targets = list(config.targets)
        self.octree_beliefs: dict[str, OctreeBelief] = {}
        for t in self.targets:
            if beliefs is not None and t.object_id in beliefs:
                self.octree_beliefs[t.object_id] = beliefs[t.object_id]
            else:
                self.octree_beliefs[t.object_id] = prior_belief(
                    t, self.region, self.grid, self.occupancy, registry
                )
        self.rng = np.random.default_rng(config.seed)
        self.planner = make_planner(config.planner)
        self.level = planning_level(self.grid)
        side = self.grid.side(self.level)
        # centres of the planning-level voxels, in the flat order of the view tables
        self._plan_centers = self.grid.center(np.argwhere(np.ones((side,) * 3, bool)), self.level)
        self._found: dict[str, FoundObject] = {}
        self._detected: dict[str, Detection] = {}
        self._confirmed: set[str] = set()  # of _detected, those evidence enough for Find
        self._folded_pose: Pose | None = None  # the pose of the last frame folded in
        self._pending: MoveAction | FindAction | None = None
        self._graph: ViewGraph | None = None
        self._views: ViewSet | None = None
        self._tables: Tables | None = None
        self._views_version = -1
        self._refused: list[np.ndarray] = []  # viewpoints the robot failed to reach
        self._graphs_sampled = 0  # view graphs sampled so far (cover_peak skips the first)
        self._blocked_nodes: set[int] = set()  # their nodes in the current graph
        self._pending_node = -1
        self._last_move: Move | None = None  # the planned Move that last arrived (tree reuse)
        self._find_failed = False  # the last Find found nothing: not again before a move
        # the two-look Move under way (planner.macro_looks): (tables, chain, look taken), its
        # next look taken without planning while nothing is detected
        self._macro: tuple[Tables, dict[int, int], int] | None = None
        self._visited: list[np.ndarray] = []  # where each frame folded in was taken
        self._visited_axes: list[np.ndarray] = []  # and its camera's view axis
        self._step = 0
        self.planning_s = 0.0
        self.update_s = 0.0
        self.robot_s = 0.0
        self.path_length = 0.0
        self.last_stats: dict = {}
        self.history: list[tuple[str, Pose]] = []

    # ----------------------------------------------------------------------------- facade
    @property
    def done(self) -> bool:
        return len(self._found) == len(self.targets)

    @property
    def elapsed_s(self) -> float:
        """Total search time so far: planning + belief updates + robot time."""
        return self.planning_s + self.update_s + self.robot_s

    @property
    def views(self) -> ViewSet | None:
        """The view set of the current view graph (None before the first plan)."""
        return self._views

    def found(self) -> dict[str, FoundObject]:
        return dict(self._found)

    def mark_found(self, found: FoundObject) -> None:
        """Record a target found elsewhere (another local search, the global level): it is no
        longer searched for here, nor a reason to Find."""
        if found.object_id not in self.octree_beliefs:
            raise KeyError(
                f"object_id {found.object_id!r} is not a target; "
                f"targets are {list(self.octree_beliefs)}"
            )
        self._found.setdefault(found.object_id, found)
        self._detected.pop(found.object_id, None)
        self._confirmed.discard(found.object_id)

    def resume(
        self,
        camera_pose: Pose,
        beliefs: Mapping[str, OctreeBelief] | None = None,
        found: Mapping[str, FoundObject] | None = None,
    ) -> None:
        """Take the search up again after a pause (a hierarchical search's return visit): the
        camera is at ``camera_pose``, ``beliefs`` replace those of their targets (e.g. fresh
        slices of a belief of record), and the ``found`` targets (found elsewhere meanwhile) are
        no longer searched for."""
        for oid, belief in (beliefs or {}).items():
            if oid not in self.octree_beliefs:
                raise KeyError(
                    f"object_id {oid!r} is not a target; targets are {list(self.octree_beliefs)}"
                )
            if belief.size != self.grid.size:
                raise ValueError(
                    f"beliefs[{oid!r}]: an octree of {belief.size}, this search's is {self.grid.size}"
                )
            self.octree_beliefs[oid] = belief
        self._last_move = None  # the camera moved while paused: no plan continues
        self._macro = None
        for oid, f in (found or {}).items():
            if oid in self.octree_beliefs and oid not in self._found:
                self.mark_found(f)
        self.camera_pose = camera_pose

    def beliefs(self) -> dict[str, BeliefSummary]:
        """Belief peak of every target."""
        out = {}
        for oid, belief in self.octree_beliefs.items():
            coords, p = belief.mode(0)
            pos = tuple(float(v) for v in self.grid.center(coords[None], 0)[0])
            out[oid] = BeliefSummary(oid, pos, p, oid in self._found)
        return out

    def object_belief(self, object_id: str, level: int = 0) -> tuple[np.ndarray, np.ndarray]:
        if object_id not in self.octree_beliefs:
            raise KeyError(
                f"object_id {object_id!r} is not a target; targets are {list(self.octree_beliefs)}"
            )
        dense = self.octree_beliefs[object_id].dense(level)
        coords = np.argwhere(dense > 0)
        return self.grid.center(coords, level), dense[tuple(coords.T)]

    def belief_grid(self) -> BeliefGrid:
        return BeliefGrid(self.grid.depth, float(self.grid.resolution))

    def view_graph_positions(self) -> np.ndarray:
        return np.zeros((0, 3)) if self._graph is None else self._graph.positions.copy()

    def view_graph_edges(self) -> list[tuple[int, int]]:
        return [] if self._graph is None else self._graph.edges

    def plan(self) -> MoveAction | FindAction:
        """Plan the next action (raises RuntimeError while the last one is unreported)."""
        check_can_plan(self._pending)
        if self.done:
            raise RuntimeError("all targets are found: nothing to plan")
        t0 = time.perf_counter()
        if self._find_is_sure():
            # The last frame holds a target Find would count: nothing to weigh. (POUCT's
            # rollout sees the sampled target, so it rates "turn once more, then Find" above
            # a Find whose cone misses part of the belief, and could turn back and forth.)
            choice, self.last_stats = FIND, {"sure_find": True}
        elif (follow := self._macro_look()) is not None:
            # the planned Move's next look: the planner valued the Move with it
            choice, self.last_stats = follow, {"macro_look": True}
        else:
            ctx = self._context()
            choice = self.planner.plan(ctx)
            self.last_stats = dict(ctx.stats)
        self._step += 1
        if isinstance(choice, Find):
            action: MoveAction | FindAction = FindAction(f"{self._step}-find")
            self._macro = None
        else:
            if self.last_stats.get("macro_look"):
                view = self._macro[2]
            else:
                view = ctx.stats.get("look_view", ctx.look_views[choice.node])
                chain = ctx.macro_looks
                moved = choice.node != self._tables.node_of[self._views.current]
                self._macro = (self._tables, chain, view) if chain and moved else None
            pose = self._views.poses[view]
            action = MoveAction(f"{self._step}-move-{choice.node}", pose)
            self._pending_node = choice.node
        self._pending = action
        self.planning_s += time.perf_counter() - t0
        return action

    def update(self, observation: Observation) -> UpdateReport:
        """Fold in the robot's observation after the pending action (or an unsolicited frame)."""
        check_action_id(self._pending, observation)
        t0 = time.perf_counter()
        if observation.point_cloud is not None:
            self.occupancy.add_points(observation.point_cloud)
        pose = observation.camera_pose
        self.path_length += float(np.linalg.norm(pose.position - self.camera_pose.position))
        self.camera_pose = pose
        self.history.append((observation.action_id or "frame", pose))
        self._visited.append(pose.position.copy())
        self._visited_axes.append(pose.rotation[:, 2].copy())
        unfound = {oid: b for oid, b in self.octree_beliefs.items() if oid not in self._found}
        volume = self.camera.visible_volume(
            pose,
            self.grid,
            self.occupancy,
            level=0,
            surface=True,
            fractional=self.config.line_of_sight == "subrays",
        )
        model = self.config.detector
        if model.derived and self._folded_pose is not None and same_pose(pose, self._folded_pose):
            model = UNCHANGED  # the same image again: a real detector repeats its errors
        report = update_beliefs(unfound, volume, observation.detections, model)
        self._folded_pose = pose
        ignored = {id(d) for d, _ in report.ignored}
        self._detected = {
            d.object_id: d
            for d in observation.detections
            if d.object_id in unfound and id(d) not in ignored and not d.beyond_depth
        }  # a detection beyond the depth range moves the belief but gives no place to Find
        self._confirmed = {oid for oid, d in self._detected.items() if self._confident(oid, d)}
        self.robot_s += max(float(observation.elapsed_s), 0.0)
        self.update_s += time.perf_counter() - t0
        # only the Find's own observation declares found (not an unsolicited frame meanwhile)
        if (
            isinstance(self._pending, FindAction)
            and observation.action_finished
            and observation.action_id is not None
        ):
            before = len(self._found)
            for oid, det in self._detected.items():
                if oid not in self._confirmed:
                    continue  # not evidence enough yet (DetectorModel.find_confidence)
                if det.box is not None:
                    position = det.box.center
                    if not self._in_find_cone(position):
                        continue  # seen, but too far off the view axis for Find to count it
                else:  # label only: where the belief puts it
                    position = self.grid.center(self.octree_beliefs[oid].mode(0)[0][None], 0)[0]
                self._found[oid] = FoundObject(
                    oid, tuple(float(v) for v in position), self.elapsed_s
                )
            self._detected.clear()  # what was just found is no longer a reason to Find
            self._confirmed.clear()
            self._find_failed = len(self._found) == before
        elif isinstance(self._pending, MoveAction) and observation.action_finished:
            self._find_failed = False
        if observation.action_finished and observation.action_id is not None:
            self._last_move = (
                Move(self._pending_node) if isinstance(self._pending, MoveAction) else None
            )
            if self.last_stats.get("macro_look"):
                self._last_move = None  # a planned Move's next look: no branch of its own
            if any(d.object_id in unfound for d in observation.detections):
                self._macro = None  # the Move's looks stop at a detection, as planned
        if (
            isinstance(self._pending, MoveAction)
            and observation.action_finished
            and observation.action_id is not None
            and np.linalg.norm(pose.position - self._pending.viewpoint.position) > REFUSED_M
        ):
            self._last_move = None  # it did not arrive: no planned branch continues from here
            self._macro = None
            if not any(d.object_id in unfound for d in observation.detections):
                # The robot could not get there: never plan that viewpoint again. (A move
                # that ends early on a detection was stopped by its detector, not refused.)
                self._refused.append(self._pending.viewpoint.position.copy())
                self._blocked_nodes.add(self._pending_node)
        if observation.action_finished and observation.action_id is not None:
            self._pending = None
        return report

    def _in_find_cone(self, position: np.ndarray) -> bool:
        """Whether a detection at ``position`` is near enough the view axis for Find to count."""
        to = np.asarray(position) - self.camera_pose.position
        cos = float(np.dot(to, self.camera_pose.rotation[:, 2]) / max(np.linalg.norm(to), 1e-9))
        return cos >= np.cos(np.radians(self.config.find_angle_deg))

    def _find_is_sure(self) -> bool:
        """Whether Find now would count a target: the last frame detected an unfound target,
        with its box, within the Find cone (and no Find has failed here since)."""
        return not self._find_failed and any(
            det.box is not None and self._in_find_cone(det.box.center) and oid in self._confirmed
            for oid, det in self._detected.items()
        )

    def _confident(self, object_id: str, det: Detection) -> bool:
        """Whether a detection is evidence enough for Find: always with the paper's alpha and
        beta; with a derived detector model, once the target's belief within the detection's
        box, grown by a voxel (the box's and the pose's errors), holds ``find_confidence``."""
        model = self.config.detector
        if not model.derived:
            return True
        belief = self.octree_beliefs[object_id]
        if det.box is None:
            coords = belief.mode(0)[0][None]
            lo = self.grid.center(coords, 0)[0] - 1.5 * self.grid.resolution
            hi = lo + 3 * self.grid.resolution
        else:
            lo = det.box.min - self.grid.resolution
            hi = det.box.max + self.grid.resolution
        coords = self.grid.box_voxels(lo, hi, 0)
        return coords.size > 0 and float(belief.prob(0, coords).sum()) >= model.find_confidence

    # ----------------------------------------------------------------------------- planning
    def _context(self) -> PlanningContext:
        beliefs = [self.octree_beliefs[t.object_id] for t in self.targets]
        unfound = [b for t, b in zip(self.targets, beliefs) if t.object_id not in self._found]
        # the unfound targets' belief mass per planning voxel: for coverage and for the looks
        mass = sum(b.dense(self.level).ravel() for b in unfound)
        if self._graph is None or self._views_version != self.occupancy.version:
            if self._graph is None:
                self._graph, self._views, self._tables = self._new_graph(unfound)
                self._blocked_nodes = set()
            else:
                self._views, self._tables = self._build_views(self._graph)
            self._views_version = self.occupancy.version
        else:
            self._refresh_current_view()
            covered = float(mass[self._views.seen_by_nodes].sum()) / len(unfound)
            if covered < self.config.view_graph.resample_threshold:
                # A fresh graph replaces this one only if its views cover more of the belief:
                # swapping graphs every step would make the robot wander between them.
                graph, views, tables = self._new_graph(unfound)
                if float(mass[views.seen_by_nodes].sum()) / len(unfound) > covered:
                    self._graph, self._views, self._tables = graph, views, tables
                    self._blocked_nodes = set()
        found = sum(1 << k for k, t in enumerate(self.targets) if t.object_id in self._found)
        detected = sum(1 << k for k, t in enumerate(self.targets) if t.object_id in self._confirmed)
        if self._blocked_nodes:
            here = self._graph.nearest(self.camera_pose.position)
            if all(j in self._blocked_nodes for j in self._graph.neighbors[here]):
                # every way out was refused: start over from a fresh graph around the robot
                self._graph, self._views, self._tables = self._new_graph(unfound)
                self._blocked_nodes = set()
            else:
                self._tables.block(self._blocked_nodes)
        self._tables.no_find_view = self._views.current if self._find_failed else -1
        looks = self._look_views(mass)
        return PlanningContext(
            self._tables,
            self._graph,
            self._views,
            beliefs,
            found,
            detected,
            self._views.current,
            self.rng,
            look_views=looks,
            last_move=self._last_move,
            next_looks=self._next_looks(mass, looks),
            macro_looks=self._macro_chains(mass, looks),
            visited=self._taken_views()
            if self.config.planner.revisit_by == "view"
            else self._visited_nodes(),
        )

    def _visited_nodes(self) -> np.ndarray | None:
        """With ``planner.revisit_cost``, per node of the graph whether the robot has taken a
        frame there: within ``REFUSED_M`` of it, the distance at which a Move counts as having
        arrived (a resampled graph's nodes are new positions: a node is visited by where the
        robot was, not by its index). Else None (no memory)."""
        if self.config.planner.revisit_cost == 0.0:
            return None
        visited = np.array(self._visited).reshape(-1, 3)
        positions = self._graph.positions
        if len(visited) == 0:
            return np.zeros(len(positions), dtype=bool)
        d = np.linalg.norm(positions[:, None, :] - visited[None, :, :], axis=2)
        return d.min(axis=1) <= REFUSED_M

    def _taken_views(self) -> np.ndarray | None:
        """With ``planner.revisit_cost`` and ``revisit_by`` view, per view of the view set
        whether it was taken: a frame's camera stood within ``REFUSED_M`` of the view's
        position (where a Move counts as arrived) with its axis within the camera's half field
        of view (the narrower side's, the views' cone) of the view's axis: that frame saw most
        of what the view sees. Else None (no memory)."""
        if self.config.planner.revisit_cost == 0.0:
            return None
        views = self._views
        n = len(views.node_of)
        if not self._visited:
            return np.zeros(n, dtype=bool)
        at = np.array([p.position for p in views.poses], dtype=float).reshape(n, 3)
        frames = np.array(self._visited).reshape(-1, 3)
        axes = np.array(self._visited_axes).reshape(-1, 3)
        near = np.linalg.norm(at[:, None, :] - frames[None, :, :], axis=2) <= REFUSED_M
        cos_half = np.cos(np.arctan(min(self.camera.tan_h, self.camera.tan_v)))
        aligned = np.asarray(views.directions, dtype=float) @ axes.T >= cos_half
        return (near & aligned).any(axis=1)

    def _not_refused(self, points: np.ndarray) -> np.ndarray:
        """Whether each position (N, 3) is clear of the viewpoints the robot failed to reach."""
        refused = np.array(self._refused).reshape(-1, 3)
        if len(refused) == 0:
            return np.ones(len(points), dtype=bool)
        d = np.linalg.norm(points[:, None, :] - refused[None, :, :], axis=2)
        return d.min(axis=1) > 2 * REFUSED_M

    def _sample_graph(self, unfound) -> ViewGraph:
        return sample_view_graph(
            self.grid,
            self.occupancy,
            unfound,
            self.camera_pose.position,
            self.config.view_graph,
            self.rng,
            region_mask=self.region,
            reachable=self._not_refused,
        )

    def _new_graph(self, unfound) -> tuple[ViewGraph, ViewSet, Tables]:
        """A freshly sampled graph and its views; with ``view_graph.cover_peak``, up to that
        many nodes added in turn where they see the belief peak no view sees
        (:mod:`genmos.local3d.peak_cover`), to every graph but the search's first: that one
        is sampled from the prior, whose peak is most of the room (a flat prior is all peak),
        so its "unseen peak" is only what a dozen nodes cannot all see; after looks, the
        peak is what no look has lowered, and a peak no node sees is a real gap."""
        graph = self._sample_graph(unfound)
        views, tables = self._build_views(graph)
        vg = self.config.view_graph
        self._graphs_sampled += 1
        if vg.cover_peak == 0 or self._graphs_sampled == 1:
            return graph, views, tables
        mass = sum(b.dense(self.level).ravel() for b in unfound)
        free = free_space(self.grid, self.occupancy, vg.inflation)
        free &= self.region.any(axis=2)[:, :, None]
        for _ in range(vg.cover_peak):
            extra = peak_node(
                self.grid,
                self.occupancy,
                free,
                mass,
                views.seen_by_nodes,
                self.level,
                self.camera,
                vg,
                self.rng,
                reachable=self._not_refused,
            )
            if extra is None:
                break
            graph = connect(np.vstack([graph.positions, extra]), vg.degree, self.occupancy, free)
            views, tables = self._build_views(graph)
        return graph, views, tables

    def _build_views(self, graph: ViewGraph) -> tuple[ViewSet, Tables]:
        views = build_views(
            graph,
            self.camera,
            self.grid,
            self.occupancy,
            self.camera_pose,
            self.level,
            self.config.find_angle_deg,
            looks=self._belief_looks(graph),
            headings=self.config.view_graph.headings,
        )
        return views, Tables(
            graph,
            views,
            self.config.motion,
            len(self.targets),
            self._plan_centers,
            turn_in_place=self.config.planner.turn_in_place,
            seconds_per_step=self.config.planner.seconds_per_step,
        )

    def _belief_looks(self, graph: ViewGraph) -> np.ndarray | None:
        """The ``view_graph.belief_looks`` axes per node toward the unfound targets' belief."""
        m = self.config.view_graph.belief_looks
        if m == 0:
            return None
        unfound = [b for t, b in self.octree_beliefs.items() if t not in self._found]
        mass = sum(b.dense(self.level).ravel() for b in unfound)
        return belief_look_directions(
            graph.positions,
            self._plan_centers,
            mass,
            np.ascontiguousarray(self.occupancy.dense(self.level)),
            self.grid.lo,
            self.grid.voxel_size(self.level),
            self.camera,
            m,
        )

    def _refresh_current_view(self) -> None:
        """Recompute only the last view (the camera's actual pose) and its table rows."""
        v, side = self._views.current, self.grid.side(self.level)
        coords = self.camera.visible_volume(
            self.camera_pose,
            self.grid,
            self.occupancy.dense(self.level),
            level=self.level,
            surface=True,
        ).coords
        row = np.zeros(side**3, dtype=bool)
        row[(coords[:, 0] * side + coords[:, 1]) * side + coords[:, 2]] = True
        self._views.visible[v] = row
        self._views.poses[v] = self.camera_pose
        self._views.directions[v] = self.camera_pose.rotation[:, 2]
        self._views.node_of[v] = self._graph.nearest(self.camera_pose.position)
        self._views.rows[v] = bytes(row.view(np.uint8))
        cone = find_cone(
            self._views.directions[v : v + 1],
            self.camera_pose.position[None],
            self._plan_centers,
            self.config.find_angle_deg,
        )[0]
        centred = row & cone
        self._views.set_find_row(v, centred)
        self._tables.refresh_view(v, self._graph, self._views, self.config.motion)

    def _next_looks(self, mass: np.ndarray, looks: list[int]) -> dict[int, int] | None:
        """With ``planner.look_around`` > 1, each node's chain of looks after ``looks``
        (:func:`~genmos.local3d.look_around.look_chains`); else None (one look a node)."""
        k = self.config.planner.look_around
        return (
            None
            if k == 1
            else self._look_chains(mass, looks, k, self.config.planner.look_around_share)
        )

    def _macro_chains(self, mass: np.ndarray, looks: list[int]) -> dict[int, int] | None:
        """With ``planner.macro_looks`` > 1, the looks a Move to a node takes after its first
        (``looks``) while nothing is detected: the node's chain of looks, each the best at
        what the looks before it left unseen and at least ``macro_looks_share`` of what the
        first sees (:func:`~genmos.local3d.look_around.look_chains`); else None (one look a
        Move, today's)."""
        k = self.config.planner.macro_looks
        if k == 1 or self.config.planner.kind != "pouct":
            return None  # the baselines take one look a Move, as the paper's
        return self._look_chains(mass, looks, k, self.config.planner.macro_looks_share)

    def _look_chains(
        self, mass: np.ndarray, looks: list[int], k: int, min_share: float
    ) -> dict[int, int]:
        """Each node's chain of up to ``k`` looks after ``looks`` on this view set, the views
        near the current one left out (:func:`~genmos.local3d.look_around.look_chains`)."""
        return look_chains(
            self._views.look_matrix,
            self._views.visible,
            mass,
            looks,
            k,
            exclude=near_current(self._views),
            min_share=min_share,
        )

    def _macro_look(self) -> Move | None:
        """The next look of the two-look Move under way (``planner.macro_looks``), if its
        looks so far detected nothing, arrived, and the tables are still those it was planned
        on: a Move to that look's node (a turn in place there); else None (plan afresh)."""
        if self._macro is None:
            return None
        tables, chain, view = self._macro
        nxt = chain.get(view)
        if tables is not self._tables or nxt is None:
            self._macro = None
            return None
        self._macro = (tables, chain, nxt)
        return Move(tables.node_of[nxt])

    def _look_views(self, mass: np.ndarray) -> list[int]:
        """Per node, the view that sees the most of ``mass`` (the unfound targets' belief)."""
        return best_view_per_node(
            self._views.look_matrix @ mass, len(self._graph), exclude=near_current(self._views)
        )
