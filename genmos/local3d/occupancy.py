"""OccupancyOctree: which voxels of a VoxelGrid hold obstacles, built from point clouds.

Like OctoMap, but with only what search needs: a voxel is occupied (1) or free (0), it is kept on
the same :class:`~genmos.local3d.octree.LinearOctree` as the belief (a node's value is its number
of occupied ground voxels, so "occupied at level l" means value > 0), and new clouds add to it.
It serves occlusion (:mod:`genmos.local3d.visibility`), the occupancy prior, the view graph
(collision checks) and, through :meth:`OccupancyOctree.project_2d`, the 2D obstacle grid.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from scipy import ndimage

from genmos.local3d.grid import VoxelGrid
from genmos.local3d.octree import LinearOctree


class PointCloudError(ValueError):
    """A point cloud that cannot be used, with the reason and the fix."""


def load_points(cloud) -> np.ndarray:
    """An (N, 3) float64 array from an array, an open3d PointCloud, or a .pcd/.ply/.xyz path.

    Non-finite points are dropped. Raises :class:`PointCloudError` for a wrong shape or a
    missing or unreadable file.
    """
    if isinstance(cloud, str | os.PathLike):
        path = Path(cloud)
        if not path.is_file():
            raise PointCloudError(f"point cloud file {str(path)!r} does not exist")
        if path.suffix.lower() == ".npy":
            cloud = np.load(path)
        else:
            import open3d as o3d  # heavy: imported only when a file is read

            pcd = o3d.io.read_point_cloud(str(path))
            cloud = np.asarray(pcd.points)
            if cloud.size == 0 and path.stat().st_size > 0:
                raise PointCloudError(
                    f"open3d read no points from {str(path)!r}: is it a .pcd/.ply file?"
                )
    elif hasattr(cloud, "points") and not isinstance(cloud, np.ndarray):
        cloud = np.asarray(cloud.points)
    points = np.asarray(cloud, dtype=np.float64)
    if points.size == 0:
        return np.zeros((0, 3))
    if points.ndim != 2 or points.shape[1] < 3:
        raise PointCloudError(f"point cloud must have shape (N, 3), got {points.shape}")
    points = points[:, :3]
    return points[np.all(np.isfinite(points), axis=1)]


def dilate_ball(occ: np.ndarray, r: int) -> np.ndarray:
    """``occ`` dilated by a ball of ``r`` voxels: True where an occupied voxel centre lies within
    distance ``r`` (in voxels).

    Small balls are applied as a structuring element; from radius 3 on, a Euclidean distance
    transform does the same at a cost that does not grow with the radius.
    """
    if r <= 0 or not occ.any():
        return occ.copy()
    if r <= 2:
        ball = np.linalg.norm(np.mgrid[-r : r + 1, -r : r + 1, -r : r + 1], axis=0) <= r + 1e-9
        return ndimage.binary_dilation(occ, structure=ball)
    return ndimage.distance_transform_edt(~occ) <= r + 1e-9


class OccupancyOctree:
    """Occupied ground voxels of ``grid``; :meth:`add_points` updates it incrementally."""

    def __init__(self, grid: VoxelGrid):
        self.grid = grid
        self.tree = LinearOctree(grid.size, -np.inf)
        self._dense: dict[int, np.ndarray] = {}
        self._inflated: dict[int, np.ndarray] = {}
        self.version = 0  # bumped on every change, so callers can cache what they derive

    def add_points(self, cloud, *, min_points: int = 1) -> int:
        """Mark the voxels hit by ``cloud`` occupied; points outside the grid are cropped.

        Args:
            cloud: (N, 3) array, open3d PointCloud, or a .pcd/.ply/.npy path (world frame, m).
            min_points: a voxel needs this many points to count as occupied (filters specks).

        Returns:
            The number of ground voxels that became occupied. An empty cloud (or one with no
            finite point inside the grid) changes nothing and returns 0.
        """
        if not (isinstance(min_points, int | np.integer) and min_points >= 1):
            raise ValueError(f"min_points: expected an integer >= 1, got {min_points!r}")
        points = load_points(cloud)
        coords, inside = self.grid.to_voxel(points)
        coords = coords[inside]
        if len(coords) == 0:
            return 0
        codes = self.tree.node_codes(0, coords)
        codes, counts = np.unique(codes, return_counts=True)
        codes = codes[counts >= min_points]
        new = codes[self.tree.log_mass(0, codes) == -np.inf]
        if new.size:
            self.tree.assign_log(0, new, 0.0)
            self._changed()
        return int(new.size)

    def add_voxels(self, coords: np.ndarray, level: int = 0) -> None:
        """Mark whole voxels (N, 3) at ``level`` occupied (for hand-made scenes and tests)."""
        coords = np.asarray(coords, dtype=np.int64).reshape(-1, 3)
        if len(coords):
            self.tree.assign_log(level, self.tree.node_codes(level, coords), 0.0)
            self._changed()

    def _changed(self) -> None:
        self._dense.clear()
        self._inflated.clear()
        self.version += 1

    def inflated(self, radius: float) -> np.ndarray:
        """Ground voxels [x, y, z] within ``radius`` m of an occupied one (cached per change).

        The radius is rounded up to whole voxels; a voxel counts when the distance between the
        voxel centres is at most that many voxels. The result is read-only.
        """
        if not (np.isfinite(radius) and radius >= 0):
            raise ValueError(f"inflation radius: expected a finite value >= 0 m, got {radius!r}")
        r = int(np.ceil(radius / self.grid.resolution))
        if r not in self._inflated:
            grid = dilate_ball(self.dense(0), r)
            grid.flags.writeable = False
            self._inflated[r] = grid
        return self._inflated[r]

    def is_occupied(self, coords: np.ndarray, level: int = 0) -> np.ndarray:
        """Whether each node (N, 3) at ``level`` contains an occupied ground voxel."""
        coords = np.asarray(coords, dtype=np.int64).reshape(-1, 3)
        return self.tree.log_mass(level, self.tree.node_codes(level, coords)) > -np.inf

    def occupied_points(self, points: np.ndarray) -> np.ndarray:
        """Whether world points fall in occupied ground voxels (False outside the grid)."""
        coords, inside = self.grid.to_voxel(points)
        out = np.zeros(len(coords), dtype=bool)
        out[inside] = self.dense(0)[tuple(coords[inside].T)]
        return out

    def dense(self, level: int = 0) -> np.ndarray:
        """Occupancy of every node at ``level`` as a bool array indexed [x, y, z] (cached)."""
        if level not in self._dense:
            if level == 0:
                grid = self.tree.dense_log_density() > -np.inf
            else:
                fine = self.dense(0)
                s, k = self.grid.side(level), 1 << level
                grid = fine.reshape(s, k, s, k, s, k).any(axis=(1, 3, 5))
            grid.flags.writeable = False
            self._dense[level] = grid
        return self._dense[level]

    def count(self, level: int = 0) -> int:
        return int(self.dense(level).sum())

    def occupied_voxels(self, level: int = 0) -> np.ndarray:
        """Coordinates (K, 3) of the occupied nodes at ``level``."""
        return np.argwhere(self.dense(level))

    def project_2d(self, z_min: float, z_max: float, level: int = 0) -> np.ndarray:
        """Obstacle grid [x, y]: a column is blocked if any voxel in the height band is occupied.

        ``z_min``/``z_max`` are world heights (m); voxels overlapping the band count.
        """
        if not (np.isfinite(z_min) and np.isfinite(z_max) and z_min <= z_max):
            raise ValueError(
                f"project_2d: expected finite z_min <= z_max (m), got {z_min}, {z_max}"
            )
        vs = self.grid.voxel_size(level)
        k0 = int(np.clip(np.floor((z_min - self.grid.origin[2]) / vs), 0, self.grid.side(level)))
        k1 = int(np.clip(np.ceil((z_max - self.grid.origin[2]) / vs), 0, self.grid.side(level)))
        return self.dense(level)[:, :, k0:k1].any(axis=2)
