"""ViewSet2D: the global views (8 headings per graph node, at one or more tilts) and what each sees.

The 2D twin of :mod:`genmos.local3d.views`, with the same attributes, so the same planning
tables (:class:`genmos.planning.pomdp.Tables`) serve both levels. It also holds, per node, the
cells a local 3D search from there would cover (``local_rows``): what Stay can find.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from genmos.geometry import Pose, yaw_pitch_pose
from genmos.global2d.fov2d import fan_visible
from genmos.global2d.graph2d import TopoGraph
from genmos.global2d.region2d import SearchRegion2D

YAWS = tuple(np.radians(np.arange(0, 360, 45)))
DIRECTIONS_PER_NODE = len(YAWS)


@dataclass
class ViewSet2D:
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

    @property
    def current(self) -> int:
        return len(self.poses) - 1

    @cached_property
    def seen_by_nodes(self) -> np.ndarray:
        """Bool over the cells: seen by some node view (the current view left out)."""
        return self.visible[:-1].any(axis=0)


def local_box_cells(region: SearchRegion2D, center_xy, extent: float) -> np.ndarray:
    """Cells whose centre lies in the square of side ``extent`` around ``center_xy``."""
    c = region.centers().reshape(region.shape + (2,))
    return np.all(np.abs(c - np.asarray(center_xy, float)[:2]) <= extent / 2, axis=2)


def local_box_center(center_xy, extent: float, area_lo=None, area_hi=None) -> np.ndarray:
    """Centre (x, y) of the square local box of side ``extent`` that a Stay at ``center_xy``
    searches: shifted inside the area (``area_lo``..``area_hi``), so that none of the box is
    wasted beyond the area's walls (centred on the area if the area is smaller than the box)."""
    c = np.asarray(center_xy, float)[:2].copy()
    if area_lo is None or area_hi is None:
        return c
    lo, hi = np.asarray(area_lo, float)[:2], np.asarray(area_hi, float)[:2]
    half = extent / 2
    inner_lo, inner_hi = lo + half, hi - half
    small = inner_lo > inner_hi
    c = np.clip(c, np.minimum(inner_lo, inner_hi), np.maximum(inner_lo, inner_hi))
    c[small] = ((lo + hi) / 2)[small]
    return c


def best_box_center(
    robot_xy,
    extent: float,
    region: SearchRegion2D,
    mass: np.ndarray,
    area_lo=None,
    area_hi=None,
    margin: float = 0.3,
) -> np.ndarray:
    """Centre (x, y) of the local box a Stay at ``robot_xy`` searches: of the boxes of side
    ``extent`` inside the area that hold the robot (at least ``margin`` from their edges), the
    one with the most 2D ``mass`` (ties: the one centred nearest the robot). A box centred on
    the robot would waste half of itself beyond a wall, or miss the corner next to it."""
    robot = np.asarray(robot_xy, float)[:2]
    reach = max(extent / 2 - margin, 0.0)
    step = region.cell_size
    offsets = np.arange(-reach, reach + 1e-9, step)
    offsets = np.unique(np.concatenate([offsets, -offsets, [0.0]]))
    cand = robot + np.stack(np.meshgrid(offsets, offsets, indexing="ij"), -1).reshape(-1, 2)
    cand = np.array([local_box_center(c, extent, area_lo, area_hi) for c in cand])
    centers = region.centers()
    inside = np.all(np.abs(centers[None, :, :] - cand[:, None, :]) <= extent / 2, axis=2)
    held = inside.astype(float) @ np.asarray(mass, float).ravel()
    dist = np.linalg.norm(cand - robot, axis=1)
    best = np.lexsort((dist, -np.round(held, 12)))[0]
    return cand[best]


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
) -> ViewSet2D:
    """Views (8 headings per node at each ``pitch``, pitch-major, and the current pose) with
    their fan rows, and per node the cells a Stay there searches: within ``local_extent`` of the centre of its local box (of side
    ``box_extent``, shifted inside ``area``, see :func:`local_box_center`; or given per node
    in ``box_centers``)."""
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
    fwd = current_pose.rotation[:, 2]
    yaw_now = float(np.arctan2(fwd[1], fwd[0]))
    poses.append(current_pose)
    yaws.append(yaw_now)
    node_of.append(graph.nearest(current_pose.position))
    dirs.append([np.cos(yaw_now), np.sin(yaw_now)])
    rows_v.append(fan_visible(region, current_pose.position, yaw_now, fov_deg, far, near).ravel())
    visible = np.array(rows_v)
    centers = region.centers()
    dirs = np.array(dirs)
    d = DIRECTIONS_PER_NODE * len(pitches)
    best = np.zeros((len(graph), centers.shape[0]), dtype=np.int32)
    local = np.zeros((len(graph), centers.shape[0]), dtype=bool)
    for n, p in enumerate(graph.positions):
        u = centers - p
        u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-9)
        best[n] = n * d + np.argmax(
            dirs[n * d : (n + 1) * d] @ u.T + 2.0 * visible[n * d : (n + 1) * d], axis=0
        )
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
        [bytes(r.astype(np.uint8)) for r in visible],
        best,
        local,
        [bytes(r.astype(np.uint8)) for r in local],
        region.shape,
    )
