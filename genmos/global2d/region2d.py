"""SearchRegion2D: the area as a grid of cells, from a point cloud or an occupancy grid.

From a point cloud the area is sliced by height: points in the obstacle band mark obstacles for
the robot's base, points in the occlusion band mark what blocks a camera's view at eye level.
The floor is assumed wherever no obstacle is seen (depth sensors see little floor far away, and
a missing floor point is not a hole); floor-band points are simply not obstacles. Reachable
cells are a flood fill of the cells farther than the robot's radius from any obstacle, from the
robot's cell. Targets may be in any cell of the area (on a table, under a couch).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import distance_transform_edt, label

FINE = 0.05  # m: reachability is worked out on this finer raster, then read at cell centres


@dataclass
class SearchRegion2D:
    """Cells of ``cell_size`` m from ``origin`` (x, y): masks indexed [ix, iy]."""

    origin: np.ndarray
    cell_size: float
    search: np.ndarray  # where targets may be
    obstacles: np.ndarray  # blocks the robot's base
    occluders: np.ndarray  # blocks the view in the 2D model
    reachable: np.ndarray  # free floor connected to the robot
    # the fine raster reachability was worked out on (its pixels connected to the robot), for
    # shortest paths that squeeze through doors no cell centre lies in; None: use the cells
    fine_reachable: np.ndarray | None = field(default=None, repr=False)
    fine_origin: np.ndarray | None = field(default=None, repr=False)
    fine: float = 0.0

    @property
    def shape(self) -> tuple[int, int]:
        return self.search.shape

    def cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cell indices (N, 2) of world points (N, >=2), and a mask of those inside the grid."""
        xy = np.asarray(xy, dtype=float).reshape(-1, np.shape(xy)[-1])[:, :2]
        idx = np.floor((xy - self.origin) / self.cell_size).astype(np.int64)
        inside = np.all((idx >= 0) & (idx < np.array(self.shape)), axis=1)
        return np.where(inside[:, None], idx, 0), inside

    def centers(self, cells: np.ndarray | None = None) -> np.ndarray:
        """World (x, y) centres of cells (N, 2); all cells in C order if None."""
        if cells is None:
            cells = np.argwhere(np.ones(self.shape, bool))
        return self.origin + (np.asarray(cells) + 0.5) * self.cell_size

    @classmethod
    def from_point_cloud(
        cls,
        points: np.ndarray,
        robot_xy,
        cell_size: float = 0.3,
        area_box=None,
        floor_band=(-0.1, 0.08),
        obstacle_band=(0.1, 1.0),
        occlusion_band=(0.8, 1.3),
        robot_radius: float = 0.25,
    ) -> SearchRegion2D:
        points = np.asarray(points, dtype=float)
        points = (
            points[np.all(np.isfinite(points), axis=1)] if len(points) else points.reshape(0, 3)
        )
        if area_box is not None:
            lo, hi = np.asarray(area_box[0], float), np.asarray(area_box[1], float)
        elif len(points):
            lo, hi = points.min(axis=0), points.max(axis=0)
        else:
            raise ValueError(
                "point cloud: empty, and no area_box given: cannot tell where the area is"
            )
        shape = np.maximum(np.ceil((hi[:2] - lo[:2]) / cell_size - 1e-9).astype(int), 1)
        origin = lo[:2].copy()

        extent = (
            shape * cell_size
        )  # the cells may reach past hi; points on hi belong to the last cell

        def mark(band, cell, pad=0):
            """Cells (of side ``cell``) holding points of ``band``, with ``pad`` extra cells around."""
            sel = (
                points[(points[:, 2] >= band[0]) & (points[:, 2] <= band[1])]
                if len(points)
                else points
            )
            n = np.maximum(np.ceil(extent / cell - 1e-9).astype(int), 1)
            grid = np.zeros(tuple(n + 2 * pad), dtype=bool)
            if len(sel):
                xy = sel[:, :2]
                idx = np.floor((xy - origin) / cell).astype(np.int64)
                if pad == 0:  # points on the area's faces fall in its edge cells
                    on_edge = (xy >= origin) & (xy <= np.maximum(hi[:2], origin + extent))
                    idx = np.where(on_edge, np.clip(idx, 0, n - 1), idx)
                idx = idx + pad
                ok = np.all((idx >= 0) & (idx < n + 2 * pad), axis=1)
                grid[tuple(idx[ok].T)] = True
            return grid

        floor, obstacles, occluders = (
            mark(floor_band, cell_size),
            mark(obstacle_band, cell_size),
            mark(occlusion_band, cell_size),
        )
        # the fine raster reaches robot_radius past the area, so that obstacles on or just
        # outside its edge keep the robot away too; the robot itself stays inside
        pad = int(np.ceil(robot_radius / FINE)) + 1
        fine_obst = mark(obstacle_band, FINE, pad)
        fine_floor = np.pad(
            np.ones(mark(floor_band, FINE).shape, bool), pad
        )  # floor assumed (see module)
        return cls._finish(
            origin,
            cell_size,
            np.ones(floor.shape, bool),
            obstacles,
            occluders,
            robot_xy,
            robot_radius,
            fine_floor,
            fine_obst,
            FINE,
            origin - pad * FINE,
        )

    @classmethod
    def from_occupancy_grid(
        cls,
        obstacles: np.ndarray,
        origin,
        cell_size: float,
        robot_xy,
        occluders: np.ndarray | None = None,
        robot_radius: float = 0.25,
    ) -> SearchRegion2D:
        obstacles = np.asarray(obstacles, dtype=bool)
        if obstacles.ndim != 2:
            raise ValueError(f"occupancy grid: expected a 2D array, got shape {obstacles.shape}")
        occ = obstacles if occluders is None else np.asarray(occluders, dtype=bool)
        return cls._finish(
            np.asarray(origin, float)[:2],
            cell_size,
            np.ones_like(obstacles),
            obstacles,
            occ,
            robot_xy,
            robot_radius,
            np.ones_like(obstacles),
            obstacles,
            cell_size,
        )

    @classmethod
    def _finish(
        cls,
        origin,
        cell_size,
        search,
        obstacles,
        occluders,
        robot_xy,
        robot_radius,
        fine_floor,
        fine_obst,
        fine,
        fine_origin=None,
    ):
        """Reachable cells: centres farther than ``robot_radius`` from any obstacle, on floor,
        connected to the robot (all on the fine raster, whose corner is ``fine_origin``)."""
        origin = np.asarray(origin, float)
        fine_origin = origin if fine_origin is None else np.asarray(fine_origin, float)
        clearance = (
            distance_transform_edt(~fine_obst) * fine
            if fine_obst.any()
            else np.full(fine_obst.shape, np.inf)
        )
        free_fine = fine_floor & (clearance > robot_radius)
        if not free_fine.any():
            raise ValueError(
                "the area has no free floor for the robot (check floor_band/obstacle_band/robot_radius)"
            )
        labels, _ = label(free_fine)
        start = np.floor((np.asarray(robot_xy, float)[:2] - fine_origin) / fine).astype(int)
        inside = np.all((start >= 0) & (start < free_fine.shape))
        if not inside or not free_fine[tuple(start)]:  # start from the nearest free pixel
            pix = np.argwhere(free_fine)
            start = pix[
                np.argmin(
                    np.linalg.norm(
                        (pix + 0.5) * fine + fine_origin - np.asarray(robot_xy, float)[:2], axis=1
                    )
                )
            ]
        component = labels == labels[tuple(start)]
        region = cls(origin, cell_size, search, obstacles, occluders, np.zeros(search.shape, bool))
        centers = np.floor((region.centers() - fine_origin) / fine).astype(int)
        centers = np.minimum(centers, np.array(component.shape) - 1)
        region.reachable = component[centers[:, 0], centers[:, 1]].reshape(search.shape)
        region.fine_reachable, region.fine_origin, region.fine = component, fine_origin, float(fine)
        return region

    def fine_pixel(self, xy: np.ndarray) -> np.ndarray:
        """Fine-raster pixel (N, 2) of world points (N, >=2), clipped into the raster."""
        xy = np.asarray(xy, dtype=float).reshape(-1, np.shape(xy)[-1])[:, :2]
        pix = np.floor((xy - self.fine_origin) / self.fine).astype(np.int64)
        return np.clip(pix, 0, np.array(self.fine_reachable.shape) - 1)
