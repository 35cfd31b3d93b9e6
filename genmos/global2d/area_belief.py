"""AreaBelief: the belief of record of a hierarchical search, and how the other beliefs follow it.

One 3D belief per target over the whole area, on the map grid (a box of voxels at the local
search's resolution whatever the area, :class:`~genmos.global2d.areamap.MapGrid`), kept as log
values. The
2D belief of the global planner is its column marginal; a local search's belief is a slice of it
(the local octree sits on the map grid by whole voxels, :meth:`VoxelGrid.on`), and what the local
search learns is written back into the slice. So the 2D belief and a local belief never drift
apart: over the cells of a local box, the local belief's column marginal is the 2D belief.

A camera frame that no local search takes is folded in on the map grid: the seen voxels are
multiplied by beta, the seen voxels a detection labels by alpha (a box's seen voxels, or all the
seen voxels for a label-only detection; a voxel nobody saw keeps its value, as in the paper's
3D update). Seeing the same voxels again lowers only them again, not the unseen rest of their
columns. Folding a frame touches only the voxels the camera saw, whatever the area.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from genmos.global2d.areamap import MapGrid
from genmos.global2d.belief2d import GridBelief
from genmos.global2d.project import ColumnMap
from genmos.local3d.camera import VisibleVolume
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.observation import Detection, DetectorModel
from genmos.local3d.octree import LinearOctree
from genmos.local3d.octree_belief import OctreeBelief


class AreaBelief:
    """Per target, log values over the map grid's voxels (-inf outside the search).

    Args:
        columns: the map grid's column map (its grid, mask and 2D region).
        weights: per target id, the prior's weights over the map grid (>= 0, [x, y, z]).
        search: bool [x, y, z] of the map voxels in the search (the rest stays 0).
    """

    def __init__(self, columns: ColumnMap, weights: Mapping[str, np.ndarray], search: np.ndarray):
        self.columns = columns
        self.grid: MapGrid = columns.grid
        self.shape: tuple[int, int, int] = tuple(columns.mask.shape)
        self.log3d: dict[str, np.ndarray] = {}
        for oid, w in weights.items():
            with np.errstate(divide="ignore"):
                self.log3d[oid] = np.where(search, np.log(np.asarray(w, float)), -np.inf)

    @property
    def nbytes(self) -> int:
        """Memory held by the targets' 3D beliefs."""
        return sum(v.nbytes for v in self.log3d.values())

    def marginal(self, object_id: str) -> GridBelief:
        """The 2D belief of one target: its 3D belief summed over each cell's columns."""
        log_cells = self.columns.cell_log_mass(self.log3d[object_id])
        return GridBelief.from_log(log_cells.reshape(self.columns.region.shape))

    def normalised(self, object_id: str) -> np.ndarray:
        """The 3D belief of one target as probabilities over the map voxels."""
        lv = self.log3d[object_id]
        e = np.exp(lv - lv.max())
        return e / e.sum()

    def mass_in_box(self, object_id: str, lo, hi) -> float:
        """The target's probability within the world box [lo, hi] (the map voxels it overlaps)."""
        coords = self.grid.box_voxels(lo, hi)
        if len(coords) == 0:
            return 0.0
        return float(self.normalised(object_id)[tuple(coords.T)].sum())

    # ----------------------------------------------------------------------------- frames
    def fold(
        self,
        volume: VisibleVolume,
        detections: Sequence[Detection],
        model: DetectorModel,
        object_ids: Iterable[str],
        skip: VoxelGrid | None = None,
    ) -> dict[str, Detection]:
        """Fold one frame (its visible volume on the map grid) into the targets ``object_ids``;
        the voxels under ``skip`` (the active local search's octree, which writes back what it
        saw there) are left alone. Returns, per target, a detection that labelled a seen voxel of
        the search."""
        shape = self.shape
        seen = np.unique(np.ravel_multi_index(tuple(np.asarray(volume.coords).T), shape))
        log_beta, log_alpha = np.log(model.beta), np.log(model.alpha)
        if skip is not None:  # the seen voxels under the local octree keep their values
            map_sl, _ = self._slices(skip)

            def outside(flat: np.ndarray) -> np.ndarray:
                idx = np.unravel_index(flat, shape)
                under = np.ones(len(flat), dtype=bool)
                for axis, sl in zip(idx, map_sl, strict=True):
                    under &= (axis >= sl.start) & (axis < sl.stop)
                return ~under

            keep_seen = outside(seen)
            free = seen[keep_seen]
        else:
            keep_seen, free = None, seen
        boxes: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # per box: its voxels, its seen ones
        detected = {}
        for oid in object_ids:
            log3d = self.log3d[oid].reshape(-1)
            labelled = np.zeros(len(seen), dtype=bool)  # over ``seen``
            beyond = []  # voxels of boxes beyond the depth range (labelled, seen or not)
            for k, det in enumerate(detections):
                if det.object_id != oid:
                    continue
                if det.box is None:
                    lab = np.ones(len(seen), dtype=bool)
                else:
                    if k not in boxes:
                        in_box = self.grid.box_voxels(det.box.min, det.box.max)
                        flat = (
                            np.ravel_multi_index(tuple(in_box.T), shape)
                            if len(in_box)
                            else np.zeros(0, dtype=np.int64)
                        )
                        boxes[k] = (flat, np.isin(seen, flat))
                    flat, lab = boxes[k]
                    if det.beyond_depth:  # beyond the depth range nothing is seen
                        beyond.append(flat)
                if not det.beyond_depth and np.isfinite(log3d[seen[lab]]).any():
                    detected[oid] = det  # (beyond the depth range: no place to Find)
                labelled |= lab
            unseen = np.zeros(0, dtype=np.int64)
            if beyond:
                unseen = np.setdiff1d(np.concatenate(beyond), seen)
            if model.derived:  # alpha per frame (DetectorModel.alpha_for)
                n_lab = int(labelled.sum()) + len(unseen)
                log_alpha = np.log(model.alpha_for(n_lab, len(seen)))
            add = np.where(labelled, log_alpha, log_beta)
            if keep_seen is not None:
                add = add[keep_seen]
                unseen = unseen[outside(unseen)]
            finite = np.isfinite(log3d[free])
            log3d[free[finite]] += add[finite]
            if len(unseen):
                unseen = unseen[np.isfinite(log3d[unseen])]
                log3d[unseen] += log_alpha
        return detected

    # ----------------------------------------------------------------------------- local slices
    def _level(self, grid: VoxelGrid) -> int:
        """The level of ``grid`` whose nodes are the map's voxels."""
        return int(round(np.log2(self.grid.resolution / grid.resolution)))

    def _slices(self, grid: VoxelGrid) -> tuple[tuple[slice, ...], tuple[slice, ...]]:
        """(map slices, slices of ``grid`` at :meth:`_level`) of the map voxels under ``grid``."""
        j = self._level(grid)
        side, n = grid.size >> j, np.asarray(self.shape)
        start = (np.asarray(grid.offset) >> j) - np.asarray(self.grid.offset)
        lo, hi = np.clip(start, 0, n), np.clip(start + side, 0, n)
        return (
            tuple(slice(int(a), int(b)) for a, b in zip(lo, hi, strict=True)),
            tuple(slice(int(a - s), int(b - s)) for a, b, s in zip(lo, hi, start, strict=True)),
        )

    def slice(self, object_id: str, grid: VoxelGrid, region: np.ndarray) -> OctreeBelief | None:
        """The belief of one target on a local octree ``grid`` (on the map grid) over its search
        ``region``: the map's values, each map voxel's shared by its local voxels. None when the
        region holds none of the target's mass."""
        j = self._level(grid)
        k = 1 << j
        map_sl, local_sl = self._slices(grid)
        coarse = np.full((grid.size >> j,) * 3, -np.inf)
        coarse[local_sl] = self.log3d[object_id][map_sl]
        fine = coarse.repeat(k, 0).repeat(k, 1).repeat(k, 2) - 3 * j * np.log(2.0)
        fine[~region] = -np.inf
        if not np.isfinite(fine).any():
            return None
        return OctreeBelief(grid.size, tree=LinearOctree.from_dense(fine))

    def write_back(self, object_id: str, grid: VoxelGrid, belief: OctreeBelief) -> None:
        """Make the map voxels under ``grid`` hold what the local ``belief`` (a slice of this
        one, updated since) holds there."""
        map_sl, local_sl = self._slices(grid)
        self.log3d[object_id][map_sl] = belief.dense_log_value(self._level(grid))[local_sl]
