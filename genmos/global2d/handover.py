"""LocalSearches: where a hierarchical search's local searches go, how they are made, resumed
and ended.

A Stay puts a local box around the robot (:meth:`LocalSearches.box_center`: the box holding
the robot with the most unfound 2D mass, or a kept region nearly as good), its octree on the
map grid by whole voxels (:meth:`LocalSearches.box`). The local agent made there gets its
beliefs before construction: slices of the belief of record
(:class:`~genmos.global2d.area_belief.AreaBelief`). Agents are kept by region; a return visit
resumes one through :meth:`LocalSearchAgent.resume` with fresh slices; past
``max_local_searches`` the least recently used is dropped (:meth:`LocalSearches.activate`), its
time kept in the totals. The active search ends
when its region's mass drops below a share of what it held, its targets are found, its step
budget (``local_max_steps``, or ``local_max_s`` seconds of its total time since it was made or
resumed) is spent, it saw a target beyond its box, or (``local_leave_share``) its last steps
clear much less than its first ones did (:func:`yield_dropped`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from genmos.agent import FoundObject
from genmos.geometry import Box3D, Pose
from genmos.global2d.area_belief import AreaBelief
from genmos.global2d.belief2d import GridBelief
from genmos.global2d.config import HierarchicalConfig
from genmos.global2d.project import ColumnMap
from genmos.global2d.region2d import SearchRegion2D
from genmos.global2d.views2d import BoxMass, best_box_center
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.prior import region_belief, region_mask

BOX_MARGIN = 0.3  # a local box holds the robot at least this far (m) from its edges
REUSE_SHARE = 0.9  # a kept local region is resumed if it holds this share of the best box's mass
LEAVE_WINDOW = 3  # local_leave_share compares the mean yield of this many last and first steps

Key = tuple[int, int]


def yield_dropped(shares: list[float], leave_share: float, window: int = LEAVE_WINDOW) -> bool:
    """Whether a local search whose region held the 2D ``shares`` (at its start, then after
    each step) has stopped paying: its mean yield (the drop of the share in a step) over the
    last ``window`` steps is below ``leave_share`` times its mean yield over the first
    ``window``. Needs at least ``2 * window`` steps; a search whose first steps cleared
    nothing has nothing to compare with and goes on."""
    drops = -np.diff(np.asarray(shares, float))
    if len(drops) < 2 * window:
        return False
    first = float(drops[:window].mean())
    return first > 0.0 and float(drops[-window:].mean()) < leave_share * first


class LocalSearches:
    """The local searches of one hierarchical search, and the active one."""

    def __init__(
        self,
        config: HierarchicalConfig,
        region: SearchRegion2D,
        map_grid: VoxelGrid,
        area: tuple[np.ndarray, np.ndarray],
        record: AreaBelief,
        points: np.ndarray,
    ):
        self.config, self.region, self.map_grid = config, region, map_grid
        self.area, self.record, self.points = area, record, points
        self.extent = config.local.octree_size * config.local.resolution
        self.agents: dict[Key, LocalSearchAgent] = {}
        self._recorded: dict[int, set[str]] = {}  # per agent (by id): targets sliced from record
        self.active: LocalSearchAgent | None = None
        self.active_key: Key | None = None
        self.steps = 0  # local steps of the active search since it was (re)started
        self.exit_requested = False  # end the active search at the next plan
        self._mass0 = 1.0
        self._elapsed0 = 0.0  # the active search's elapsed_s when it was made active
        self.shares: list[float] = []  # the active search's region mass, at start and per step
        # planning and update seconds of the searches dropped past max_local_searches
        self.dropped_planning_s = 0.0
        self.dropped_update_s = 0.0
        self._last_use: dict[Key, int] = {}  # per kept search, when it was last made active
        self._uses = 0

    # ----------------------------------------------------------------------------- where
    def box(self, center_xy) -> Box3D:
        """The box of a local search centred near ``center_xy``: its corner on the map grid's
        lattice, from the area's floor up to its top or the octree's height."""
        lo, hi = self.area
        local = self.config.local
        corner = np.array([center_xy[0] - self.extent / 2, center_xy[1] - self.extent / 2, lo[2]])
        grid = VoxelGrid.on(self.map_grid, corner, local.octree_size, local.resolution)
        box_lo = grid.lo
        box_hi = np.array(
            [box_lo[0] + self.extent, box_lo[1] + self.extent, min(hi[2], box_lo[2] + self.extent)]
        )
        return Box3D((box_lo + box_hi) / 2, box_hi - box_lo)

    def box_mass(self, mass: np.ndarray) -> BoxMass:
        """The summed-area table of the 2D ``mass`` for boxes of this search's extent."""
        return BoxMass(self.region, mass, self.extent)

    def key(self, center_xy) -> Key:
        """Local regions are kept by their box centre, rounded to a quarter of the box."""
        return tuple(np.round(np.asarray(center_xy[:2]) / (self.extent / 4)).astype(int).tolist())

    def holds(self, center_xy, xy, slack: float = 0.0) -> bool:
        """Whether the box centred at ``center_xy`` holds ``xy`` at least BOX_MARGIN (less
        ``slack``) from its edges."""
        half = self.extent / 2 - BOX_MARGIN + slack
        return bool(np.all(np.abs(np.asarray(xy, float)[:2] - np.asarray(center_xy)[:2]) <= half))

    def box_center(self, robot_xy, mass: np.ndarray, box_mass: BoxMass | None = None) -> np.ndarray:
        """Where a Stay at ``robot_xy`` puts its local box: the box holding the robot with the
        most unfound 2D ``mass`` (flat; :func:`best_box_center`), or a kept region holding the
        robot whose mass is within REUSE_SHARE of that (its search has its graph and views).
        ``box_mass``: the :class:`BoxMass` of ``mass``, shared by calls for the same mass."""
        if box_mass is None:
            box_mass = self.box_mass(mass)
        fresh = best_box_center(
            robot_xy, self.extent, self.region, mass, *self.area, BOX_MARGIN, box_mass=box_mass
        )

        def held(c) -> float:
            return float(box_mass.held(c)[0])

        best, best_mass = fresh, held(fresh)
        for agent in self.agents.values():
            c = (agent.grid.lo + agent.grid.extent / 2)[:2]
            if agent.done or not self.holds(c, robot_xy):
                continue
            kept = held(c)
            if kept >= REUSE_SHARE * best_mass:
                best, best_mass = c, kept / REUSE_SHARE
        return best

    # ----------------------------------------------------------------------------- make, resume
    def create(
        self,
        box: Box3D,
        points: np.ndarray | None,
        targets: tuple,
        seed: int,
        camera_pose: Pose,
    ) -> LocalSearchAgent:
        """A local search for ``targets`` over ``box`` (its octree on the map grid), its beliefs
        the record's slices there. A target with no mass in the box gets a uniform belief over
        it, kept out of the record (the record says it is not there)."""
        local = self.config.local
        grid = VoxelGrid.on(self.map_grid, box.min, local.octree_size, local.resolution)
        lo, hi = grid.lo, grid.lo + (box.max - box.min)
        cfg = replace(
            local,
            targets=tuple(targets),
            origin=tuple(grid.origin),
            region_box=(tuple(lo), tuple(hi)),
            seed=seed,
        )
        if points is None or len(points) == 0:
            inside = np.all((self.points >= lo) & (self.points <= hi), axis=1)
            points = self.points[inside]
        occupancy = OccupancyOctree(grid)
        occupancy.add_points(points)
        region = region_mask(grid, cfg.region_box, occupancy, cfg.occupancy_fill_height)
        beliefs, recorded = {}, set()
        for t in targets:
            b = self.record.slice(t.object_id, grid, region) if region.any() else None
            if b is not None:
                beliefs[t.object_id] = b
                recorded.add(t.object_id)
            elif region.any():
                beliefs[t.object_id] = region_belief(region)
        agent = LocalSearchAgent(cfg, points, camera_pose, beliefs=beliefs, grid=grid)
        self._recorded[id(agent)] = recorded
        return agent

    def recorded(self, agent: LocalSearchAgent) -> set[str]:
        """The targets whose belief in ``agent`` is a slice of the record."""
        return set(self._recorded[id(agent)])

    def resume(
        self, key: Key, camera_pose: Pose, found: Mapping[str, FoundObject]
    ) -> LocalSearchAgent:
        """Take up the kept search at ``key`` again with fresh slices of the record (what was
        seen meanwhile included); targets ``found`` since are not searched (nor Found) again."""
        agent = self.agents[key]
        recorded = self._recorded[id(agent)] - set(found)
        beliefs = {oid: self.record.slice(oid, agent.grid, agent.region) for oid in recorded}
        agent.resume(camera_pose, beliefs, found)
        return agent

    def write_back(
        self, agent: LocalSearchAgent, found: Mapping[str, FoundObject], object_ids=None
    ) -> set[str]:
        """The record takes what ``agent`` believes over its box (its recorded, unfound
        targets, or those of ``object_ids``); returns the targets written."""
        ids = self._recorded[id(agent)] if object_ids is None else set(object_ids)
        ids = {oid for oid in ids if oid not in found}
        for oid in ids:
            self.record.write_back(oid, agent.grid, agent.octree_beliefs[oid])
        return ids

    # ----------------------------------------------------------------------------- run, end
    def activate(self, key: Key, agent: LocalSearchAgent, mass: float, steps: int) -> None:
        """Make ``agent`` the active search; its region now holds ``mass`` (see :meth:`mass`)."""
        self.agents[key] = agent
        self._uses += 1
        self._last_use[key] = self._uses
        self.active, self.active_key = agent, key
        self._mass0, self.steps = max(mass, 1e-12), steps
        # read only under a cap: without one the search's time plays no part in ending it
        capped = self.config.local_max_s is not None
        self._elapsed0 = float(agent.elapsed_s) if capped else 0.0
        self.shares = [float(mass)]
        self._drop_least_recent()

    def _drop_least_recent(self) -> None:
        """Drop the least recently used searches past ``max_local_searches``. Nothing of their
        beliefs is lost: every frame they took was written back into the record (a write now
        would undo what later frames folded in there)."""
        while len(self.agents) > self.config.max_local_searches:
            key = min(self.agents, key=self._last_use.__getitem__)
            agent = self.agents.pop(key)
            del self._last_use[key]
            self._recorded.pop(id(agent), None)
            self.dropped_planning_s += agent.planning_s
            self.dropped_update_s += agent.update_s

    def end(self) -> None:
        self.active = self.active_key = None

    def mass(self, agent: LocalSearchAgent, beliefs2d: Mapping[str, GridBelief], unfound) -> float:
        """The 2D mass of ``agent``'s region, averaged over the ``unfound`` targets."""
        cells = ColumnMap(self.region, agent.grid, agent.region).cells_with_voxels()
        unfound = list(unfound)
        if not unfound:
            return 0.0
        return float(np.mean([beliefs2d[o].prob.ravel()[cells].sum() for o in unfound]))

    def spent_s(self) -> float:
        """Seconds of total time (robot, planning, updates) the active search has spent since
        it was made or resumed."""
        return float(self.active.elapsed_s) - self._elapsed0

    def out_of_time(self) -> bool:
        """Whether the active search has spent ``local_max_s`` (never when it is None)."""
        cap = self.config.local_max_s
        return cap is not None and self.spent_s() >= cap

    def should_end(
        self, beliefs2d: Mapping[str, GridBelief], found: Mapping[str, FoundObject], targets
    ) -> bool:
        """Whether the active search ends now (see the module docstring)."""
        agent = self.active
        if self.exit_requested:
            self.exit_requested = False
            return True
        unfound = [t.object_id for t in targets if t.object_id not in found]
        if not unfound:
            return True
        if all(t.object_id in agent.found() or t.object_id in found for t in agent.targets):
            return True
        if self.steps >= self.config.local_max_steps or self.out_of_time():
            return True
        mass = self.mass(agent, beliefs2d, unfound)
        if self.steps > 0:  # a fresh search's first call comes before its first frame
            self.shares.append(mass)
        leave = self.config.local_leave_share
        if leave is not None and yield_dropped(self.shares, leave):
            return True
        return mass < self.config.local_mass_threshold * self._mass0
