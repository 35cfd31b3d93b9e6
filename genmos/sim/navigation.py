"""FloorMap: where the simulated robot's base can stand, and how far it walks to get there.

The floor of the room is a grid (``resolution`` m cells). A cell is free when the base, a disc
of ``base_radius``, fits there: clear of the walls and of every box of the scene's box model
whose bottom is below ``base_height`` (table tops and chair seats above it do not block the
base). Walking distances are shortest paths over the 8-connected free cells (scipy's Dijkstra
on a graph built once per world).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra


def grid_shape(area: tuple[float, float, float, float], resolution: float) -> tuple[int, int]:
    """Cells of the floor grid along x and y (at least one each)."""
    x0, y0, x1, y1 = area
    return (
        max(int(round((x1 - x0) / resolution)), 1),
        max(int(round((y1 - y0) / resolution)), 1),
    )


def box_cells(
    area: tuple[float, float, float, float],
    lo: np.ndarray,
    hi: np.ndarray,
    resolution: float,
    shape: tuple[int, int] | None = None,
) -> np.ndarray:
    """(nx, ny) bool: the cells any of the boxes' xy rectangles touch (a box thinner than a cell
    still marks the cell it passes through). Vectorised: the rectangles' corners go into a
    difference array, whose two cumulative sums count the boxes over each cell."""
    shape = grid_shape(area, resolution) if shape is None else shape
    lo, hi = np.atleast_2d(np.asarray(lo, float)), np.atleast_2d(np.asarray(hi, float))
    if not lo.size:
        return np.zeros(shape, dtype=bool)
    x0, y0 = area[0], area[1]

    def index(v, origin, n):
        return np.clip(((v - origin) / resolution).astype(int), 0, n - 1)

    i0, i1 = index(lo[:, 0], x0, shape[0]), index(hi[:, 0], x0, shape[0]) + 1
    j0, j1 = index(lo[:, 1], y0, shape[1]), index(hi[:, 1], y0, shape[1]) + 1
    diff = np.zeros((shape[0] + 1, shape[1] + 1), dtype=np.int32)
    np.add.at(diff, (i0, j0), 1)
    np.add.at(diff, (i1, j0), -1)
    np.add.at(diff, (i0, j1), -1)
    np.add.at(diff, (i1, j1), 1)
    return diff.cumsum(0).cumsum(1)[: shape[0], : shape[1]] > 0


def free_floor(
    area: tuple[float, float, float, float],
    obstacles_lo: np.ndarray,
    obstacles_hi: np.ndarray,
    base_radius: float = 0.25,
    base_height: float = 0.7,
    resolution: float = 0.05,
) -> np.ndarray:
    """(nx, ny) bool: the cells where the base (a disc of ``base_radius``) fits, clear of the
    walls around the area and of every box whose bottom is below ``base_height``."""
    shape = grid_shape(area, resolution)
    lo = np.asarray(obstacles_lo, float).reshape(-1, 3)
    hi = np.asarray(obstacles_hi, float).reshape(-1, 3)
    low = lo[:, 2] < base_height
    blocked = box_cells(area, lo[low], hi[low], resolution, shape)
    # the walls are a ring of blocked cells around the grid
    padded = np.pad(blocked, 1, constant_values=True)
    clearance = ndimage.distance_transform_edt(~padded)[1:-1, 1:-1] * resolution
    # a free cell's centre is at least base_radius from the nearest blocked cell's edge
    return clearance - resolution / 2 >= base_radius


class FloorMap:
    """Free floor cells of a room with box obstacles, and walking distances between them."""

    def __init__(
        self,
        area: tuple[float, float, float, float],
        obstacles_lo: np.ndarray,
        obstacles_hi: np.ndarray,
        base_radius: float = 0.25,
        base_height: float = 0.7,
        resolution: float = 0.05,
    ):
        if resolution <= 0:
            raise ValueError(f"resolution: expected > 0 m, got {resolution}")
        self.area = tuple(float(v) for v in area)
        self.resolution = float(resolution)
        self.base_radius = float(base_radius)
        self.shape = grid_shape(self.area, self.resolution)
        self.free = free_floor(
            self.area, obstacles_lo, obstacles_hi, base_radius, base_height, resolution
        )
        self._graph = self._build_graph()

    def cell_centres_axes(self) -> tuple[np.ndarray, np.ndarray]:
        x0, y0, _, _ = self.area
        r = self.resolution
        return x0 + (np.arange(self.shape[0]) + 0.5) * r, y0 + (np.arange(self.shape[1]) + 0.5) * r

    def cell_of(self, xy) -> tuple[int, int]:
        """Grid cell containing the point (x, y), clipped to the grid."""
        x0, y0, _, _ = self.area
        i = int(np.clip(np.floor((xy[0] - x0) / self.resolution), 0, self.shape[0] - 1))
        j = int(np.clip(np.floor((xy[1] - y0) / self.resolution), 0, self.shape[1] - 1))
        return i, j

    def centres(self) -> np.ndarray:
        """(nx, ny, 2) cell centres."""
        cx, cy = self.cell_centres_axes()
        return np.stack(np.meshgrid(cx, cy, indexing="ij"), axis=-1)

    def is_free(self, xy) -> bool:
        return bool(self.free[self.cell_of(xy)])

    def _build_graph(self):
        nx, ny = self.shape
        index = np.arange(nx * ny).reshape(nx, ny)
        rows, cols, weights = [], [], []
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):  # each undirected edge once
            i_a = slice(0, nx - di)
            j_a = slice(max(0, -dj), ny - max(0, dj))
            i_b = slice(di, nx)
            j_b = slice(max(0, dj), ny - max(0, -dj))
            both = self.free[i_a, j_a] & self.free[i_b, j_b]
            rows.append(index[i_a, j_a][both])
            cols.append(index[i_b, j_b][both])
            weights.append(np.full(int(both.sum()), np.hypot(di, dj) * self.resolution))
        rows, cols, weights = (np.concatenate(v) for v in (rows, cols, weights))
        n = nx * ny
        return coo_matrix((weights, (rows, cols)), shape=(n, n)).tocsr()

    def distances_from(self, xy) -> np.ndarray:
        """(nx, ny) walking distance (m) from the free cell nearest ``xy``; inf where unreachable."""
        start = self.nearest_free(xy)
        if start is None:
            return np.full(self.shape, np.inf)
        i, j = start
        dist = dijkstra(self._graph, directed=False, indices=i * self.shape[1] + j)
        return dist.reshape(self.shape)

    def nearest_free(self, xy, max_distance: float = 0.3) -> tuple[int, int] | None:
        """The free cell nearest ``xy`` within ``max_distance`` m, or None."""
        i, j = self.cell_of(xy)
        if self.free[i, j]:
            return i, j
        centres = self.centres()
        d = np.hypot(centres[..., 0] - xy[0], centres[..., 1] - xy[1])
        d[~self.free] = np.inf
        k = np.unravel_index(int(np.argmin(d)), self.shape)
        return (int(k[0]), int(k[1])) if d[k] <= max_distance else None
