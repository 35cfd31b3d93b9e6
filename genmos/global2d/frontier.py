"""FrontierSearch: classic frontier-based exploration as a global planner (the baseline).

What most robots would do instead of a belief-driven search: keep a 2D map of which floor
cells the camera has seen, go to the nearest *frontier* (a reachable seen cell next to an
unseen one; nearest by path length along the floor), look around there (turn in place through
headings one horizontal field of view apart, a frame at each pitch), and repeat; a target the
detector reports on the way is declared found (Find) at once. It ends when no reachable
frontier is left: :attr:`FrontierSearch.exhausted` says so before any plan() (a caller, the
mission's behaviour tree, ends the search as *explored* then; a plan() past it raises).

It drives the same robot, camera and detector as :class:`~genmos.global2d.hierarchy.
HierarchicalSearch` and counts time the same way (robot time reported by the observations +
planning and update wall time). Seen cells are the 2D field of view of
:func:`~genmos.global2d.fov2d.fan_visible` (range and horizontal angle of the camera, occluded
by the occlusion band), the map the robot keeps in 2D as exploration does. The "belief" it
shows is uniform over the cells it has not seen yet (exploration's implicit one).

With ``explore=True`` nothing is known beforehand (no prior map): the obstacles and occluders
are those of the point clouds the observations bring, the base may go only over floor it has
seen (or stood on) clear of them, and the known region grows as the robot observes
(:class:`~genmos.global2d.known_floor.KnownFloor`, shared with the hierarchical search's
explore mode); frontier cells are then known floor next to cells not seen yet.

Chosen with ``planner.kind: frontier`` in the hierarchical section (``genmos.factory``).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.ndimage import binary_dilation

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
from genmos.geometry import Pose, yaw_pitch_pose
from genmos.global2d.config import HierarchicalConfig
from genmos.global2d.fov2d import camera_fan, fan_visible, heading
from genmos.global2d.graph2d import floor_distances
from genmos.global2d.known_floor import KnownFloor, area_bounds, near_cells, region_from_points
from genmos.global2d.region2d import SearchRegion2D
from genmos.local3d.observation import UpdateReport
from genmos.local3d.occupancy import load_points

_EIGHT = np.ones((3, 3), bool)


def frontier_mask(seen: np.ndarray, reachable: np.ndarray, unknown: np.ndarray) -> np.ndarray:
    """Frontier cells: reachable cells already seen that touch (8-neighbours) an ``unknown``
    cell not seen yet. All bool arrays of one shape."""
    unseen = unknown & ~seen
    return reachable & seen & binary_dilation(unseen, structure=_EIGHT)


def nearest_frontier(
    region: SearchRegion2D, robot_cell: np.ndarray, candidates: np.ndarray
) -> tuple[np.ndarray, float] | None:
    """The candidate cell (2,) nearest the robot by path length along the floor, and that
    length; None if no candidate is reachable. Ties go to the first cell in C order."""
    if not candidates.any():
        return None
    dist = floor_distances(region, np.asarray(robot_cell)[None])[0].reshape(region.shape)
    d = np.where(candidates, dist, np.inf)
    flat = int(np.argmin(d))
    if not np.isfinite(d.ravel()[flat]):
        return None
    return np.array(np.unravel_index(flat, region.shape)), float(d.ravel()[flat])


class FrontierSearch(SearchAgent):
    """Frontier exploration behind the SearchAgent facade (see the module docstring).

    Args:
        config: the hierarchical configuration (its region bands, cell size, camera height,
            local camera and ``frontier`` section); ``planner.kind`` is ``frontier``.
        point_cloud: (N, 3) world points of the whole area (the prior map).
        camera_pose: the camera pose now.
        registry: unused (frontier exploration keeps no prior); accepted like the others.
        explore: know nothing beyond what the observations show (``point_cloud`` is then what
            is known at the start, if anything; the area box is required).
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
        self.targets = list(config.targets)
        self.camera = config.local.camera
        self.camera_pose = camera_pose
        points = load_points(point_cloud) if point_cloud is not None else np.zeros((0, 3))
        lo, hi = area_bounds(config, points)
        self.area = (lo, hi)
        self.explore = bool(explore)
        self.region = region_from_points(config, points, camera_pose.position[:2], (lo, hi))
        # what there is to see: every cell a camera could look into (not inside a wall)
        self.unknown = self.region.search & ~self.region.occluders
        self.seen = np.zeros(self.region.shape, bool)
        self.hfov_deg = float(np.degrees(2 * np.arctan(self.camera.tan_h)))
        self.pitches = [np.radians(p) for p in config.frontier.look_pitches_deg]
        self._queue: list[Pose] = []  # the rest of the look-around planned
        self._looked: list[np.ndarray] = []  # where the robot looked around (x, y)
        self._visited = np.zeros(self.region.shape, bool)
        self._found: dict[str, FoundObject] = {}
        self._detected: dict = {}  # unfound target id -> its detection (last frame)
        self._pending = None
        self._step = 0
        self._planning_s = 0.0
        self._update_s = 0.0
        self.robot_s = 0.0
        self.path_length = 0.0
        self.frontiers_visited = 0
        self.last_stats: dict = {}
        self._exhausted = False
        self._dirty = False
        if self.explore:
            # nothing is known but what the robot observes: the obstacles and occluders its
            # point clouds show, the cells it has seen, and the floor it stood on
            self.known = KnownFloor(config, self.area, self.region)
            self._add_points(points)
            self.known.stand(camera_pose)
            self._rebuild()
            # it starts by looking around where it stands (all headings: nothing is seen yet)
            self._queue = self._look_around(camera_pose.position[:2].copy())
        else:
            self._mark_seen(camera_pose)

    # ----------------------------------------------------------------------------- facade
    @property
    def done(self) -> bool:
        return len(self._found) == len(self.targets)

    @property
    def planning_s(self) -> float:
        return self._planning_s

    @property
    def update_s(self) -> float:
        return self._update_s

    @property
    def elapsed_s(self) -> float:
        return self._planning_s + self._update_s + self.robot_s

    def found(self) -> dict[str, FoundObject]:
        return dict(self._found)

    @property
    def exhausted(self) -> bool:
        """True once nothing is left to explore and no detection waits for its Find: every
        reachable frontier was visited and a target is still unfound. Worked out here (the
        next look-around planned, its time counted as planning), so it holds before plan()."""
        if self.done or self._detected or self._pending is not None:
            return False
        if not self._queue and not self._exhausted:
            t0 = time.perf_counter()
            try:
                self._fill_queue()
            finally:
                self._planning_s += time.perf_counter() - t0
        return self._exhausted

    def _uniform_unseen(self) -> np.ndarray:
        """Exploration's implicit belief [ix, iy]: uniform over the cells not seen yet."""
        left = self.unknown & ~self.seen
        if not left.any():
            left = self.unknown
        return left / max(int(left.sum()), 1)

    def beliefs(self) -> dict[str, BeliefSummary]:
        p = self._uniform_unseen()
        cell = np.unravel_index(int(np.argmax(p)), p.shape)
        xy = self.region.centers(np.array([cell]))[0]
        out = {}
        for t in self.targets:
            f = self._found.get(t.object_id)
            pos = f.position if f else (float(xy[0]), float(xy[1]), 0.0)
            out[t.object_id] = BeliefSummary(
                t.object_id, pos, 1.0 if f else float(p[cell]), f is not None
            )
        return out

    def object_belief(self, object_id: str, level: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Cell centres (z = 0) of the unseen cells and their (uniform) probabilities."""
        return self._cells(object_id, self.belief_map(object_id))

    def belief_map(self, object_id: str) -> np.ndarray:
        """The 2D "belief" [ix, iy] of one target: uniform over the unseen cells."""
        if object_id not in {t.object_id for t in self.targets}:
            raise KeyError(
                f"object_id {object_id!r} is not a target; targets are "
                f"{[t.object_id for t in self.targets]}"
            )
        return self._uniform_unseen()

    def _cells(self, object_id: str, p: np.ndarray):
        cells = np.argwhere(p > 0)
        xy = self.region.centers(cells)
        return np.column_stack([xy, np.zeros(len(xy))]), p[tuple(cells.T)]

    def view_graph_positions(self) -> np.ndarray:
        p = np.asarray(self._looked, float).reshape(-1, 2)
        return np.column_stack([p, np.full(len(p), self.config.camera_height)])

    def view_graph_edges(self) -> list[tuple[int, int]]:
        return [(i, i + 1) for i in range(len(self._looked) - 1)]

    @property
    def covered_m2(self) -> float:
        """Area (m^2) of the cells seen so far."""
        return float(self.seen.sum() * self.region.cell_size**2)

    # ----------------------------------------------------------------------------- planning
    def plan(self) -> MoveAction | FindAction:
        check_can_plan(self._pending)
        if self.done:
            raise RuntimeError("all targets are found: nothing to plan")
        t0 = time.perf_counter()
        try:
            self._step += 1
            if self._detected:
                action = FindAction(f"f{self._step}-find")
                self.last_stats = {"level": "global", "planner": "frontier", "reason": "detected"}
            else:
                action = self._next_move()
        finally:
            self._planning_s += time.perf_counter() - t0
        self._pending = action
        return action

    def _fill_queue(self) -> None:
        """Plan the look-around at the nearest frontier, if the last is used up; none left:
        :attr:`exhausted`."""
        while not self._queue:
            if self.explore and self._dirty:  # the known region, once per frontier chosen
                self._rebuild()
            goal = self._choose_frontier()
            if goal is None:
                self._exhausted = True
                return
            # a frontier from which no heading sees anything new is dropped (it is marked
            # visited), and the next one tried
            self._queue = self._look_around(goal)
            self.frontiers_visited += 1

    def _next_move(self) -> MoveAction:
        self._fill_queue()
        if not self._queue:
            raise RuntimeError(
                "frontier exploration is complete: no reachable frontier is left (every "
                "reachable part of the area was seen); check exhausted before plan()"
            )
        pose = self._queue.pop(0)
        self.last_stats = {
            "level": "global",
            "planner": "frontier",
            "frontiers": int(self._frontier_candidates().sum()),
            "look_left": len(self._queue),
        }
        return MoveAction(f"f{self._step}-move", pose)

    def _frontier_candidates(self) -> np.ndarray:
        known = self.seen | self.known.stood if self.explore else self.seen
        return frontier_mask(known, self.region.reachable, self.unknown) & ~self._visited

    def _choose_frontier(self) -> np.ndarray | None:
        """World (x, y) of the nearest reachable frontier cell, or None."""
        cell, _ = self.region.cell_of(self.camera_pose.position[None])
        robot = cell[0]
        if not self.region.reachable.any():
            return None
        if not self.region.reachable[tuple(robot)]:  # e.g. pushed into an inflated margin
            reach = np.argwhere(self.region.reachable)
            xy = self.camera_pose.position[:2]
            robot = reach[np.argmin(np.linalg.norm(self.region.centers(reach) - xy, axis=1))]
        hit = nearest_frontier(self.region, robot, self._frontier_candidates())
        return None if hit is None else self.region.centers(hit[0][None])[0]

    def _look_around(self, xy: np.ndarray) -> list[Pose]:
        """The turn in place at ``xy``: headings one horizontal field of view apart, starting
        along the way there, each kept only if its 2D field of view holds a cell not seen yet
        (a frame at each pitch; the pitches snake, so each heading changes the pitch once at
        most). Empty when no heading would see anything new."""
        here = self.camera_pose.position[:2]
        away = np.asarray(xy, float) - here
        start = (
            float(np.arctan2(away[1], away[0]))
            if np.linalg.norm(away) > 1e-6
            else heading(self.camera_pose)
        )
        n = max(int(np.ceil(360.0 / self.hfov_deg - 1e-9)), 1)
        eye = [float(xy[0]), float(xy[1]), self.config.camera_height]
        unseen = self.unknown & ~self.seen
        poses, turn = [], 0
        for k in range(n):
            yaw = start + 2 * np.pi * k / n
            fan = fan_visible(
                self.region, xy, yaw, self.hfov_deg, self.camera.far, self.camera.near
            )
            if not (fan & unseen).any():
                continue
            pitches = self.pitches if turn % 2 == 0 else self.pitches[::-1]
            poses += [yaw_pitch_pose(eye, yaw, p) for p in pitches]
            turn += 1
        self._looked.append(np.asarray(xy, float))
        self._visited |= near_cells(
            self.region, np.asarray(xy)[None], max(self.config.frontier.visited_radius, 1e-6)
        )
        return poses

    # ----------------------------------------------------------------------------- observations
    def _mark_seen(self, pose: Pose) -> None:
        self.seen |= camera_fan(self.region, self.camera, pose)

    # ----------------------------------------------------------------------------- explore
    def _add_points(self, points: np.ndarray) -> None:
        """Fold an observed point cloud into the known map (explore)."""
        self.known.add_points(points)
        self.region.occluders = self.region.occluders | self.known.occluders
        self._dirty |= self.known.dirty

    def _rebuild(self) -> None:
        """The known region (explore, :meth:`KnownFloor.region`): what it has not seen to be a
        wall may hold the target."""
        self.region = self.known.region(self.seen, self.camera_pose.position[:2])
        self.unknown = ~self.region.occluders
        self._dirty = False

    @property
    def known_m2(self) -> float:
        """Area (m^2) of the free floor known (explore; in prior mode all reachable floor)."""
        return float(self.region.reachable.sum() * self.region.cell_size**2)

    def update(self, observation: Observation) -> UpdateReport:
        pending = self._pending
        check_action_id(pending, observation)
        t0 = time.perf_counter()
        try:
            self.robot_s += max(float(observation.elapsed_s), 0.0)
            pose = observation.camera_pose
            self.path_length += float(np.linalg.norm(pose.position - self.camera_pose.position))
            self.camera_pose = pose
            if self.explore:
                if observation.point_cloud is not None:
                    self._add_points(load_points(observation.point_cloud))
                self.known.stand(pose)
                self._dirty |= self.known.dirty
                before = int(self.seen.sum())
                self._mark_seen(pose)
                self._dirty |= int(self.seen.sum()) != before
            else:
                self._mark_seen(pose)
            ids = {t.object_id for t in self.targets}
            now = {
                d.object_id: d
                for d in observation.detections
                if d.object_id in ids and d.object_id not in self._found
            }
            if isinstance(pending, FindAction) and observation.action_finished:
                # declare what this frame sees, else what the frame before it saw
                for oid, det in {**self._detected, **now}.items():
                    pos = det.box.center if det.box is not None else (*pose.position[:2], 0.0)
                    self._found[oid] = FoundObject(
                        oid, tuple(float(v) for v in pos), self.elapsed_s
                    )
                self._detected = {}
            else:
                self._detected.update(now)
            if observation.action_finished and observation.action_id is not None:
                self._pending = None
        finally:
            self._update_s += time.perf_counter() - t0
        return UpdateReport()
