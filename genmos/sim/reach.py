"""What the simulated robot can reach and see in a world: the reachability and visibility check.

A world's spots are only worth searching when the robot can find a target there. This module
answers, for a :class:`~genmos.sim.scenarios.Scenario` and the robot's body
(:class:`RobotReach`, from :class:`~genmos.sim.params.SimRobotParams` and optionally the
mission's view graph):

- the reachable floor: the cells of the base's free floor (:func:`genmos.sim.navigation.free_floor`,
  the same rule the robot walks by) connected to the start (8-connected components);
- free floor the robot cannot reach (pockets and closed rooms), with their area;
- per spot, whether it is *reachable* (the open space it lies in, bounded by walls only, holds
  reachable floor: a spot in a room without a door is not) and *visible*: some camera position
  the robot can take sees the target's centre, within the camera's range, with no box of the
  scene on the line of sight. A camera position is one the robot's ``move_to`` accepts: at a
  height in the arm's range (sampled at ``heights`` levels), clear of every box by the camera's
  clearance, within ``arm_reach`` of reachable floor. The camera turns to any yaw and pitch,
  so its field of view never hides a point in range: only the range and occlusion matter.

Everything is vectorised over the floor raster (distance transforms, connected components,
difference arrays) and over the candidate rays of a spot (a slab test against all nearby boxes
at once); the only Python loop is over the spots.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from genmos.sim.navigation import box_cells, free_floor, grid_shape
from genmos.sim.scenarios import Scenario

CHUNK = 256  # candidate rays tested at once (nearest first)
TARGET_HALF_HEIGHT = 0.07  # the centre of a target above its spot (the cat is about 0.14 m tall)


@dataclass(frozen=True)
class RobotReach:
    """The robot's body as the check needs it (defaults: the sim robot's defaults)."""

    base_radius: float = 0.25
    base_height: float = 0.7
    arm_reach: float = 0.8
    camera_radius: float = 0.05
    min_height: float = 0.3
    max_height: float = 1.2
    near: float = 0.2
    far: float = 1.5
    resolution: float = 0.05
    heights: int = 5  # camera heights sampled from min_height to max_height
    view_step: float = 0.1  # spacing of the candidate camera positions (m)

    @classmethod
    def from_params(cls, params=None, view_graph=None) -> RobotReach:
        """From :class:`~genmos.sim.params.SimRobotParams` (default: its defaults) and a
        mission's :class:`~genmos.local3d.config.ViewGraphConfig` (its height range narrows
        the arm's, its inflation widens the camera's clearance)."""
        from genmos.sim.params import SimRobotParams

        p = params if params is not None else SimRobotParams()
        lo, hi, clearance = p.min_height, p.max_height, p.camera_radius
        if view_graph is not None:
            lo, hi = max(lo, view_graph.height_range[0]), min(hi, view_graph.height_range[1])
            clearance = max(clearance, view_graph.inflation)
        return cls(
            base_radius=p.base_radius,
            base_height=p.base_height,
            arm_reach=p.arm_reach,
            camera_radius=clearance,
            min_height=lo,
            max_height=max(hi, lo),
            near=p.near,
            far=p.far,
            resolution=p.nav_resolution,
        )


@dataclass
class ReachReport:
    """The check's answer for one scenario (see the module docstring)."""

    free: np.ndarray  # (nx, ny) bool: the base fits
    reachable: np.ndarray  # (nx, ny) bool: free and connected to the start
    start_ok: bool  # the start is on free floor
    pockets: list[tuple[float, tuple[float, float]]]  # unreachable free floor: (m^2, centre)
    spot_reachable: np.ndarray  # (n_spots,) bool
    spot_visible: np.ndarray  # (n_spots,) bool
    witnesses: list[tuple[float, float, float] | None] = field(default_factory=list)

    @property
    def ok_spots(self) -> np.ndarray:
        return self.spot_reachable & self.spot_visible


