"""ColumnMap: moving probability between a 2D cell grid and a 3D voxel grid, conserving mass.

Every (x, y) column of a 3D grid (a local octree's cube, or the box of a whole area's map) falls
in one 2D cell (by its centre). Going down, a 3D field of
view lowers a cell only in proportion to how much of its column was seen (the reference marked a
whole column free). Going up, a cell's mass is spread over the in-region voxels of its columns
(all heights), optionally weighted (an occupancy prior), so each cell keeps exactly its mass.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from genmos.global2d.region2d import SearchRegion2D
from genmos.local3d.grid import VoxelGrid

if TYPE_CHECKING:
    from genmos.global2d.areamap import MapGrid


class ColumnMap:
    """The 2D cell of each voxel of ``mask`` (a bool [x, y, z] region of ``grid``: a
    :class:`VoxelGrid` cube or a :class:`~genmos.global2d.areamap.MapGrid` box, shaped like it)."""

    def __init__(self, region: SearchRegion2D, grid: VoxelGrid | MapGrid, mask: np.ndarray):
        self.region, self.grid, self.mask = region, grid, np.asarray(mask, dtype=bool)
        nx, ny = self.mask.shape[:2]
        xy = grid.center(
            np.stack(np.meshgrid(np.arange(nx), np.arange(ny), [0], indexing="ij"), -1).reshape(
                -1, 3
            )
        )
        cells, inside = region.cell_of(xy[:, :2])
        self.n_cells = region.shape[0] * region.shape[1]
        # int32 tables (cells and voxels of any area fit): a 1,600 m^2 map has 2.8 M voxels
        itype = np.int32 if max(self.n_cells, self.mask.size) < 2**31 else np.int64
        flat = np.where(inside, np.ravel_multi_index(tuple(cells.T), region.shape), -1)
        self.cell_of_column = flat.reshape(nx, ny).astype(itype)
        self.voxel_cell = np.where(self.mask, self.cell_of_column[:, :, None], itype(-1))
        # the in-region voxels (flat C order) and their cells, once: every query reads them
        self.valid_index = np.flatnonzero(self.voxel_cell >= 0).astype(itype)
        self.valid_cell = self.voxel_cell.ravel()[self.valid_index]
        self.counts = np.bincount(self.valid_cell, minlength=self.n_cells).astype(float)

    @property
    def nbytes(self) -> int:
        """Memory held by the voxel-to-cell tables."""
        arrays = (
            self.mask,
            self.cell_of_column,
            self.voxel_cell,
            self.valid_index,
            self.valid_cell,
        )
        return sum(a.nbytes for a in arrays)

    def seen_fraction(self, coords: np.ndarray) -> np.ndarray:
        """Fraction (n_cells,) of each cell's column voxels among ground voxels ``coords`` (K, 3)."""
        coords = np.asarray(coords, dtype=np.int64).reshape(-1, 3)
        cells = self.voxel_cell[tuple(coords.T)] if len(coords) else np.zeros(0, np.int64)
        cells = cells[cells >= 0]
        seen = np.bincount(cells, minlength=self.n_cells).astype(float)
        return np.divide(seen, self.counts, out=np.zeros_like(seen), where=self.counts > 0)

    def spread(self, cell_mass: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
        """Dense [x, y, z] voxel masses: each cell's mass shared by its in-region voxels.

        With ``weights`` (>= 0, shaped like the grid) the share is proportional to them within the
        cell (a cell whose voxels all weigh 0 falls back to equal shares).
        """
        cell_mass = np.asarray(cell_mass, dtype=float).ravel()
        cells, idx = self.valid_cell, self.valid_index
        w = (
            np.ones(cells.size)
            if weights is None
            else np.asarray(weights, dtype=float).ravel()[idx]
        )
        per_cell = np.bincount(cells, weights=w, minlength=self.n_cells)
        zero = per_cell[cells] <= 0
        w = np.where(zero, 1.0, w)
        per_cell = np.bincount(cells, weights=w, minlength=self.n_cells)
        out = np.zeros(self.mask.size)
        out[idx] = cell_mass[cells] * w / per_cell[cells]
        return out.reshape(self.mask.shape)

    def project(self, voxel_mass: np.ndarray) -> np.ndarray:
        """Cell masses (n_cells,) of a dense [x, y, z] voxel mass array (in-region voxels only)."""
        return np.bincount(
            self.valid_cell,
            weights=np.asarray(voxel_mass).ravel()[self.valid_index],
            minlength=self.n_cells,
        )

    def cell_log_mass(self, log_values: np.ndarray) -> np.ndarray:
        """Log of each cell's summed voxel values (n_cells,), from dense [x, y, z] log values
        (in-region voxels only; -inf for a cell with none), without overflow."""
        lv = np.asarray(log_values, dtype=float).ravel()[self.valid_index]
        top = lv.max() if lv.size else -np.inf
        if not np.isfinite(top):
            return np.full(self.n_cells, -np.inf)
        mass = np.bincount(self.valid_cell, weights=np.exp(lv - top), minlength=self.n_cells)
        with np.errstate(divide="ignore"):
            return np.log(mass) + top

    def cells_with_voxels(self) -> np.ndarray:
        """Bool (n_cells,) of the cells that have at least one in-region voxel here."""
        return self.counts > 0
