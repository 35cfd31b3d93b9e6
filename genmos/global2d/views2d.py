"""ViewSet2D: the global views (8 headings per graph node, at one or more tilts) and what each sees.

The 2D twin of :mod:`genmos.local3d.views`, with the same attributes, so the same planning
tables (:class:`genmos.planning.pomdp.Tables`) serve both levels. It also holds, per node, the
cells a local 3D search from there would cover (``local_rows``): what Stay can find.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from genmos.geometry import Pose, yaw_pitch_pose
from genmos.global2d.fov2d import fan_visible
from genmos.global2d.graph2d import TopoGraph
from genmos.global2d.region2d import SearchRegion2D
from genmos.planning.protocols import ViewTable

YAWS = tuple(np.radians(np.arange(0, 360, 45)))
DIRECTIONS_PER_NODE = len(YAWS)


@dataclass
class ViewSet2D(ViewTable):
    poses: list[Pose]
    yaws: np.ndarray
    node_of: np.ndarray
    directions: np.ndarray
    visible: np.ndarray  # (V, n_cells) bool
    rows: list[bytes]
    best_view: np.ndarray  # (K, n_cells)
    local: np.ndarray  # (K, n_cells) bool
    local_rows: list[bytes]
    shape: tuple[int, int]
    find_rows: list[bytes] | None = None  # None: Find counts what ``rows`` shows
    level: int = 0  # the beliefs are read at their one level (planning.protocols.Views)

    def flat_index(self, cells: np.ndarray) -> np.ndarray:
        """Flat cell index of (N, 2) cells."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        return cells[:, 0] * self.shape[1] + cells[:, 1]


def local_box_cells(region: SearchRegion2D, center_xy, extent: float) -> np.ndarray:
    """Cells whose centre lies in the square of side ``extent`` around ``center_xy``."""
    c = region.centers().reshape(region.shape + (2,))
    return np.all(np.abs(c - np.asarray(center_xy, float)[:2]) <= extent / 2, axis=2)


def local_box_center(center_xy, extent: float, area_lo=None, area_hi=None) -> np.ndarray:
    """Centre (x, y) of the square local box of side ``extent`` that a Stay at ``center_xy``
    searches: shifted inside the area (``area_lo``..``area_hi``), so that none of the box is
    wasted beyond the area's walls (centred on the area if the area is smaller than the box).
    ``center_xy`` may also be (N, 2) centres: (N, 2) box centres."""
    c = np.array(center_xy, float)
    one = c.ndim == 1
    c = c.reshape(-1, c.shape[-1])[:, :2].copy()
    if area_lo is not None and area_hi is not None:
        lo, hi = np.asarray(area_lo, float)[:2], np.asarray(area_hi, float)[:2]
        half = extent / 2
        inner_lo, inner_hi = lo + half, hi - half
        small = inner_lo > inner_hi
        c = np.clip(c, np.minimum(inner_lo, inner_hi), np.maximum(inner_lo, inner_hi))
        c[:, small] = ((lo + hi) / 2)[small]
    return c[0] if one else c


