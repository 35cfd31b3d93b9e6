"""VoxelGrid: where a cube of ground voxels sits in the world.

An octree of ``size`` voxels a side, each ``resolution`` metres, with its minimum corner at
``origin``. Voxel (i, j, k) at level l spans ``origin + [i, i+1) * resolution * 2**l`` on x, and
so on. Everything that turns metres into voxels (point clouds, camera poses, detections) goes
through this one class.

A grid can sit on another one (:meth:`VoxelGrid.on`: a local octree on the map of a whole
area): it then shares the other's *anchor*, its origin is the anchor plus a whole number of
voxels (``offset``), and voxel indices are counted from the anchor, so a world point falls in
the same voxel of both grids even exactly on a voxel face (origins computed in floating point,
2.5 - 1.6 = 0.8999999999999999, would put such points on either side).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from genmos.local3d.octree import check_size


def check_placement(origin, resolution) -> tuple[float, float, float]:
    """A grid's ``origin`` as 3 floats, after checking it is finite and ``resolution`` is a
    positive number of metres (the checks every grid of voxels makes, cube or box)."""
    point = tuple(float(v) for v in np.asarray(origin, dtype=np.float64).reshape(-1))
    if len(point) != 3 or not all(np.isfinite(point)):
        raise ValueError(f"origin: expected 3 finite numbers in metres, got {origin!r}")
    if not (np.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution: expected a positive number of metres, got {resolution!r}")
    return point


class BoxGrid(Protocol):
    """What seeing into a box of ground voxels needs of its grid: the minimum corner
    ``origin``, the voxel side ``resolution`` (m) and the voxel counts ``shape`` (x, y, z).
    :class:`VoxelGrid` (a cube) is one; the area map's box of voxels another."""

    @property
    def origin(self) -> tuple[float, float, float]: ...

    @property
    def resolution(self) -> float: ...

    @property
    def shape(self) -> tuple[int, int, int]: ...


@dataclass(frozen=True)
class VoxelGrid:
    """The world placement of an octree: ``size`` voxels a side of ``resolution`` metres."""

    origin: tuple[float, float, float]
    resolution: float
    size: int
    # the world point voxel indices are counted from (None: the origin); the origin must lie a
    # whole number of voxels from it
    anchor: tuple[float, float, float] | None = None

    def __post_init__(self):
        check_size(self.size)
        origin = check_placement(self.origin, self.resolution)
        res = float(self.resolution)
        if self.anchor is None:
            anchor, offset = origin, (0, 0, 0)
        else:
            anchor = tuple(float(v) for v in np.asarray(self.anchor, dtype=np.float64).reshape(-1))
            if len(anchor) != 3 or not all(np.isfinite(anchor)):
                raise ValueError(f"anchor: expected 3 finite numbers in metres, got {anchor!r}")
            steps = (np.asarray(origin) - np.asarray(anchor)) / res
            if np.any(np.abs(steps - np.round(steps)) > 1e-6):
                raise ValueError(
                    f"origin: {origin} is not a whole number of {res} m voxels from the anchor "
                    f"{anchor}; place it with VoxelGrid.on"
                )
            offset = tuple(int(v) for v in np.round(steps))
            origin = tuple(float(v) for v in np.asarray(anchor) + np.asarray(offset) * res)
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "anchor", anchor)
        object.__setattr__(self, "resolution", res)
        object.__setattr__(self, "_offset", np.asarray(offset, dtype=np.int64))

    @classmethod
    def on(cls, parent: VoxelGrid, lo, size: int, resolution: float | None = None) -> VoxelGrid:
        """A grid of ``size`` voxels of ``resolution`` (default the parent's) on ``parent``'s
        lattice, its minimum corner at the lattice point nearest ``lo``. A finer resolution must
        divide the parent's by a power of two, and the corner is then a parent voxel corner, so
        every parent voxel is a node of the new grid."""
        res = parent.resolution if resolution is None else float(resolution)
        ratio = parent.resolution / res
        k = int(round(ratio))
        if abs(ratio - k) > 1e-9 or k < 1 or k & (k - 1):
            raise ValueError(
                f"resolution: {res} m must divide the map's {parent.resolution} m voxels by a "
                "power of two (1, 2, 4...)"
            )
        coarse = np.round((np.asarray(lo, float) - parent.lo) / parent.resolution).astype(np.int64)
        offset = (parent.offset + coarse) * k
        origin = np.asarray(parent.anchor) + offset * res
        return cls(tuple(origin), res, size, anchor=parent.anchor)

    @property
    def offset(self) -> tuple[int, int, int]:
        """Whole voxels from the anchor to the origin."""
        return tuple(int(v) for v in self._offset)

    @property
    def depth(self) -> int:
        return int(self.size).bit_length() - 1

    @property
    def extent(self) -> float:
        """Side of the cube in metres."""
        return self.size * self.resolution

    @property
    def shape(self) -> tuple[int, int, int]:
        """Voxels on x, y and z (a cube: ``size`` each)."""
        return (self.size,) * 3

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
            ground = np.floor((points - np.asarray(self.anchor)) / self.resolution) - self._offset
            idx = np.floor(ground / (1 << level))  # the parent of the ground voxel: exact
        side = self.side(level)
        inside = np.all(np.isfinite(idx) & (idx >= 0) & (idx < side), axis=1)
        out = np.zeros((len(points), 3), dtype=np.int64)
        out[inside] = idx[inside].astype(np.int64)
        return out, inside

    def center(self, coords: np.ndarray, level: int = 0) -> np.ndarray:
        """World centres (N, 3) of voxels at ``level`` (the same numbers for the same voxel of
        grids on one anchor)."""
        steps = self._offset + (np.asarray(coords, dtype=np.float64) + 0.5) * (1 << level)
        return np.asarray(self.anchor) + steps * self.resolution

    def contains(self, points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return np.all((points >= self.lo) & (points < self.hi), axis=1)

    def box_voxels(self, lo: np.ndarray, hi: np.ndarray, level: int = 0) -> np.ndarray:
        """Coordinates (K, 3) of all voxels at ``level`` overlapping the world box [lo, hi]."""
        side, k = self.side(level), 1 << level
        anchor, res = np.asarray(self.anchor), self.resolution
        a0 = np.floor((np.asarray(lo, dtype=np.float64) - anchor) / res) - self._offset
        b0 = np.ceil((np.asarray(hi, dtype=np.float64) - anchor) / res) - self._offset
        a = np.clip(np.floor(a0 / k), 0, side).astype(np.int64)
        b = np.clip(np.ceil(b0 / k), 0, side).astype(np.int64)
        if np.any(b <= a):
            return np.zeros((0, 3), dtype=np.int64)
        axes = [np.arange(a[i], b[i]) for i in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
