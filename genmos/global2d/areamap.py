"""AreaMap: the hierarchy's 3D map of a whole area, a box of voxels at a fixed resolution.

The belief of record and the map's occupancy are held over one box of voxels (nx, ny, nz, not a
cube) of the local search's resolution (or the config's ``map_resolution``, rounded up to the
local voxels times a power of two), whatever the area: a 40 x 40 x 1.5 m floor at 0.1 m is
416 x 416 x 16 voxels (whole chunks), so memory and build time grow with the area and a table top stays
resolved (a cube capped at 128 voxels a side coarsened to 0.4 m there). The box's sides are
whole chunks of :class:`~genmos.global2d.chunkmap.ChunkedMap`, which stores the occupied voxels;
the dense occupancy is read from it, chunk by chunk.

:class:`MapGrid` places the box in the world the way
:class:`~genmos.local3d.grid.VoxelGrid` places a cube: voxel indices count from its anchor (its
minimum corner), so a local octree placed with :meth:`VoxelGrid.on` sits on it by whole voxels
and a world point falls in the same voxel of both. :meth:`AreaMap.visible_volume` is the
camera's visible volume over the box (the same frustum and line-of-sight test as
:meth:`FrustumCamera.visible_volume` over a cube, on the same corner, so the same voxels).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from genmos.geometry import Pose
from genmos.global2d.chunkmap import CHUNK, ChunkedMap
from genmos.local3d.camera import FrustumCamera, VisibleVolume
from genmos.local3d.grid import check_placement
from genmos.local3d.prior import prior_density, prior_values

# at most this many map voxels (8 bytes each per target in the belief of record): 40,000 m^2 of
# 1.6 m at 0.1 m voxels
MAX_VOXELS = 64 * 2**20


@dataclass(frozen=True)
class MapGrid:
    """A box of ``shape`` voxels of ``resolution`` m, its minimum corner (and anchor) at
    ``origin``; the interface of :class:`VoxelGrid` that a map needs (a local grid sits on it
    with ``VoxelGrid.on``)."""

    origin: tuple[float, float, float]
    resolution: float
    shape: tuple[int, int, int]

    def __post_init__(self):
        origin = check_placement(self.origin, self.resolution)
        shape = tuple(int(v) for v in np.asarray(self.shape).reshape(-1))
        if len(shape) != 3 or min(shape) < 1:
            raise ValueError(f"shape: expected 3 voxel counts >= 1, got {self.shape!r}")
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "resolution", float(self.resolution))
        object.__setattr__(self, "shape", shape)

    @property
    def anchor(self) -> tuple[float, float, float]:
        return self.origin

    @property
    def offset(self) -> tuple[int, int, int]:
        return (0, 0, 0)

    @property
    def lo(self) -> np.ndarray:
        return np.asarray(self.origin)

    @property
    def hi(self) -> np.ndarray:
        return self.lo + np.asarray(self.shape) * self.resolution

    @property
    def n_voxels(self) -> int:
        return int(np.prod(self.shape))

    def voxel_size(self, level: int = 0) -> float:
        return self.resolution * (1 << level)

    def to_voxel(self, points: np.ndarray, level: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Voxel coordinates (N, 3) at ``level`` of world points, and a mask of those inside."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        with np.errstate(invalid="ignore"):
            ground = np.floor((points - self.lo) / self.resolution)
            idx = np.floor(ground / (1 << level))
        side = np.asarray(self.shape) >> level
        inside = np.all(np.isfinite(idx) & (idx >= 0) & (idx < side), axis=1)
        out = np.zeros((len(points), 3), dtype=np.int64)
        out[inside] = idx[inside].astype(np.int64)
        return out, inside

    def center(self, coords: np.ndarray, level: int = 0) -> np.ndarray:
        """World centres (N, 3) of voxels at ``level`` (the same numbers as a VoxelGrid on this
        anchor gives for the same voxel)."""
        steps = (np.asarray(coords, dtype=np.float64) + 0.5) * (1 << level)
        return self.lo + steps * self.resolution

    def box_voxels(self, lo, hi) -> np.ndarray:
        """Coordinates (K, 3) of all ground voxels overlapping the world box [lo, hi]."""
        a = np.floor((np.asarray(lo, dtype=np.float64) - self.lo) / self.resolution)
        b = np.ceil((np.asarray(hi, dtype=np.float64) - self.lo) / self.resolution)
        a = np.clip(a, 0, self.shape).astype(np.int64)
        b = np.clip(b, 0, self.shape).astype(np.int64)
        if np.any(b <= a):
            return np.zeros((0, 3), dtype=np.int64)
        axes = [np.arange(a[i], b[i]) for i in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)

    def box_mask(self, lo, hi) -> np.ndarray:
        """Bool [x, y, z]: the voxels whose centre lies in the world box [lo, hi]."""
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        axes = [
            self.lo[i] + (np.arange(n) + 0.5) * self.resolution for i, n in enumerate(self.shape)
        ]
        inside = [(a >= lo[i]) & (a <= hi[i]) for i, a in enumerate(axes)]
        return inside[0][:, None, None] & inside[1][None, :, None] & inside[2][None, None, :]


def map_grid(lo, hi, resolution: float, local: float) -> MapGrid:
    """The box of the area [lo, hi]: voxels of the ``local`` voxels times the smallest power of
    two that is at least ``resolution`` (so local octrees sit on it by whole voxels), whole
    chunks a side, covering every point of the area (its upper faces included)."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    if lo.shape != (3,) or hi.shape != (3,) or not np.all(np.isfinite(lo) & np.isfinite(hi)):
        raise ValueError(f"area: expected (min xyz, max xyz) of finite metres, got {lo}, {hi}")
    if np.any(hi < lo):
        raise ValueError(f"area: max {hi.tolist()} must not be below min {lo.tolist()}")
    res = float(local)
    while res < resolution * (1 - 1e-9):
        res *= 2
    n = np.floor((hi - lo) / res).astype(np.int64) + 1
    n = -(-n // CHUNK) * CHUNK
    if np.prod(n.astype(np.float64)) > MAX_VOXELS:
        raise ValueError(
            f"area: {(hi - lo).round(2).tolist()} m needs {' x '.join(map(str, n.tolist()))} map "
            f"voxels of {res} m, more than {MAX_VOXELS:,}; raise "
            "search.hierarchical.map_resolution (each doubling holds about 4 x the area) or search a smaller area"
        )
    return MapGrid(tuple(lo), res, tuple(int(v) for v in n))


class AreaMap:
    """The occupancy of ``grid`` (a :class:`MapGrid`), stored in a :class:`ChunkedMap` on the
    grid's anchor and resolution; :meth:`dense` is the box's bool array (cached per change).

    Obstacles above the box still hide what lies in it from a camera higher up (a wall above a
    1.5 m area seen from a 1.9 m view), so the map also keeps the ``above`` chunks over the box
    (default one: 1.6 m at 0.1 m voxels) for :meth:`visible_volume`.
    """

    def __init__(self, grid: MapGrid, above: int = 1):
        if not (isinstance(above, int) and 0 <= above <= 8):
            raise ValueError(f"above: expected 0 to 8 chunks over the box, got {above!r}")
        self.grid = grid
        self.chunks = ChunkedMap(grid.anchor, grid.resolution)
        nx, ny, nz = grid.shape
        self.occlusion_shape = (nx, ny, nz + above * CHUNK)
        self._dense: dict[int, np.ndarray] = {}
        self._occlusion: np.ndarray | None = None

    @property
    def version(self) -> int:
        return self.chunks.version

    def add_points(self, cloud, *, min_points: int = 1) -> int:
        """Mark the voxels hit by ``cloud`` occupied; points outside the box (and the chunks
        kept over it) are cropped."""
        new = self.chunks.add_points(
            cloud, min_points=min_points, within=((0, 0, 0), self.occlusion_shape)
        )
        if new:
            self._dense.clear()
            self._occlusion = None
        return new

    def occlusion(self) -> np.ndarray:
        """Bool occupancy [x, y, z] of the box and the chunks kept over it (read-only)."""
        if self._occlusion is None:
            occ = self.chunks.block((0, 0, 0), self.occlusion_shape)
            occ.flags.writeable = False
            self._occlusion = occ
        return self._occlusion

    def dense(self, level: int = 0) -> np.ndarray:
        """Occupancy of every node of the box at ``level`` (2^level voxels a side) as a
        read-only bool array [x, y, z]; levels up to a chunk's (the box is whole chunks a
        side)."""
        max_level = CHUNK.bit_length() - 1
        if not (isinstance(level, int | np.integer) and 0 <= level <= max_level):
            raise ValueError(
                f"level: the area map has whole {CHUNK}-voxel chunks a side, so levels 0.."
                f"{max_level}; got {level!r}"
            )
        if level not in self._dense:
            if level == 0:
                occ = self.occlusion()[:, :, : self.grid.shape[2]]  # a view: no copy
            else:
                k = 1 << level
                nx, ny, nz = (s // k for s in self.grid.shape)
                occ = self.dense(0).reshape(nx, k, ny, k, nz, k).any(axis=(1, 3, 5))
            occ.flags.writeable = False
            self._dense[level] = occ
        return self._dense[level]

    def occupied_voxels(self, level: int = 0) -> np.ndarray:
        return np.argwhere(self.dense(level))

    def count(self, level: int = 0) -> int:
        return int(self.dense(level).sum())

    @property
    def nbytes(self) -> int:
        """Memory held: the chunks and the cached dense arrays (level 0 is a view of the
        occlusion box)."""
        cached = [a for level, a in self._dense.items() if level > 0]
        if self._occlusion is not None:
            cached.append(self._occlusion)
        return self.chunks.nbytes + sum(a.nbytes for a in cached)

    def visible_volume(
        self, camera: FrustumCamera, pose: Pose, surface: bool = False
    ) -> VisibleVolume:
        """Ground voxels of the box in ``camera``'s frustum from ``pose`` and in line of sight
        (occluded by this map, the chunks over the box included; ``surface``: as
        :meth:`FrustumCamera.visible_volume`)."""
        return camera.visible_volume(pose, self.grid, self.occlusion(), surface=surface)


def prior_weights(target, mask: np.ndarray, grid: MapGrid, occupancy: AreaMap, registry=None):
    """The prior of one target over the map box: its named prior's values (plugin priors
    included; they see the box, its grid and occupancy) inside ``mask``, normalised to sum 1.
    Raises ValueError naming the target and what is wrong."""
    where = f"targets[{target.object_id}].prior"
    values = prior_values(target, mask, grid, occupancy, registry)
    density = prior_density(values, mask, where)
    return density / density.sum()