def obstacles(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) mins and maxes of the furniture boxes and inner walls (the robot's obstacles)."""
    boxes = [b for piece in scenario.furniture for b in piece.boxes] + list(scenario.walls)
    lo = np.array([b[0] for b in boxes], float).reshape(-1, 3)
    hi = np.array([b[1] for b in boxes], float).reshape(-1, 3)
    return lo, hi


def check(scenario: Scenario, robot: RobotReach | None = None, min_pocket_m2: float = 0.5):
    """The :class:`ReachReport` of ``scenario`` for ``robot`` (default :class:`RobotReach`);
    ``pockets`` lists unreachable free floor of at least ``min_pocket_m2``."""
    robot = robot or RobotReach()
    res = robot.resolution
    area = scenario.area
    shape = grid_shape(area, res)
    lo, hi = obstacles(scenario)
    free = free_floor(area, lo, hi, robot.base_radius, robot.base_height, res)
    labels, n = ndimage.label(free, structure=np.ones((3, 3), bool))
    s = scenario.robot_start
    si, sj = _cell(area, res, shape, s.x, s.y)
    start_ok = bool(free[si, sj])
    reachable = labels == labels[si, sj] if start_ok else np.zeros(shape, bool)
    pockets = _pockets(labels, n, reachable, area, res, min_pocket_m2)
    spots = np.array([sp.position for sp in scenario.spots], float).reshape(-1, 3)
    spot_reachable = _spots_reachable(scenario, spots, reachable, shape, res)
    visible, witnesses = _spots_visible(area, lo, hi, spots, reachable, shape, robot)
    return ReachReport(
        free, reachable, start_ok, pockets, spot_reachable, visible & spot_reachable, witnesses
    )


def _cell(area, res, shape, x, y) -> tuple[int, int]:
    i = int(np.clip(np.floor((x - area[0]) / res), 0, shape[0] - 1))
    j = int(np.clip(np.floor((y - area[1]) / res), 0, shape[1] - 1))
    return i, j


def _pockets(labels, n, reachable, area, res, min_m2):
    if n == 0:
        return []
    sizes = np.bincount(labels.ravel(), minlength=n + 1)[1:] * res * res
    reach_label = labels[reachable][0] if reachable.any() else 0
    keep = [k for k in np.flatnonzero(sizes >= min_m2) + 1 if k != reach_label]
    if not keep:
        return []
    centres = ndimage.center_of_mass(np.ones_like(labels), labels, keep)
    return [
        (
            float(sizes[k - 1]),
            (float(area[0] + (ci + 0.5) * res), float(area[1] + (cj + 0.5) * res)),
        )
        for k, (ci, cj) in zip(keep, centres)
    ]


def _spots_reachable(scenario, spots, reachable, shape, res) -> np.ndarray:
    """A spot is reachable when the open space around it (cells not covered by a wall, outer
    walls around the grid) holds reachable floor."""
    if not len(spots):
        return np.zeros(0, bool)
    walls = np.array(scenario.walls, float).reshape(-1, 2, 3)
    space = ~box_cells(scenario.area, walls[:, 0, :2], walls[:, 1, :2], res, shape)
    labels, _ = ndimage.label(space)
    good = np.unique(labels[reachable & space])
    good = good[good > 0]
    cells = [_cell(scenario.area, res, shape, x, y) for x, y, _ in spots]
    idx = np.array(cells).reshape(-1, 2)
    return np.isin(labels[idx[:, 0], idx[:, 1]], good)


def camera_cells(area, lo, hi, reachable, robot: RobotReach) -> tuple[np.ndarray, np.ndarray]:
    """(H,) camera heights and (H, nx, ny) bool: where the robot can hold its camera at each
    height (in the room, clear of boxes by ``camera_radius``, within arm reach of reachable
    floor)."""
    res, r = robot.resolution, robot.camera_radius
    shape = reachable.shape
    heights = np.linspace(robot.min_height, robot.max_height, max(robot.heights, 1))
    if not reachable.any():
        return heights, np.zeros((len(heights), *shape), bool)
    to_floor = ndimage.distance_transform_edt(~reachable) * res
    in_reach = to_floor <= robot.arm_reach
    x = area[0] + (np.arange(shape[0]) + 0.5) * res
    y = area[1] + (np.arange(shape[1]) + 0.5) * res
    inside = ((x >= area[0] + r) & (x <= area[2] - r))[:, None] & (
        (y >= area[1] + r) & (y <= area[3] - r)
    )[None, :]
    out = np.empty((len(heights), *shape), bool)
    for k, z in enumerate(heights):  # a few heights: a loop over levels, not cells
        near_z = (lo[:, 2] - r < z) & (hi[:, 2] + r > z)
        blocked = box_cells(area, lo[near_z, :2] - r, hi[near_z, :2] + r, res, shape)
        out[k] = in_reach & inside & ~blocked
    return heights, out


def segments_blocked(origins: np.ndarray, target: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """(M,) bool: whether the segment from each origin to ``target`` passes through any box
    (slab test, all segments against all boxes at once; touching a face does not block)."""
    if not len(lo):
        return np.zeros(len(origins), bool)
    o = origins[:, None, :]
    d = (target[None, :] - origins)[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo[None] - o) / d
        t2 = (hi[None] - o) / d
    parallel = d == 0
    inside = (o > lo[None]) & (o < hi[None])
    t_near = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    t_far = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    t_min = t_near.max(axis=2)
    t_max = t_far.min(axis=2)
    hit = (t_min < t_max - 1e-9) & (t_max > 1e-9) & (t_min < 1 - 1e-9)
    return hit.any(axis=1)


def _spots_visible(area, lo, hi, spots, reachable, shape, robot: RobotReach):
    n = len(spots)
    visible = np.zeros(n, bool)
    witnesses: list[tuple[float, float, float] | None] = [None] * n
    if not n:
        return visible, witnesses
    heights, cams = camera_cells(area, lo, hi, reachable, robot)
    res = robot.resolution
    step = max(int(round(robot.view_step / res)), 1)
    sub = cams[:, ::step, ::step]
    cell = res * step
    xs = area[0] + (np.arange(shape[0])[::step] + 0.5) * res
    ys = area[1] + (np.arange(shape[1])[::step] + 0.5) * res
    for s, (x, y, z) in enumerate(spots):
        target = np.array([x, y, z + TARGET_HALF_HEIGHT])
        # the candidate cameras in the window of the camera's range around the spot
        i0, i1 = (np.array([x - robot.far, x + robot.far]) - xs[0]) / cell
        j0, j1 = (np.array([y - robot.far, y + robot.far]) - ys[0]) / cell
        i0, j0 = max(int(np.floor(i0)), 0), max(int(np.floor(j0)), 0)
        i1, j1 = int(np.ceil(i1)) + 1, int(np.ceil(j1)) + 1
        k_idx, i_idx, j_idx = np.nonzero(sub[:, i0:i1, j0:j1])
        cand = np.stack([xs[i0 + i_idx], ys[j0 + j_idx], heights[k_idx]], axis=1)
        dist = np.linalg.norm(cand - target, axis=1)
        keep = (dist >= robot.near) & (dist <= robot.far)
        cand, dist = cand[keep], dist[keep]
        if not len(cand):
            continue
        cand = cand[np.argsort(dist, kind="stable")]  # the nearest first: most spots end early
        gap = np.maximum(np.maximum(lo[:, :2] - target[:2], target[:2] - hi[:, :2]), 0.0)
        close = np.hypot(gap[:, 0], gap[:, 1]) <= robot.far
        box_lo, box_hi = lo[close], hi[close]
        for c in range(0, len(cand), CHUNK):
            chunk = cand[c : c + CHUNK]
            clear = np.flatnonzero(~segments_blocked(chunk, target, box_lo, box_hi))
            if len(clear):
                visible[s] = True
                witnesses[s] = tuple(float(v) for v in chunk[clear[0]])
                break
    return visible, witnesses


def problems(scenario: Scenario, report: ReachReport) -> list[tuple[tuple, str]]:
    """The report as (path, problem) pairs, in the world file's terms."""
    out: list[tuple[tuple, str]] = []
    if not report.start_ok:
        return out  # the schema's sanity check already says the start is not free floor
    for m2, (x, y) in report.pockets:
        out.append(
            (
                ("walls",) if scenario.walls else ("furniture",),
                f"{m2:.1f} m^2 of free floor around [{x:.2f}, {y:.2f}] cannot be reached from "
                "the start (a closed room, or a pocket walled in by furniture)",
            )
        )
    for i, spot in enumerate(scenario.spots):
        if not report.spot_reachable[i]:
            out.append(
                (
                    ("spots", i),
                    f"{spot.name!r} cannot be reached: no floor the robot walks to is in the "
                    "space around it (a room without a doorway?)",
                )
            )
        elif not report.spot_visible[i]:
            out.append(
                (
                    ("spots", i),
                    f"{spot.name!r} is seen from no viewpoint the robot can reach (within the "
                    "camera's range, nothing in the way)",
                )
            )
    return out
