"""VoxelGrid: where a cube of ground voxels sits in the world.

An octree of ``size`` voxels a side, each ``resolution`` metres, with its minimum corner at
``origin``. Voxel (i, j, k) at level l spans ``origin + [i, i+1) * resolution * 2**l`` on x, and
so on. Everything that turns metres into voxels (point clouds, camera poses, detections) goes
through this one class.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from genmos.local3d.octree import check_size


@dataclass(frozen=True)
class VoxelGrid:
    """The world placement of an octree: ``size`` voxels a side of ``resolution`` metres."""

    origin: tuple[float, float, float]
    resolution: float
    size: int

    def __post_init__(self):
        check_size(self.size)
        origin = tuple(float(v) for v in np.asarray(self.origin, dtype=np.float64).reshape(-1))
        if len(origin) != 3 or not all(np.isfinite(origin)):
            raise ValueError(f"origin: expected 3 finite numbers in metres, got {self.origin!r}")
        if not (np.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(
                f"resolution: expected a positive number of metres, got {self.resolution!r}"
            )
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "resolution", float(self.resolution))

    @property
    def depth(self) -> int:
        return int(self.size).bit_length() - 1

    @property
    def extent(self) -> float:
        """Side of the cube in metres."""
        return self.size * self.resolution

    @property
    def lo(self) -> np.ndarray:
        return np.asarray(self.origin)

    @property
    def hi(self) -> np.ndarray:
        return self.lo + self.extent

    def side(self, level: int) -> int:
        return self.size >> level

    def voxel_size(self, level: int = 0) -> float:
        return self.resolution * (1 << level)

    def to_voxel(self, points: np.ndarray, level: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Voxel coordinates (N, 3) at ``level`` of world points, and a mask of those inside."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        with np.errstate(invalid="ignore"):
            idx = np.floor((points - self.lo) / self.voxel_size(level))
        side = self.side(level)
        inside = np.all(np.isfinite(idx) & (idx >= 0) & (idx < side), axis=1)
        out = np.zeros((len(points), 3), dtype=np.int64)
        out[inside] = idx[inside].astype(np.int64)
        return out, inside

    def center(self, coords: np.ndarray, level: int = 0) -> np.ndarray:
        """World centres (N, 3) of voxels at ``level``."""
        return self.lo + (np.asarray(coords, dtype=np.float64) + 0.5) * self.voxel_size(level)

    def contains(self, points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return np.all((points >= self.lo) & (points < self.hi), axis=1)

    def box_voxels(self, lo: np.ndarray, hi: np.ndarray, level: int = 0) -> np.ndarray:
        """Coordinates (K, 3) of all voxels at ``level`` overlapping the world box [lo, hi]."""
        vs = self.voxel_size(level)
        side = self.side(level)
        a = np.clip(np.floor((np.asarray(lo) - self.lo) / vs).astype(np.int64), 0, side)
        b = np.clip(np.ceil((np.asarray(hi) - self.lo) / vs).astype(np.int64), 0, side)
        if np.any(b <= a):
            return np.zeros((0, 3), dtype=np.int64)
        axes = [np.arange(a[i], b[i]) for i in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
