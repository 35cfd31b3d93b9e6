"""KnownFloor: what an exploring robot knows of the floor, and the search region it allows.

In explore mode nothing is known beforehand but the area's bounds: the obstacles and occluders
are those of the point clouds the robot's frames bring, and the base may go only over floor it
has seen (the cells of its 2D fields of view) or stood on, clear of the obstacles seen so far
and connected to where it stands. The region of record keeps the whole area's grid (every cell
of the bounds may hold a target, seen or not); only its masks follow what is known.

Both global searches use it: frontier exploration (:class:`~genmos.global2d.frontier.
FrontierSearch`) and the hierarchical POUCT search (:class:`~genmos.global2d.hierarchy.
HierarchicalSearch`), each calling :meth:`KnownFloor.region` when its frames changed what is
known (:attr:`KnownFloor.dirty`).
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import label

from genmos.geometry import Pose
from genmos.global2d.config import HierarchicalConfig
from genmos.global2d.region2d import SearchRegion2D

KEEP_VOXEL = 0.05  # m: known points are kept once per voxel of this side
_EIGHT = np.ones((3, 3), bool)


def near_cells(region: SearchRegion2D, points: np.ndarray, radius: float) -> np.ndarray:
    """Bool mask of the cells whose centres lie within ``radius`` of any of ``points`` (K, 2)."""
    points = np.asarray(points, float).reshape(-1, 2)
    if not len(points):
        return np.zeros(region.shape, bool)
    c = region.centers().reshape(*region.shape, 1, 2)
    d2 = ((c - points[None, None]) ** 2).sum(axis=-1)
    return (d2 <= radius**2).any(axis=-1)


def area_bounds(config: HierarchicalConfig, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The area [lo, hi] of a global search: ``config.area_box``, else the bounds of
    ``points``; ValueError naming area_box when there is neither."""
    if config.area_box is not None:
        return np.asarray(config.area_box[0], float), np.asarray(config.area_box[1], float)
    if len(points):
        return points.min(axis=0), points.max(axis=0)
    raise ValueError("area_box: needed when no point cloud of the area is given")


def region_from_points(
    config: HierarchicalConfig, points: np.ndarray, robot_xy, area
) -> SearchRegion2D:
    """The search region of ``points`` over the ``area`` box, with ``config``'s bands."""
    c = config
    return SearchRegion2D.from_point_cloud(
        points,
        robot_xy,
        c.cell_size,
        area,
        c.floor_band,
        c.obstacle_band,
        c.occlusion_band,
        c.robot_radius,
    )


