"""ChunkedMap: the occupancy of a whole area at the local search's resolution, in sparse chunks.

Voxels of ``resolution`` m are counted from an ``anchor`` (a world point) by whole numbers, in
every direction, without bound; they are stored in chunks of ``CHUNK`` voxels a side keyed by
their integer chunk index (as voxblox and OpenVDB do), and only chunks that hold an occupied
voxel exist. So the map keeps its resolution whatever the area, and its memory follows the
surfaces seen, not the volume (a single cube capped at 128 voxels a side coarsens as the area
grows: 0.31 m voxels at 40 x 40 m).

A local octree sits on the map by whole voxels (:meth:`ChunkedMap.grid`: a
:class:`~genmos.local3d.grid.VoxelGrid` on the map's anchor and resolution), and
:meth:`ChunkedMap.dense` hands it the occupancy of its cube, which is exactly what an
:class:`~genmos.local3d.occupancy.OccupancyOctree` of that grid built from the same points
holds (``tests/test_global2d_chunkmap.py``), so occlusion and visibility are the same.
"""

from __future__ import annotations

import numpy as np

from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import load_points

CHUNK = 16  # voxels a side of one chunk (4,096 voxels, 4 KiB as bools)


def _pack(v: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple[int, int, int]]:
    """Integer triples (N, 3) as one int64 each (in C order of their bounding box), with the
    box's corner and shape to unpack them: sorting and unique on one int64 are fast."""
    lo = v.min(axis=0)
    span = tuple(int(x) for x in v.max(axis=0) - lo + 1)
    if np.prod(np.asarray(span, dtype=np.float64)) >= 2.0**62:
        raise ValueError(f"points: spread over {span} voxels, too far apart for one map")
    return np.ravel_multi_index(tuple((v - lo).T), span), lo, span


