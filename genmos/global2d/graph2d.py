"""TopoGraph: the 2D topological graph of view positions on reachable floor.

Like the 3D view graph: candidates on reachable cells, scored by the belief mass within a
radius, the best K kept greedily with a minimum separation (the robot's cell is node 0), joined
by a minimum spanning tree within the degree cap plus nearest neighbours. Edge costs are
shortest-path lengths along the floor (over the fine raster of the region's reachability), not
straight lines through furniture.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from genmos.global2d.config import GraphConfig2D
from genmos.global2d.region2d import SearchRegion2D
from genmos.local3d.view_graph import degree_limited_edges


@dataclass
class TopoGraph:
    """Node positions (K, 2) world, adjacency, and path lengths (K, K) along the floor."""

    positions: np.ndarray
    neighbors: list[tuple[int, ...]]
    path_length: np.ndarray

    def __len__(self) -> int:
        return len(self.positions)

    def nearest(self, xy) -> int:
        return int(np.argmin(np.linalg.norm(self.positions - np.asarray(xy, float)[:2], axis=1)))

    @property
    def edges(self) -> list[tuple[int, int]]:
        return sorted({(min(i, j), max(i, j)) for i, ns in enumerate(self.neighbors) for j in ns})


def _grid_graph(free: np.ndarray, step: float) -> coo_matrix:
    """The 8-connected graph of the ``free`` pixels of a raster, edges weighted in metres."""
    shape = free.shape
    ids = np.arange(free.size).reshape(shape)
    rows, cols, w = [], [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):  # each undirected 8-neighbour offset once
        xs = slice(max(0, -dx), shape[0] - max(0, dx))
        ys = slice(max(0, -dy), shape[1] - max(0, dy))
        xs2 = slice(xs.start + dx, xs.stop + dx)
        ys2 = slice(ys.start + dy, ys.stop + dy)
        ok = free[xs, ys] & free[xs2, ys2]
        rows.append(ids[xs, ys][ok])
        cols.append(ids[xs2, ys2][ok])
        w.append(np.full(ok.sum(), np.hypot(dx, dy) * step))
    return coo_matrix(
        (np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(free.size,) * 2
    )


def floor_distances(region: SearchRegion2D, sources: np.ndarray) -> np.ndarray:
    """Shortest path lengths (m) along the floor from each source cell (K, 2) to every cell.

    Paths run between cell centres over the fine raster the region's reachability was worked out
    on (8-connected pixels), so they pass doors too narrow for any cell centre to lie in; a region
    without one (made by hand) uses its reachable cells, 8-connected. Unreachable cells are inf.
    """
    sources = np.asarray(sources, dtype=np.int64).reshape(-1, 2)
    if region.fine_reachable is None:
        free = region.reachable
        graph = _grid_graph(free, region.cell_size)
        src = np.ravel_multi_index(tuple(sources.T), region.shape)
        return dijkstra(graph.tocsr(), directed=False, indices=src)
    free = region.fine_reachable
    graph = _grid_graph(free, region.fine)
    cell_pix = region.fine_pixel(region.centers())
    cell_ids = np.ravel_multi_index(tuple(cell_pix.T), free.shape)
    src = cell_ids[np.ravel_multi_index(tuple(sources.T), region.shape)]
    dist = dijkstra(graph.tocsr(), directed=False, indices=src)[:, cell_ids]
    dist[:, ~region.reachable.ravel()] = np.inf
    dist[np.arange(len(sources)), np.ravel_multi_index(tuple(sources.T), region.shape)] = 0.0
    return dist


def coverage_dropped(covered: float, sampled: float, threshold: float) -> bool:
    """Whether a graph whose views cover the share ``covered`` of the unfound belief, and
    covered ``sampled`` when it was sampled, is stale: its coverage has fallen below
    ``threshold`` of what it was. Relative, not absolute: in an area much larger than what a
    dozen nodes see, no graph covers ``threshold`` of the belief, and an absolute test would
    resample at every plan (a graph that covered everything is resampled below ``threshold``,
    as before). A graph that covers none of the belief is always stale."""
    return covered <= 0.0 or covered < threshold * sampled


def sample_topo_graph(
    region: SearchRegion2D,
    mass: np.ndarray,
    robot_xy,
    config: GraphConfig2D,
    rng: np.random.Generator,
) -> TopoGraph:
    """Sample a belief-dependent graph; ``mass`` is the summed 2D belief [ix, iy]."""
    cells = np.argwhere(region.reachable)
    if len(cells) == 0:
        raise ValueError("no reachable floor to place view positions on")
    pick = rng.choice(len(cells), size=min(config.num_candidates, len(cells) * 4), replace=True)
    cand = region.centers(cells[pick]) + (rng.random((len(pick), 2)) - 0.5) * region.cell_size * 0.8
    centers = region.centers()
    d2 = ((cand[:, None, :] - centers[None, :, :]) ** 2).sum(axis=2)
    scores = (d2 <= config.score_radius**2) @ mass.ravel()
    robot_cell, _ = region.cell_of(np.asarray(robot_xy, float)[None])
    start = np.asarray(robot_xy, float)[:2]
    if not region.reachable[tuple(robot_cell[0])]:
        start = region.centers(
            cells[np.argmin(np.linalg.norm(region.centers(cells) - start, axis=1))][None]
        )[0]
    chosen = [start]
    for i in np.argsort(-scores, kind="stable"):
        if len(chosen) >= config.num_nodes:
            break
        if min(np.linalg.norm(cand[i] - c) for c in chosen) >= config.min_separation:
            chosen.append(cand[i])
    positions = np.array(chosen)
    node_cells, _ = region.cell_of(positions)
    dist_cells = floor_distances(region, node_cells)
    flat = np.ravel_multi_index(tuple(node_cells.T), region.shape)
    dist = dist_cells[:, flat]
    dist = np.where(np.isfinite(dist), dist, 1e6)
    k = len(positions)
    adj = degree_limited_edges(dist, config.degree)
    neighbors = [tuple(int(j) for j in np.flatnonzero(adj[i])) for i in range(k)]
    return TopoGraph(positions, neighbors, dist)