class BoxMass:
    """The 2D ``mass`` held by square boxes of side ``extent``, for any number of box centres,
    from one summed-area table (integral image) of the mass: a box's cells (those whose centre
    lies within ``extent / 2`` of its centre on both axes, as :func:`local_box_cells`) are a
    rectangle of cells, so its mass is four reads of the table, whatever the box's size."""

    def __init__(self, region: SearchRegion2D, mass: np.ndarray, extent: float):
        self.extent = float(extent)
        m = np.asarray(mass, float).reshape(region.shape)
        self.table = np.zeros((m.shape[0] + 1, m.shape[1] + 1))
        self.table[1:, 1:] = m.cumsum(axis=0).cumsum(axis=1)
        # the cell centres along each axis, computed as region.centers() computes them
        c = region.centers(np.stack([np.arange(max(region.shape))] * 2, axis=1))
        self._axes = [c[: region.shape[a], a] for a in (0, 1)]

    def _span(self, centers: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
        """Per box, the first and one-past-last cell along ``axis`` inside it (empty: lo == hi)."""
        inside = np.abs(self._axes[axis][None, :] - centers[:, axis, None]) <= self.extent / 2
        lo = np.argmax(inside, axis=1)
        hi = inside.shape[1] - np.argmax(inside[:, ::-1], axis=1)
        empty = ~inside.any(axis=1)
        lo[empty] = hi[empty] = 0
        return lo, hi

    def held(self, centers) -> np.ndarray:
        """Mass (N,) held by the boxes centred at ``centers`` (N, 2)."""
        centers = np.asarray(centers, float).reshape(-1, 2)
        (x0, x1), (y0, y1) = self._span(centers, 0), self._span(centers, 1)
        t = self.table
        return t[x1, y1] - t[x0, y1] - t[x1, y0] + t[x0, y0]


def best_box_center(
    robot_xy,
    extent: float,
    region: SearchRegion2D,
    mass: np.ndarray,
    area_lo=None,
    area_hi=None,
    margin: float = 0.3,
    box_mass: BoxMass | None = None,
) -> np.ndarray:
    """Centre (x, y) of the local box a Stay at ``robot_xy`` searches: of the boxes of side
    ``extent`` inside the area that hold the robot (at least ``margin`` from their edges), the
    one with the most 2D ``mass`` (ties: the one centred nearest the robot). A box centred on
    the robot would waste half of itself beyond a wall, or miss the corner next to it.
    ``box_mass``: the :class:`BoxMass` of this ``mass`` and ``extent``, to share between calls."""
    robot = np.asarray(robot_xy, float)[:2]
    reach = max(extent / 2 - margin, 0.0)
    step = region.cell_size
    offsets = np.arange(-reach, reach + 1e-9, step)
    offsets = np.unique(np.concatenate([offsets, -offsets, [0.0]]))
    cand = robot + np.stack(np.meshgrid(offsets, offsets, indexing="ij"), -1).reshape(-1, 2)
    cand = local_box_center(cand, extent, area_lo, area_hi)
    if box_mass is None:
        box_mass = BoxMass(region, mass, extent)
    held = box_mass.held(cand)
    dist = np.linalg.norm(cand - robot, axis=1)
    best = np.lexsort((dist, -np.round(held, 12)))[0]
    return cand[best]


def _inner_spans(axis_centers: np.ndarray, centers: np.ndarray, half: float):
    """Per box centre (N,), the first and one-past-last cell (of cells centred at
    ``axis_centers`` along one axis) within ``half`` of it (empty: lo == hi)."""
    inside = np.abs(axis_centers[None, :] - centers[:, None]) <= half + 1e-9
    lo = np.argmax(inside, axis=1)
    hi = inside.shape[1] - np.argmax(inside[:, ::-1], axis=1)
    empty = ~inside.any(axis=1)
    lo[empty] = hi[empty] = 0
    return lo, hi


@dataclass(frozen=True)
class ReachBox:
    """A Stay's box placed within reach (:func:`reach_box_center`): its ``center`` (x, y), the
    reachable ``entry`` cell inside it nearest the robot by path, and that path's ``length``."""

    center: np.ndarray
    entry: tuple[int, int]
    length: float


def reach_box_center(
    dist: np.ndarray,
    extent: float,
    region: SearchRegion2D,
    box_mass: BoxMass,
    reach: float,
    area_lo=None,
    area_hi=None,
    margin: float = 0.3,
) -> ReachBox | None:
    """The box a Stay may go to: of the boxes of side ``extent`` inside the area (centred over
    the cells, shifted inside as :func:`local_box_center`), the one with the most mass of
    ``box_mass`` among those with a reachable cell at least ``margin`` inside their edges whose
    path length from the robot, ``dist`` ([ix, iy] m along the floor; inf: unreachable), is at
    most ``reach`` (ties: the shortest path, then the first centre). None: no box is in reach.

    A hard bound on the path rather than mass discounted by travel time: the global planner
    already weighs time (its discount per second); the bound only says how far a Stay may take
    the robot before its search starts, so a Stay stays what the planner's model prices (a
    local search of ``stay_cost`` seconds plus at most ``reach`` metres of travel)."""
    dist = np.asarray(dist, float).reshape(region.shape)
    cand = local_box_center(region.centers(), extent, area_lo, area_hi)
    cand = np.unique(np.round(cand, 9), axis=0)
    axes = region.centers(np.stack([np.arange(max(region.shape))] * 2, axis=1))
    half = max(extent / 2 - margin, 0.0)
    (x0, x1), (y0, y1) = (
        _inner_spans(axes[: region.shape[a], a], cand[:, a], half) for a in (0, 1)
    )
    held = np.round(box_mass.held(cand), 12)
    best: ReachBox | None = None
    best_key = None
    for k in np.lexsort((np.arange(len(cand)), -held)):
        if best_key is not None and held[k] < best_key[0]:
            break  # the rest hold less than the best in reach
        sub = dist[x0[k] : x1[k], y0[k] : y1[k]]
        if sub.size == 0:
            continue
        flat = int(np.argmin(sub))
        length = float(sub.flat[flat])
        if not length <= reach:
            continue
        key = (held[k], -length)
        if best_key is None or key > best_key:
            i, j = np.unravel_index(flat, sub.shape)
            best = ReachBox(cand[k], (int(x0[k] + i), int(y0[k] + j)), length)
            best_key = key
    return best


@dataclass
class NodeViews2D:
    """The part of a :class:`ViewSet2D` that depends on the graph alone (not on the robot's
    pose or the belief): the node views' poses, fans and, per node and cell, the view that
    best looks at the cell. Worked out once per graph (:func:`node_views_2d`)."""

    graph: TopoGraph
    poses: list[Pose]
    yaws: list[float]
    node_of: list[int]
    dirs: list[list[float]]
    visible: np.ndarray  # (V - 1, n_cells) bool
    rows: list[bytes]
    best_view: np.ndarray  # (K, n_cells)


def node_views_2d(
    graph: TopoGraph,
    region: SearchRegion2D,
    fov_deg: float,
    far: float,
    near: float,
    camera_height: float,
    pitch: float | tuple[float, ...],
) -> NodeViews2D:
    """The node views (8 headings per node at each ``pitch``, pitch-major) and their fans."""
    pitches = tuple(float(x) for x in np.atleast_1d(pitch))
    poses, yaws, node_of, dirs, rows_v = [], [], [], [], []
    for n, p in enumerate(graph.positions):
        fans = [fan_visible(region, p, yaw, fov_deg, far, near).ravel() for yaw in YAWS]
        for tilt in pitches:
            for yaw, fan in zip(YAWS, fans):
                poses.append(yaw_pitch_pose([p[0], p[1], camera_height], yaw, tilt))
                yaws.append(yaw)
                node_of.append(n)
                dirs.append([np.cos(yaw), np.sin(yaw)])
                rows_v.append(fan)
    visible = np.array(rows_v).reshape(len(rows_v), -1)
    centers = region.centers()
    d = DIRECTIONS_PER_NODE * len(pitches)
    node_dirs = np.array(dirs).reshape(-1, 2)
    best = np.zeros((len(graph), centers.shape[0]), dtype=np.int32)
    for n, p in enumerate(graph.positions):
        u = centers - p
        u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-9)
        best[n] = n * d + np.argmax(
            node_dirs[n * d : (n + 1) * d] @ u.T + 2.0 * visible[n * d : (n + 1) * d], axis=0
        )
    rows = [bytes(r.astype(np.uint8)) for r in visible]
    return NodeViews2D(graph, poses, yaws, node_of, dirs, visible, rows, best)


