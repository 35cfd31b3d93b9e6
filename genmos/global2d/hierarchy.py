"""HierarchicalSearch: a 2D global search whose Stay action hands over to 3D local agents.

It is the global agent: the 2D side (region, one :class:`GridBelief` per target, the
topological graph and its views, a coarse 3D map of the whole area), the global planner, and
the routing of actions and frames between the levels; the local searches themselves are
:class:`~genmos.global2d.handover.LocalSearches`. The loop is the same as for a local agent
(:mod:`genmos.agent`)::

    Move / Find (global) -> the robot moves or declares; observations update the beliefs
    Stay -> RegionRequest(box): the robot sends a point cloud of the box; a LocalSearchAgent
            is made for it (or a kept one resumed), its belief a slice of the record, and it
            plans until its region's mass drops below a fraction of what it was, its targets
            are found, or its step budget ends.

Under the 2D belief lies the belief of record (:class:`~genmos.global2d.area_belief.AreaBelief`):
one 3D belief per target over the whole area on the map (:mod:`genmos.global2d.areamap`: a box
of voxels at the local search's 0.1 m, or the config's ``map_resolution``, at any area). The 2D
belief is its column marginal; a local search's belief is a slice of it, taken at hand-over and
again at every resume, and the frames the local search takes are written back into it, so the
2D and the local beliefs agree over the local box. Local octrees sit on the map grid by whole
voxels.

In explore mode (``explore=True``) nothing is known beforehand but the area box: the belief of
record still covers the whole area (unseen space keeps its belief), while the region's masks are
those of :class:`~genmos.global2d.known_floor.KnownFloor` (the floor seen or stood on, clear of
the obstacles seen); every frame grows what is known (:meth:`HierarchicalSearch.
grow_known_region`), the next global plan takes the grown region and samples a fresh graph on
it, and Stay boxes are placed by the mass over known cells only.

The global planner's model is the 3D-MOS one in 2D, with three changes that made it work in
the lobby (`genmos bench hier`): a view detects a target in a cell with the probability that it
sees the cell's column mass (not a 2D fan that promises whole columns); time is discounted by
seconds (a Stay runs a whole local search); and a Stay's box is, of the boxes that hold the
robot, the one with the most mass.
"""

from __future__ import annotations

import time

import numpy as np

from genmos.agent import (
    BeliefSummary,
    FindAction,
    FoundObject,
    MoveAction,
    Observation,
    RegionRequest,
    SearchAgent,
    check_action_id,
    check_can_plan,
)
from genmos.geometry import Box3D, Pose, yaw_pitch_pose
from genmos.global2d.area_belief import AreaBelief
from genmos.global2d.areamap import AreaMap, map_grid, prior_weights
from genmos.global2d.belief2d import GridBelief
from genmos.global2d.config import HierarchicalConfig
from genmos.global2d.fov2d import camera_fan
from genmos.global2d.graph2d import (
    TopoGraph,
    coverage_dropped,
    floor_distances,
    sample_topo_graph,
)
from genmos.global2d.handback import handback_view, raised_voxels
from genmos.global2d.handover import BOX_MARGIN, LocalSearches
from genmos.global2d.known_floor import KnownFloor, area_bounds, region_from_points
from genmos.global2d.project import ColumnMap
from genmos.global2d.region2d import SearchRegion2D
from genmos.global2d.views2d import (
    NodeViews2D,
    ReachBox,
    ViewSet2D,
    build_views_2d,
    local_box_cells,
    node_views_2d,
    reach_box_center,
)
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.observation import UNCHANGED, UpdateReport, same_pose
from genmos.local3d.occupancy import load_points
from genmos.local3d.views import most_mass_views
from genmos.planning.planners import PlanningContext, make_planner
from genmos.planning.pomdp import Find, Stay
from genmos.planning.tables import Tables

# global views look 20 deg down (furniture tops) and 50 deg down (the floor near the robot)
GLOBAL_PITCHES = (np.radians(20.0), np.radians(50.0))
# explore: the topological graph is sampled again once the known floor grew by this share
GRAPH_REGROWTH = 0.2