class KnownFloor:
    """The known points (once per :data:`KEEP_VOXEL`, heights within ``keep``), the occluder
    cells they show and the cells the robot stood on, over ``grid``'s cells.

    Args:
        config: the hierarchical configuration (bands, cell size, robot radius).
        area: the area box (lo, hi); its grid is the region's.
        grid: a region over the area (its shape, origin and cell size are used).
        keep: (low, high) heights of the points kept (default: the obstacle and occlusion
            bands, all the 2D region needs; a search with a 3D map keeps the area's heights).
    """

    def __init__(self, config: HierarchicalConfig, area, grid: SearchRegion2D, keep=None):
        self.config = config
        self.area = (np.asarray(area[0], float), np.asarray(area[1], float))
        self.grid = grid
        if keep is None:
            keep = (
                min(config.obstacle_band[0], config.occlusion_band[0]),
                max(config.obstacle_band[1], config.occlusion_band[1]),
            )
        self.keep = (float(keep[0]), float(keep[1]))
        self._keys = np.zeros(0, np.int64)  # sorted voxel keys of the known points
        self._points: np.ndarray | None = np.zeros((0, 3))
        self.occluders = np.zeros(grid.shape, bool)
        self.stood = np.zeros(grid.shape, bool)
        self.dirty = False

    @property
    def points(self) -> np.ndarray:
        """The known points (N, 3): one per known voxel, at its lattice point."""
        if self._points is None:
            self._points = self._decode(self._keys)
        return self._points

    # voxel keys: 21 bits an axis around the area's low corner (a 100 km lattice at 0.05 m)
    def _encode(self, points: np.ndarray) -> np.ndarray:
        idx = np.round((points - self.area[0]) / KEEP_VOXEL).astype(np.int64) + (1 << 20)
        idx = np.clip(idx, 0, (1 << 21) - 1)
        return (idx[:, 0] << 42) | (idx[:, 1] << 21) | idx[:, 2]

    def _decode(self, keys: np.ndarray) -> np.ndarray:
        m = (1 << 21) - 1
        idx = np.stack([keys >> 42, (keys >> 21) & m, keys & m], axis=1) - (1 << 20)
        return idx * KEEP_VOXEL + self.area[0]

    def add_points(self, points) -> np.ndarray:
        """Fold an observed point cloud (N, 3) in; returns the points of it that were new (in
        voxels not known before, heights within ``keep``)."""
        points = np.asarray(points, float).reshape(-1, 3)
        points = points[np.all(np.isfinite(points), axis=1)]
        points = points[(points[:, 2] >= self.keep[0]) & (points[:, 2] <= self.keep[1])]
        if not len(points):
            return points
        keys, first = np.unique(self._encode(points), return_index=True)
        pos = np.minimum(np.searchsorted(self._keys, keys), max(len(self._keys) - 1, 0))
        known = self._keys[pos] == keys if len(self._keys) else np.zeros(len(keys), bool)
        new = keys[~known]
        if not len(new):
            return points[:0]
        self._keys = np.union1d(self._keys, new)
        self._points = None
        fresh = points[first[~known]]
        occl = self.config.occlusion_band
        self.occluders |= self.cells_of(fresh[(fresh[:, 2] >= occl[0]) & (fresh[:, 2] <= occl[1])])
        self.dirty = True
        return fresh

    def cells_of(self, points: np.ndarray) -> np.ndarray:
        """Bool mask of the cells holding ``points`` (N, 3); points up to a cell outside the
        area (a wall's far face) fall in its edge cells."""
        g = self.grid
        out = np.zeros(g.shape, bool)
        if len(points):
            idx = np.floor((points[:, :2] - g.origin) / g.cell_size).astype(np.int64)
            n = np.array(g.shape)
            ok = np.all((idx >= -1) & (idx <= n), axis=1)
            idx = np.clip(idx[ok], 0, n - 1)
            out[tuple(idx.T)] = True
        return out

    def stand(self, pose: Pose) -> None:
        """The robot's footprint is free floor: the cells within one and a half cells of where
        it stands."""
        foot = near_cells(self.grid, pose.position[None, :2], 1.5 * self.config.cell_size)
        if (foot & ~self.stood).any():
            self.stood |= foot
            self.dirty = True

    def region(self, seen: np.ndarray, robot_xy) -> SearchRegion2D:
        """The known region: reachability from the points known (obstacles inflated by the
        robot's radius, as with a prior map), kept to the floor the robot has ``seen`` or stood
        on and connected to where it is (``robot_xy``); its occluders are every cell a known
        point blocks. Clears :attr:`dirty`."""
        region = region_from_points(self.config, self.points, robot_xy, self.area)
        known = (seen | self.stood) & region.reachable
        labels, _ = label(known, structure=_EIGHT)
        cell, inside = region.cell_of(np.asarray(robot_xy, float)[None])
        at = labels[tuple(cell[0])] if inside[0] else 0
        if at == 0 and known.any():  # standing just off the known floor: its nearest piece
            cells = np.argwhere(known)
            near = cells[np.argmin(np.linalg.norm(region.centers(cells) - robot_xy[:2], axis=1))]
            at = labels[tuple(near)]
        region.reachable = labels == at if at else known
        region.occluders = region.occluders | self.occluders
        self.dirty = False
        return region