def build_views_2d(
    graph: TopoGraph,
    region: SearchRegion2D,
    current_pose: Pose,
    fov_deg: float,
    far: float,
    near: float,
    camera_height: float,
    pitch: float | tuple[float, ...],
    local_extent: float,
    box_extent: float | None = None,
    area: tuple | None = None,
    box_centers: np.ndarray | None = None,
    nodes: NodeViews2D | None = None,
) -> ViewSet2D:
    """Views (8 headings per node at each ``pitch``, pitch-major, and the current pose) with
    their fan rows, and per node the cells a Stay there searches: within ``local_extent`` of
    the centre of its local box (of side ``box_extent``, shifted inside ``area``, see
    :func:`local_box_center`; or given per node in ``box_centers``). ``nodes``: the graph's
    :func:`node_views_2d` with the same camera, kept from an earlier call."""
    if nodes is None or nodes.graph is not graph:
        nodes = node_views_2d(graph, region, fov_deg, far, near, camera_height, pitch)
    fwd = current_pose.rotation[:, 2]
    yaw_now = float(np.arctan2(fwd[1], fwd[0]))
    poses = [*nodes.poses, current_pose]
    yaws = [*nodes.yaws, yaw_now]
    node_of = [*nodes.node_of, graph.nearest(current_pose.position)]
    dirs = np.array([*nodes.dirs, [np.cos(yaw_now), np.sin(yaw_now)]])
    now = fan_visible(region, current_pose.position, yaw_now, fov_deg, far, near).ravel()
    visible = np.vstack([nodes.visible, now[None]])
    centers = region.centers()
    best = nodes.best_view
    local = np.zeros((len(graph), centers.shape[0]), dtype=bool)
    for n, p in enumerate(graph.positions):
        if box_centers is not None:
            box_c = box_centers[n]
        else:
            box_c = local_box_center(p, box_extent or local_extent, *(area or (None, None)))
        local[n] = local_box_cells(region, box_c, local_extent).ravel()
    return ViewSet2D(
        poses,
        np.array(yaws),
        np.array(node_of),
        dirs,
        visible,
        [*nodes.rows, bytes(now.astype(np.uint8))],
        best,
        local,
        [bytes(r.astype(np.uint8)) for r in local],
        region.shape,
    )