class HierarchicalSearch(SearchAgent):
    """2D global + 3D local multi-object search behind the SearchAgent facade.

    Args:
        config: the hierarchical configuration.
        point_cloud: (N, 3) world points of the whole area (floor, furniture).
        camera_pose: the camera pose now.
        registry: where the targets' priors are looked up (default: the installed plugins).
        explore: know nothing beyond the area box and what the observations show
            (``point_cloud`` is then what is known at the start, if anything): see
            :meth:`grow_known_region`.
    """

    def __init__(
        self,
        config: HierarchicalConfig,
        point_cloud,
        camera_pose: Pose,
        *,
        registry=None,
        explore: bool = False,
    ):
        if not config.targets:
            raise ValueError("targets: a search needs at least one target")
        self.config = config
        self.registry = registry
        self.targets = list(config.targets)
        self.camera = config.local.camera
        self.detector = config.local.detector
        self._folded_pose: Pose | None = None  # the pose of the last frame folded in
        self.camera_pose = camera_pose
        self.points = load_points(point_cloud) if point_cloud is not None else np.zeros((0, 3))
        lo, hi = area_bounds(config, self.points)
        self.area = (lo, hi)
        self.region = region_from_points(config, self.points, camera_pose.position[:2], (lo, hi))
        self.explore = bool(explore)
        if self.explore:
            self._start_exploring()
        # the map of the whole area: a box of voxels at the local resolution (or the config's
        # map_resolution), whatever the area
        self.map_grid = map_grid(lo, hi, config.map_resolution, config.local.resolution)
        self.map_occ = AreaMap(self.map_grid)
        self.map_occ.add_points(self.points)
        map_mask = self.map_grid.box_mask(lo, hi)
        self.columns = ColumnMap(self.region, self.map_grid, map_mask)
        search = self.region.search.ravel() & self.columns.cells_with_voxels()
        cell = self.columns.voxel_cell
        in_search = (cell >= 0) & search[np.maximum(cell, 0)]
        # The belief of record: one 3D belief per target over the whole area on the map;
        # the 2D belief is its column marginal (repeated views of the same voxels lower a cell
        # only as much as they lower what is really left there).
        self.area_belief = AreaBelief(
            self.columns,
            {t.object_id: self._map_prior(t, map_mask) for t in self.targets},
            in_search,
        )
        self.beliefs2d: dict[str, GridBelief] = {
            t.object_id: self.area_belief.marginal(t.object_id) for t in self.targets
        }
        self.rng = np.random.default_rng(config.seed)
        self.planner = make_planner(config.planner)
        self.locals = LocalSearches(
            config, self.region, self.map_grid, self.area, self.area_belief, self.points
        )
        self._found: dict[str, FoundObject] = {}
        self._detected: dict = {}
        self._pending = None
        self._pending_level: str | None = None  # "global" or "local": who planned _pending
        # stay_reach: the centre (x, y) of the box a Stay moved the robot into; its local
        # search starts at the next plan (None: no Stay waits)
        self._pending_stay: np.ndarray | None = None
        self.reach_moves = 0  # moves into a box within stay_reach made for a Stay
        self._node_dist: tuple | None = None  # (graph, region, per node path lengths)
        self._graph: TopoGraph | None = None
        self._node_views: NodeViews2D | None = None  # the graph's node views (per graph)
        self._graph_coverage = 1.0  # what the graph's views covered when it was sampled
        self.graph_samples = 0  # topological graphs sampled so far
        self.handback_looks = 0  # frames taken at a local box's raised surfaces as it ended
        self._views: ViewSet2D | None = None
        self._tables: Tables | None = None
        self._fraction_cache: tuple | None = None
        self._fractions: np.ndarray | None = None
        self._step = 0
        self._global_planning_s = 0.0
        self._nested_local_s = 0.0  # of the global plan running now, a local plan's seconds
        self._global_update_s = 0.0
        self.robot_s = 0.0
        self.path_length = 0.0
        self.history: list[tuple[str, Pose]] = []
        self.last_stats: dict = {}
        self.local_visits: list[tuple[float, float]] = []
        self._find_failed = False  # the last global Find found nothing
        # cells in a frame's 2D field of view so far (kept with stay_seen_weight only)
        self.looked = np.zeros(self.region.shape, bool)
        # map voxels in a frame's 3D visible volume so far (stay_seen_view: voxels only)
        self.seen_voxels = np.zeros(self.area_belief.shape, bool)

    def _map_prior(self, target, map_mask: np.ndarray) -> np.ndarray:
        """Prior weights of one target over the map, from its named prior (plugin priors
        included): the local searches take their beliefs from it."""
        if target.prior == "values":
            raise ValueError(
                f"targets[{target.object_id}].prior: 'values' is shaped for one octree; a "
                "hierarchical search needs a prior over the whole area (from-file with a .npz of "
                "points and values, or a plugin)"
            )
        return prior_weights(target, map_mask, self.map_grid, self.map_occ, self.registry)

    # ----------------------------------------------------------------------------- facade
    @property
    def active(self) -> LocalSearchAgent | None:
        """The local search running now (None: the global level plans)."""
        return self.locals.active

    @active.setter
    def active(self, agent: LocalSearchAgent | None) -> None:
        if agent is None:
            self.locals.end()
        else:
            key = next(k for k, a in self.locals.agents.items() if a is agent)
            self.locals.activate(key, agent, self._local_mass(agent), self.locals.steps)

    @property
    def local_agents(self) -> dict[tuple[int, int], LocalSearchAgent]:
        """The local searches made so far, by region."""
        return self.locals.agents

    @property
    def done(self) -> bool:
        return len(self._found) == len(self.targets)

    @property
    def planning_s(self) -> float:
        kept = sum(a.planning_s for a in self.local_agents.values())
        return self._global_planning_s + kept + self.locals.dropped_planning_s

    @property
    def update_s(self) -> float:
        kept = sum(a.update_s for a in self.local_agents.values())
        return self._global_update_s + kept + self.locals.dropped_update_s

    @property
    def elapsed_s(self) -> float:
        return self.planning_s + self.update_s + self.robot_s

    def found(self) -> dict[str, FoundObject]:
        return dict(self._found)

    def beliefs(self) -> dict[str, BeliefSummary]:
        out = {}
        for oid, b in self.beliefs2d.items():
            p = b.prob
            cell = np.unravel_index(int(np.argmax(p)), p.shape)
            xy = self.region.centers(np.array([cell]))[0]
            out[oid] = BeliefSummary(
                oid, (float(xy[0]), float(xy[1]), 0.0), float(p[cell]), oid in self._found
            )
        return out

    def object_belief(self, object_id: str, level: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """The 2D belief as cell centres (z = 0) and probabilities (``level`` is ignored)."""
        if object_id not in self.beliefs2d:
            raise KeyError(
                f"object_id {object_id!r} is not a target; targets are {list(self.beliefs2d)}"
            )
        p = self.beliefs2d[object_id].prob
        cells = np.argwhere(p > 0)
        xy = self.region.centers(cells)
        return np.column_stack([xy, np.zeros(len(xy))]), p[tuple(cells.T)]

    def belief3d(self, object_id: str) -> tuple[np.ndarray, np.ndarray]:
        """The 3D belief over the whole area on the map (the 2D belief is its column
        marginal): voxel centres (K, 3) with non-zero probability and their probabilities."""
        if object_id not in self.area_belief.log3d:
            raise KeyError(
                f"object_id {object_id!r} is not a target; targets are {list(self.beliefs2d)}"
            )
        p = self.area_belief.normalised(object_id)
        coords = np.argwhere(p > 0)
        return self.map_grid.center(coords), p[tuple(coords.T)]

    def belief_map(self, object_id: str) -> np.ndarray:
        """The 2D belief [ix, iy] of one target (for pictures)."""
        return self.beliefs2d[object_id].prob

    def view_graph_positions(self) -> np.ndarray:
        if self._graph is None:
            return np.zeros((0, 3))
        p = self._graph.positions
        return np.column_stack([p, np.full(len(p), self.config.camera_height)])

    def view_graph_edges(self) -> list[tuple[int, int]]:
        return [] if self._graph is None else self._graph.edges

    # ----------------------------------------------------------------------------- planning
    def plan(self) -> MoveAction | FindAction | RegionRequest:
        check_can_plan(self._pending)
        if self.done:
            raise RuntimeError("all targets are found: nothing to plan")
        if self.active is not None and self.locals.should_end(
            self.beliefs2d, self._found, self.targets
        ):
            ending = self.active
            self.locals.end()
            if self.config.handback_look is not None:
                t0 = time.perf_counter()
                look = self._handback_look(ending)
                self._global_planning_s += time.perf_counter() - t0
                if look is not None:
                    self._pending, self._pending_level = look, "global"
                    return look
        if self.active is not None:
            self.locals.steps += 1
            action = self.active.plan()
            self.last_stats = {"level": "local", **self.active.last_stats}
            self._pending, self._pending_level = action, "local"
            return action
        t0 = time.perf_counter()
        self._nested_local_s = 0.0
        try:
            if self.explore and self.known.dirty:
                self._refresh_known_region()
            followed = self._follow_pending_stay() if self._pending_stay is not None else None
            action, level = followed or self._global_choice()
        finally:
            # a resumed search's first plan is in its own planning_s already (see _stay)
            self._global_planning_s += time.perf_counter() - t0 - self._nested_local_s
        self._pending, self._pending_level = action, level
        return action

    def _global_choice(self) -> tuple[MoveAction | FindAction | RegionRequest, str]:
        """The global planner's choice as an action, and its level."""
        ctx = self._context()
        choice = self.planner.plan(ctx)
        self.last_stats = {"level": "global", **ctx.stats}
        self._step += 1
        if isinstance(choice, Stay):
            return self._stay()
        if isinstance(choice, Find):
            return FindAction(f"g{self._step}-find"), "global"
        view = ctx.stats.get("look_view", ctx.look_views[choice.node])
        pose = self._views.poses[view]
        if self._repeats_last_frame(pose):
            # the same image again folds in nothing (a real detector repeats itself), so
            # looking again from here can never confirm a detection: search here
            return self._stay()
        return MoveAction(f"g{self._step}-move-{choice.node}", pose), "global"

    def _handback_look(self, agent: LocalSearchAgent) -> MoveAction | None:
        """The frame ``agent`` owes its box's raised surfaces as it hands back
        (``config.handback_look``; :mod:`genmos.global2d.handback`), or None."""
        hb = self.config.handback_look
        views = agent.views
        if hb is None or views is None:
            return None
        unfound = [
            t.object_id
            for t in agent.targets
            if t.object_id not in self._found and t.object_id not in agent.found()
        ]
        if not unfound:
            return None
        mass = sum(agent.octree_beliefs[o].dense(agent.level).ravel() for o in unfound)
        side = agent.grid.side(agent.level)
        centers = agent.grid.center(np.argwhere(np.ones((side,) * 3, bool)), agent.level)
        raised = raised_voxels(centers[:, 2], agent.grid.lo[2], hb.min_height)
        allowed = None
        if hb.max_distance is not None:
            here = self.camera_pose.position
            near = [np.linalg.norm(p.position - here) <= hb.max_distance for p in views.poses]
            allowed = np.array(near[:-1], bool)
        view = handback_view(views.visible, mass, raised, hb.share, allowed)
        if view is None or self._repeats_last_frame(views.poses[view]):
            return None
        self.handback_looks += 1
        return MoveAction(f"g{self._step}-handback", views.poses[view])

    def _repeats_last_frame(self, pose: Pose) -> bool:
        """Whether a frame from ``pose`` would be the last folded frame again, which a derived
        detector model does not count twice (DetectorModel)."""
        return (
            self.detector.derived
            and self._folded_pose is not None
            and same_pose(pose, self._folded_pose)
        )

    def _stay(self, at_robot: bool = False) -> tuple[MoveAction | FindAction | RegionRequest, str]:
        """A Stay: start (or resume) a local search around the robot, the action and its level;
        with ``stay_reach`` (unless ``at_robot``), first a move into a box within reach that
        holds more (:meth:`_reach_box`), its search left pending for the next plan."""
        here = self.camera_pose.position[:2]
        if self.config.stay_reach is not None and not at_robot:
            mass = self._stay_mass(self._unfound_mass())
            far = self._reach_box(here, self._robot_distances(), mass)
            if far is not None:
                self._pending_stay = far.center
                self.reach_moves += 1
                return MoveAction(f"g{self._step}-reach", self._entry_pose(far, mass)), "global"
        return self._stay_at(self._box_center(here))

    def _follow_pending_stay(self) -> tuple[MoveAction | FindAction | RegionRequest, str] | None:
        """The local search a Stay moved the robot for, at the plan after the move: there if
        the robot is in its box, else (a refused or failed move) today's Stay at the robot, once
        (the pending Stay is dropped either way). None: the move's frame detected a target, the
        global planner decides (a Find)."""
        center, self._pending_stay = self._pending_stay, None
        if self._detected:
            return None
        self._step += 1
        self.last_stats = {"level": "global", "reach_stay": True}
        here = self.camera_pose.position[:2]
        if self.locals.holds(center, here, slack=self.region.cell_size / 2):
            return self._stay_at(center)
        return self._stay(at_robot=True)

    def _robot_distances(self) -> np.ndarray:
        """Path lengths (m, [ix, iy]; inf: unreachable) along the floor from the reachable cell
        nearest the robot."""
        cell, _ = self.region.cell_of(self._floor_anchor()[None])
        return floor_distances(self.region, cell).reshape(self.region.shape)

    def _node_distances(self) -> np.ndarray:
        """Per graph node, path lengths (K, n_cells) along the floor (kept per graph)."""
        g = self._graph
        kept = self._node_dist
        if kept is None or kept[0] is not g or kept[1] is not self.region:
            cells, _ = self.region.cell_of(g.positions)
            self._node_dist = (g, self.region, floor_distances(self.region, cells))
        return self._node_dist[2]

    def _reach_box(
        self, xy, dist: np.ndarray, mass: np.ndarray | None = None, box_mass=None
    ) -> ReachBox | None:
        """With ``stay_reach``: the box of most Stay mass (:meth:`_stay_mass`) within reach of
        ``xy`` (path lengths ``dist`` from it) if it does not hold ``xy`` and holds more than
        the box a Stay at ``xy`` puts today (:meth:`_box_center`); None: today's box."""
        if mass is None:
            mass = self._stay_mass(self._unfound_mass())
        if box_mass is None:
            box_mass = self.locals.box_mass(mass)
        far = reach_box_center(
            dist,
            self.locals.extent,
            self.region,
            box_mass,
            self.config.stay_reach,
            *self.area,
            BOX_MARGIN,
        )
        if far is None or self.locals.holds(far.center, xy):
            return None
        today = self._box_center(xy, mass, box_mass)
        if box_mass.held(far.center)[0] <= box_mass.held(today)[0] + 1e-12:
            return None
        return far

    def _entry_pose(self, far: ReachBox, mass: np.ndarray) -> Pose:
        """The pose a Stay's move takes the robot to: the entry cell's centre at the global
        camera height, facing the centroid of the box's Stay ``mass`` (flat, the one the box
        was chosen by), 20 deg down."""
        xy = self.region.centers(np.array([far.entry]))[0]
        box = local_box_cells(self.region, far.center, self.locals.extent).ravel()
        mass = mass * box
        to = far.center if mass.sum() <= 0 else mass @ self.region.centers() / mass.sum()
        d = np.asarray(to, float) - xy
        yaw = float(np.arctan2(d[1], d[0])) if np.hypot(*d) > 1e-9 else 0.0
        return yaw_pitch_pose([xy[0], xy[1], self.config.camera_height], yaw, GLOBAL_PITCHES[0])

    def _stay_at(self, center) -> tuple[MoveAction | FindAction | RegionRequest, str]:
        """Start (or resume) the local search of the box centred at ``center``."""
        key = self.locals.key(center)
        self.local_visits.append((float(center[0]), float(center[1])))
        if key in self.locals.agents:
            # A kept search holds every target unfound when it was made, so one is left while
            # the search goes on.
            agent = self.locals.resume(key, self.camera_pose, self._found)
            self.locals.activate(key, agent, self._local_mass(agent), steps=1)
            before = agent.planning_s
            action = agent.plan()
            self._nested_local_s += agent.planning_s - before
            self.last_stats = {"level": "local", **agent.last_stats}
            return action, "local"
        return RegionRequest(f"g{self._step}-stay", self.locals.box(center)), "global"

    def _unfound_mass(self) -> np.ndarray:
        """Flat 2D mass of the unfound targets (the search cells when all are found)."""
        unfound = [t.object_id for t in self.targets if t.object_id not in self._found]
        mass = sum(self.beliefs2d[o].prob for o in unfound) if unfound else self.region.search
        return np.asarray(mass, float).ravel()

    def _box_center(self, robot_xy, mass: np.ndarray | None = None, box_mass=None) -> np.ndarray:
        """Where a Stay at ``robot_xy`` puts its local box (for the unfound 2D ``mass``,
        default: now, weighed by :meth:`_stay_mass`; ``box_mass``: the table of the weighed
        mass, shared by calls for the same mass)."""
        mass = self._unfound_mass() if mass is None else mass
        if box_mass is None:
            mass = self._stay_mass(mass)
        return self.locals.box_center(robot_xy, mass, box_mass)

    def _stay_mass(self, mass: np.ndarray) -> np.ndarray:
        """The flat 2D ``mass`` a Stay's box is placed by: in explore mode only where the map
        is known; with ``stay_seen_weight``, the cells already looked at count that share less
        (``stay_seen_view``: whole cells in a 2D field of view, or the share of each cell's
        mass a frame saw in 3D, :meth:`seen_share`)."""
        if self.explore:  # local searches where the map is known
            mass = mass * self.known_cells().ravel()
        w = self.config.stay_seen_weight
        if w is not None:
            mass = mass * (1.0 - w * self.seen_share())
        return mass

    def seen_share(self) -> np.ndarray:
        """Flat (n_cells,): how far each cell counts as looked at for ``stay_seen_weight``.
        ``fan``: 1 where a frame's 2D field of view held the cell. ``voxels``: the share of the
        cell's column mass (the unfound targets' 3D beliefs, each normalised; the map voxels
        where every target is found) in voxels a frame's visible volume held."""
        if self.config.stay_seen_view == "fan":
            return self.looked.ravel().astype(float)
        unfound = [t.object_id for t in self.targets if t.object_id not in self._found]
        if unfound:
            w = sum(self.area_belief.normalised(o) for o in unfound)
        else:
            w = np.ones(self.area_belief.shape)
        column = self.columns.project(w)
        seen = self.columns.project(w * self.seen_voxels)
        return np.divide(seen, column, out=np.zeros_like(seen), where=column > 0).clip(0.0, 1.0)

    def _note_looked(self, pose: Pose) -> None:
        """Add the cells in the camera's 2D field of view from ``pose`` to :attr:`looked`."""
        self.looked |= camera_fan(self.region, self.camera, pose)

    def _context(self) -> PlanningContext:
        unfound = [t for t in self.targets if t.object_id not in self._found]
        mass = sum(self.beliefs2d[t.object_id].prob for t in unfound)
        stale = self._graph is None or coverage_dropped(
            self._coverage(mass, len(unfound)),
            self._graph_coverage,
            self.config.graph.resample_threshold,
        )
        if stale:
            self._graph = sample_topo_graph(
                self.region, mass, self.camera_pose.position, self.config.graph, self.rng
            )
            self.graph_samples += 1
        self._build_views()
        if stale:
            self._graph_coverage = self._coverage(mass, len(unfound))
        # no Find from where a Find just found nothing (as the local search does)
        self._tables.no_find_view = self._views.current if self._find_failed else -1
        found = sum(1 << k for k, t in enumerate(self.targets) if t.object_id in self._found)
        detected = sum(1 << k for k, t in enumerate(self.targets) if t.object_id in self._detected)
        beliefs = [_CellSampler(self.beliefs2d[t.object_id]) for t in self.targets]
        looks = self._look_views()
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
        )

    def _coverage(self, mass: np.ndarray, n_unfound: int) -> float:
        """The share of the unfound 2D ``mass`` (averaged over the targets) that the graph's
        views see or its Stays search."""
        covered = self._views.seen_by_nodes | self._views.local.any(axis=0)
        return float(mass.ravel()[covered].sum() / n_unfound)

    def _build_views(self) -> None:
        cam = self.camera
        hfov = float(np.degrees(2 * np.arctan(cam.tan_h)))
        extent = self.config.local.octree_size * self.config.local.resolution
        mass = self._stay_mass(self._unfound_mass())  # once for every node's Stay box
        box_mass = self.locals.box_mass(mass)
        if self._node_views is None or self._node_views.graph is not self._graph:
            self._node_views = node_views_2d(
                self._graph,
                self.region,
                hfov,
                cam.far,
                cam.near,
                self.config.camera_height,
                GLOBAL_PITCHES,
            )
        self._views = build_views_2d(
            self._graph,
            self.region,
            self.camera_pose,
            hfov,
            cam.far,
            cam.near,
            self.config.camera_height,
            GLOBAL_PITCHES,
            extent,
            box_extent=extent,
            area=self.area,
            box_centers=self._node_box_centers(mass, box_mass),
            nodes=self._node_views,
        )
        # The planner's detection model: from each view, a target in a cell is seen with the
        # probability that the 3D camera sees its column (the share of the column's voxels in the
        # view on the coarse 3D map). A 2D fan alone would promise whole columns, under tables
        # and behind the couch included, and the planner would wander about looking.
        fractions = self._view_fractions()
        q = np.ceil(fractions * 255.0).clip(0, 255).astype(np.uint8)
        self._views.rows = [bytes(r) for r in q]
        self._views.find_rows = [bytes((r > 0).astype(np.uint8)) for r in q]
        self._fractions = fractions
        self._tables = Tables(
            self._graph,
            self._views,
            self.config.local.motion,
            len(self.targets),
            self.region.centers(),
            local_rows=self._views.local_rows,
            stay_cost=self.config.stay_cost,
            local_success=self.config.local_success,
            turn_in_place=self.config.planner.turn_in_place,
            fractional_rows=True,
            seconds_per_step=self.config.seconds_per_step,
        )

    def _node_box_centers(self, mass: np.ndarray, box_mass) -> np.ndarray:
        """(K, 2): the box a Stay at each graph node searches in the planner's model, by the
        rule the Stay is carried out by (with ``stay_reach``: a box within reach of the node
        that holds more, :meth:`_reach_box`), so that the model values the Stay it gets."""
        nodes = self._graph.positions
        out = np.array([self._box_center(p, mass, box_mass) for p in nodes])
        if self.config.stay_reach is not None:
            dist = self._node_distances()
            for n, p in enumerate(nodes):
                far = self._reach_box(p, dist[n], mass, box_mass)
                if far is not None:
                    out[n] = far.center
        return out

    def _view_voxels(self, pose: Pose) -> np.ndarray:
        """Flat indices of the in-area map voxels the camera sees from ``pose``."""
        coords = self.map_occ.visible_volume(self.camera, pose, surface=True).coords
        flat = np.ravel_multi_index(tuple(coords.T), self.map_grid.shape)
        return flat[self.columns.voxel_cell.ravel()[flat] >= 0]

    def _view_fractions(self) -> np.ndarray:
        """(V, n_cells): per global view, the share of each cell's column *mass* (the unfound
        targets' 3D beliefs, each normalised) the camera sees. The node views' voxels are found
        once per graph; the current view's every time."""
        if self._fraction_cache is None or self._fraction_cache[0] is not self._graph:
            voxels = [self._view_voxels(pose) for pose in self._views.poses[:-1]]
            self._fraction_cache = (self._graph, voxels)
        voxels = [*self._fraction_cache[1], self._view_voxels(self._views.poses[-1])]
        cell = self.columns.voxel_cell.ravel()
        w = np.zeros(cell.size)
        for t in self.targets:
            if t.object_id not in self._found:
                w += self.area_belief.normalised(t.object_id).ravel()
        valid = cell >= 0
        column = np.bincount(cell[valid], weights=w[valid], minlength=self.columns.n_cells)
        # one weighted bincount over (view, cell) pairs for all views at once
        n = self.columns.n_cells
        idx = np.concatenate(voxels)
        view = np.repeat(np.arange(len(voxels)), [len(v) for v in voxels])
        seen = np.bincount(view * n + cell[idx], weights=w[idx], minlength=len(voxels) * n)
        seen = seen.reshape(len(voxels), n)
        out = np.divide(seen, column, out=np.zeros_like(seen), where=column[None, :] > 0)
        return out.clip(0.0, 1.0)

    def _look_views(self) -> list[int]:
        """Per node, the global view that sees the most 2D belief mass of the unfound targets."""
        mass = sum(
            self.beliefs2d[t.object_id].prob.ravel()
            for t in self.targets
            if t.object_id not in self._found
        )
        return most_mass_views(self._fractions, mass, len(self._graph))

    # ----------------------------------------------------------------------------- explore
    def _start_exploring(self) -> None:
        """Explore mode's start: the known floor (:class:`KnownFloor`) holds the points given,
        if any, and the robot's footprint; the region of record is the area's whole grid (its
        belief covers every cell, seen or not), its masks what is known."""
        lo, hi = self.area
        self.known = KnownFloor(self.config, self.area, self.region, keep=(lo[2] - 0.1, hi[2]))
        self.known.add_points(self.points)
        self.known.stand(self.camera_pose)
        self.seen = np.zeros(self.region.shape, bool)
        self._set_region(self.known.region(self.seen, self.camera_pose.position[:2]))
        self._graph_known = 0  # reachable cells when the graph was last sampled

    def known_cells(self) -> np.ndarray:
        """Bool [ix, iy] of the cells the robot has seen or stood on (explore)."""
        return self.seen | self.known.stood

    def grow_known_region(self, points: np.ndarray | None, pose: Pose) -> None:
        """Explore: fold what a frame at ``pose`` shows into what is known: its points (new
        ones into the 3D map too, so the frame's visible volume stops at what it shows), the
        robot's footprint and the cells of its 2D field of view. The region follows at the
        next global plan (:meth:`_refresh_known_region`)."""
        if points is not None and len(points):
            new = self.known.add_points(points)
            if len(new):
                self.map_occ.add_points(new)
                self.region.occluders = self.region.occluders | self.known.occluders
        self.known.stand(pose)
        fan = camera_fan(self.region, self.camera, pose)
        if (fan & ~self.seen).any():
            self.seen |= fan
            self.known.dirty = True

    def _refresh_known_region(self) -> None:
        """The region from what is known now, the local searches' map with it, and a fresh
        topological graph over it once the known floor grew by :data:`GRAPH_REGROWTH` since the
        graph was sampled, or a node of it is no longer on reachable floor. The known floor is
        taken from the reachable cell nearest the camera (a local view may hold the camera over
        furniture, where no floor is); a region with no reachable cell is not taken."""
        region = self.known.region(self.seen, self._floor_anchor())
        if not region.reachable.any():
            return
        self._set_region(region)
        self.locals.points = self.known.points
        reach = int(self.region.reachable.sum())
        stale = self._graph is None or reach >= (1 + GRAPH_REGROWTH) * self._graph_known
        if not stale:
            cells, inside = self.region.cell_of(self._graph.positions)
            stale = not (inside.all() and self.region.reachable[tuple(cells.T)].all())
        if stale:
            self._graph, self._graph_known = None, reach

    def _floor_anchor(self) -> np.ndarray:
        """(x, y) under the camera if the region holds it as reachable, else the centre of the
        region's reachable cell nearest it."""
        xy = self.camera_pose.position[:2]
        cell, inside = self.region.cell_of(xy[None])
        reach = self.region.reachable
        if (inside[0] and reach[tuple(cell[0])]) or not reach.any():
            return xy
        centers = self.region.centers(np.argwhere(reach))
        return centers[np.argmin(np.linalg.norm(centers - xy, axis=1))]

    def _set_region(self, region: SearchRegion2D) -> None:
        """Make ``region`` (same grid, new masks) the region of record everywhere it is held."""
        self.region = region
        if hasattr(self, "columns"):
            self.columns.region = region
            self.locals.region = region

    # ----------------------------------------------------------------------------- local search
    def _local_mass(self, agent: LocalSearchAgent) -> float:
        unfound = [t.object_id for t in self.targets if t.object_id not in self._found]
        return self.locals.mass(agent, self.beliefs2d, unfound)

    def _create_local(self, box: Box3D, points: np.ndarray | None) -> LocalSearchAgent:
        """A local search of the unfound targets over ``box`` (see LocalSearches.create)."""
        unfound = tuple(t for t in self.targets if t.object_id not in self._found)
        seed = int(self.rng.integers(2**31))
        return self.locals.create(box, points, unfound, seed, self.camera_pose)

    # ----------------------------------------------------------------------------- observations
    def update(self, observation: Observation) -> UpdateReport:
        pending = self._pending
        check_action_id(pending, observation)
        t0 = time.perf_counter()
        self.robot_s += max(float(observation.elapsed_s), 0.0)
        if isinstance(pending, RegionRequest) and observation.action_id == pending.action_id:
            points = (
                None if observation.point_cloud is None else load_points(observation.point_cloud)
            )
            if self.explore and points is not None:
                self.grow_known_region(points, observation.camera_pose)
            agent = self._create_local(pending.box, points)
            self._refresh_2d(self.locals.write_back(agent, self._found))
            self.locals.activate(
                self.locals.key(pending.box.center[:2]), agent, self._local_mass(agent), steps=0
            )
            self._pending = self._pending_level = None
            self._global_update_s += time.perf_counter() - t0
            return UpdateReport()
        pose = observation.camera_pose
        self.path_length += float(np.linalg.norm(pose.position - self.camera_pose.position))
        self.camera_pose = pose
        self.history.append((observation.action_id or "frame", pose))
        if self.config.stay_seen_weight is not None:
            self._note_looked(pose)
        if self.explore:  # what the frame shows is known before it is folded in
            cloud = observation.point_cloud
            self.grow_known_region(None if cloud is None else load_points(cloud), pose)
        report = UpdateReport()
        local_t = 0.0
        # the active local search hears its own actions' frames and unsolicited ones
        to_local = self.active is not None and self._pending_level != "global"
        if to_local:
            l0 = time.perf_counter()
            report = self.active.update(observation)
            local_t = time.perf_counter() - l0
            if any(
                d.object_id not in self._found and "outside" in why for d, why in report.ignored
            ):
                # a target seen beyond this region: the global level decides
                self.locals.exit_requested = True
            for oid, f in self.active.found().items():
                if oid not in self._found:
                    self._found[oid] = FoundObject(oid, f.position, self.elapsed_s)
        self._fold(observation, self.active if to_local else None)
        if (
            isinstance(pending, FindAction)
            and self._pending_level == "global"
            and observation.action_finished
        ):
            for oid, det in self._detected.items():
                pos = det.box.center if det.box is not None else (*pose.position[:2], 0.0)
                self._found[oid] = FoundObject(oid, tuple(float(v) for v in pos), self.elapsed_s)
            # a Find that found nothing is not tried again from here: the 2D field of view can
            # think a cell in view that the camera does not see, and would repeat it forever
            self._find_failed = not self._detected
            self._detected = {}
        elif isinstance(pending, MoveAction | RegionRequest):
            self._find_failed = False
        if observation.action_finished and observation.action_id is not None:
            self._pending = self._pending_level = None
        self._global_update_s += time.perf_counter() - t0 - local_t
        return report

    def _fold(self, observation: Observation, local: LocalSearchAgent | None) -> None:
        """Fold a frame into the record: on the map grid, except the voxels under ``local`` (the
        local search that took the frame), which take what it now believes there."""
        volume = self.map_occ.visible_volume(self.camera, observation.camera_pose, surface=True)
        if self.config.stay_seen_weight is not None and self.config.stay_seen_view == "voxels":
            self.seen_voxels[tuple(np.asarray(volume.coords, np.int64).reshape(-1, 3).T)] = True
        unfound = {t.object_id for t in self.targets if t.object_id not in self._found}
        recorded = unfound & self.locals.recorded(local) if local is not None else set()
        dets, model = observation.detections, self.detector
        pose = observation.camera_pose
        if model.derived and self._folded_pose is not None and same_pose(pose, self._folded_pose):
            model = UNCHANGED  # the same image again: a real detector repeats its errors
        self._folded_pose = pose
        self._detected = self.area_belief.fold(
            volume, dets, model, sorted(recorded), skip=None if local is None else local.grid
        )
        self._detected.update(
            self.area_belief.fold(volume, dets, model, sorted(unfound - recorded))
        )
        if local is not None:
            self.locals.write_back(local, self._found, recorded)
        self._refresh_2d(unfound)
        if self.detector.derived:  # a detection counts for Find once the belief confirms it
            self._detected = {
                oid: d for oid, d in self._detected.items() if self._confirmed(oid, d)
            }

    def _confirmed(self, object_id: str, det) -> bool:
        """Whether the record holds ``find_confidence`` of the target within the detection's
        box grown by a map voxel (a label-only detection: never; a global Find needs a box)."""
        if det.box is None:
            return False
        pad = self.map_grid.resolution
        mass = self.area_belief.mass_in_box(object_id, det.box.min - pad, det.box.max + pad)
        return mass >= self.detector.find_confidence

    def _refresh_2d(self, object_ids) -> None:
        """The 2D beliefs of ``object_ids``: the record's column marginals."""
        for oid in object_ids:
            self.beliefs2d[oid] = self.area_belief.marginal(oid)


class _CellSampler:
    """Adapts a GridBelief to the planners' belief interface (sample, mode, dense)."""

    def __init__(self, belief: GridBelief):
        self.belief = belief

    def sample(self, rng, n):
        return self.belief.sample(rng, n)

    def dense(self, level=0):
        return self.belief.prob

    def mode(self, level=0):
        p = self.belief.prob
        cell = np.unravel_index(int(np.argmax(p)), p.shape)
        return np.array(cell), float(p[cell])