class ChunkedMap:
    """Occupied voxels of ``resolution`` m counted from ``anchor``, in chunks of CHUNK^3."""

    def __init__(self, anchor, resolution: float):
        anchor = np.asarray(anchor, dtype=np.float64).reshape(-1)
        if anchor.shape != (3,) or not np.all(np.isfinite(anchor)):
            raise ValueError(f"anchor: expected 3 finite numbers in metres, got {anchor!r}")
        if not (np.isfinite(resolution) and resolution > 0):
            raise ValueError(
                f"resolution: expected a positive number of metres, got {resolution!r}"
            )
        self.anchor = anchor
        self.resolution = float(resolution)
        self.chunks: dict[tuple[int, int, int], np.ndarray] = {}
        self.version = 0  # bumped on every change, so callers can cache what they derive

    # ----------------------------------------------------------------------------- building
    def voxels_of(self, points: np.ndarray) -> np.ndarray:
        """Integer voxel indices (N, 3) of world points (finite ones only)."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        points = points[np.all(np.isfinite(points), axis=1)]
        return np.floor((points - self.anchor) / self.resolution).astype(np.int64)

    def add_points(self, cloud, *, min_points: int = 1, within=None) -> int:
        """Mark the voxels hit by ``cloud`` occupied (as OccupancyOctree.add_points, without a
        bound, or cropped to the voxels ``within`` = (lo, shape), integer indices):
        ``min_points`` per voxel in this cloud. Returns how many became occupied."""
        if not (isinstance(min_points, int | np.integer) and min_points >= 1):
            raise ValueError(f"min_points: expected an integer >= 1, got {min_points!r}")
        vox = self.voxels_of(load_points(cloud))
        if within is not None:
            lo = np.asarray(within[0], dtype=np.int64).reshape(3)
            hi = lo + np.asarray(within[1], dtype=np.int64).reshape(3)
            vox = vox[np.all((vox >= lo) & (vox < hi), axis=1)]
        if len(vox) == 0:
            return 0
        codes, lo, span = _pack(vox)
        codes, counts = np.unique(codes, return_counts=True)
        keep = codes[counts >= min_points]
        return self.add_voxels(np.column_stack(np.unravel_index(keep, span)) + lo)

    def add_voxels(self, voxels: np.ndarray) -> int:
        """Mark voxels (N, 3) occupied; returns how many were not already."""
        voxels = np.asarray(voxels, dtype=np.int64).reshape(-1, 3)
        if len(voxels) == 0:
            return 0
        keys = np.floor_divide(voxels, CHUNK)
        local = voxels - keys * CHUNK
        order = np.argsort(_pack(keys)[0], kind="stable")
        keys, local = keys[order], local[order]
        starts = np.flatnonzero(np.r_[True, np.any(keys[1:] != keys[:-1], axis=1)])
        ends = np.r_[starts[1:], len(keys)]
        new = 0
        for s, e in zip(starts, ends):  # one numpy assignment per chunk, not per voxel
            key = tuple(int(v) for v in keys[s])
            chunk = self.chunks.get(key)
            if chunk is None:
                chunk = self.chunks[key] = np.zeros((CHUNK,) * 3, dtype=bool)
            idx = tuple(local[s:e].T)
            new += int(np.count_nonzero(~chunk[idx]))
            chunk[idx] = True
        if new:
            self.version += 1
        return new

    # ----------------------------------------------------------------------------- queries
    @property
    def nbytes(self) -> int:
        """Memory held by the chunks."""
        return sum(c.nbytes for c in self.chunks.values())

    def count(self) -> int:
        return int(sum(np.count_nonzero(c) for c in self.chunks.values()))

    def occupied_voxels(self) -> np.ndarray:
        """Integer indices (N, 3) of the occupied voxels, sorted (x, then y, then z)."""
        parts = [
            np.argwhere(c) + np.asarray(k, dtype=np.int64) * CHUNK for k, c in self.chunks.items()
        ]
        if not parts:
            return np.zeros((0, 3), dtype=np.int64)
        v = np.concatenate(parts)
        return v[np.lexsort(v.T[::-1])]

    def is_occupied(self, voxels: np.ndarray) -> np.ndarray:
        """Bool (N,) per integer voxel index (N, 3)."""
        voxels = np.asarray(voxels, dtype=np.int64).reshape(-1, 3)
        out = np.zeros(len(voxels), dtype=bool)
        keys = np.floor_divide(voxels, CHUNK)
        local = voxels - keys * CHUNK
        uniq, inv = np.unique(keys, axis=0, return_inverse=True)
        for u, key in enumerate(map(tuple, uniq.tolist())):
            chunk = self.chunks.get(key)
            if chunk is not None:
                sel = inv.ravel() == u
                out[sel] = chunk[tuple(local[sel].T)]
        return out

    def block(self, lo, shape) -> np.ndarray:
        """Dense bool occupancy of the voxels [lo, lo + shape) (integer indices), chunk by chunk."""
        lo = np.asarray(lo, dtype=np.int64).reshape(3)
        shape = np.asarray(shape, dtype=np.int64).reshape(3)
        if np.any(shape < 0):
            raise ValueError(f"shape: expected sizes >= 0, got {shape.tolist()}")
        out = np.zeros(tuple(shape), dtype=bool)
        if not self.chunks or np.any(shape == 0):
            return out
        hi = lo + shape
        k_lo, k_hi = np.floor_divide(lo, CHUNK), np.floor_divide(hi - 1, CHUNK)
        n_keys = np.prod(k_hi - k_lo + 1)
        if n_keys <= len(self.chunks):
            keys = (
                (int(a), int(b), int(c))
                for a in range(k_lo[0], k_hi[0] + 1)
                for b in range(k_lo[1], k_hi[1] + 1)
                for c in range(k_lo[2], k_hi[2] + 1)
            )
        else:
            keys = (k for k in self.chunks if all(k_lo[i] <= k[i] <= k_hi[i] for i in range(3)))
        for key in keys:
            chunk = self.chunks.get(key)
            if chunk is None:
                continue
            c0 = np.asarray(key, dtype=np.int64) * CHUNK
            a, b = np.maximum(lo, c0), np.minimum(hi, c0 + CHUNK)
            out[tuple(slice(x, y) for x, y in zip(a - lo, b - lo))] = chunk[
                tuple(slice(x, y) for x, y in zip(a - c0, b - c0))
            ]
        return out

    # ----------------------------------------------------------------------------- local grids
    def grid(self, lo, size: int) -> VoxelGrid:
        """A cube of ``size`` voxels on the map, its minimum corner at the map's lattice point
        nearest ``lo`` (world): local octrees sit on the map by whole voxels."""
        steps = np.round((np.asarray(lo, dtype=np.float64) - self.anchor) / self.resolution)
        origin = self.anchor + steps * self.resolution
        return VoxelGrid(tuple(origin), self.resolution, size, anchor=tuple(self.anchor))

    def dense(self, grid: VoxelGrid) -> np.ndarray:
        """The ground-level occupancy of ``grid``'s cube (a grid on this map: same anchor and
        resolution), as OccupancyOctree(grid).dense(0) would hold it."""
        same_anchor = grid.anchor is not None and np.allclose(grid.anchor, self.anchor, atol=1e-9)
        if not same_anchor or abs(grid.resolution - self.resolution) > 1e-12:
            raise ValueError(
                f"grid: not on this map (anchor {grid.anchor}, {grid.resolution} m voxels; the "
                f"map's: {tuple(self.anchor)}, {self.resolution} m); make it with ChunkedMap.grid"
            )
        return self.block(grid.offset, (grid.size,) * 3)
