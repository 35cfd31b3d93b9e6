"""TopoGraph: the 2D topological graph of view positions on reachable floor.

Like the 3D view graph: candidates on reachable cells, scored by the belief mass within a
radius, the best K kept greedily with a minimum separation (the robot's cell is node 0), joined
by a minimum spanning tree within the degree cap plus nearest neighbours. Edge costs are
shortest-path lengths along the floor (over the fine raster of the region's reachability), not
straight lines through furniture.

Only the K x K lengths between the nodes are worked out (:func:`node_distances`), on a raster of
at most :data:`PATH_PIXELS` pixels: the fine raster itself in a room or a small floor (exact), and
above that a sub-lattice of every f-th fine pixel (f a power of two), whose edges are fine paths
of the same length. The work per graph is then bounded whatever the area; the lengths are those
of paths on the fine raster, so never shorter than its shortest ones by more than the joins of
the cells to the lattice (2 sqrt 2 f fine pixels), and on the tiled lobby with its furniture at
most 10% + 5 lattice steps longer (``test_lattice_lengths_are_within_the_bound_*``); a passage
narrower than the lattice can see makes a longer detour, never an infinite one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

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


PATH_PIXELS = 2**16  # the most pixels the node-to-node shortest paths are worked out on


def coarsening(shape: tuple[int, int], budget: int = PATH_PIXELS) -> int:
    """The smallest power of two ``f`` for which ``shape`` coarsened by ``f`` has at most
    ``budget`` pixels."""
    f = 1
    while np.ceil(shape[0] / f) * np.ceil(shape[1] / f) > budget:
        f *= 2
    return f


def _octile(d: np.ndarray) -> np.ndarray:
    """The 8-connected length (in pixels) of offsets ``d`` (..., 2) with nothing in the way."""
    d = np.abs(d)
    lo, hi = np.minimum(d[..., 0], d[..., 1]), np.maximum(d[..., 0], d[..., 1])
    return (hi - lo) + lo * np.sqrt(2.0)


def lattice_graph(free: np.ndarray, f: int) -> tuple[coo_matrix, np.ndarray]:
    """The sub-lattice of every ``f``-th pixel of the ``free`` raster (offset ``f // 2``) as an
    8-connected graph in fine pixel units: lattice points on free pixels, joined when the
    ``f`` straight or diagonal fine steps between them are all on free pixels, so that each
    lattice edge is a fine path of the same length. Returns the graph and the lattice shape."""
    n = -(-np.array(free.shape) // f)
    h = f // 2
    big = np.zeros(tuple((n + 2) * f), bool)  # room for the steps past the raster's edge
    big[: free.shape[0], : free.shape[1]] = free
    ids = np.arange(n[0] * n[1]).reshape(tuple(n))
    rows, cols, w = [], [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
        ok = np.ones(tuple(n), bool)
        for k in range(f + 1):
            xs = np.arange(n[0]) * f + h + k * dx
            ys = np.arange(n[1]) * f + h + k * dy
            ok &= big[np.ix_(xs, np.clip(ys, 0, None))] & (ys >= 0)[None, :]
        xs = slice(0, n[0] - dx)
        ys = slice(max(0, -dy), n[1] - max(0, dy))
        ys2 = slice(ys.start + dy, ys.stop + dy)
        rows.append(ids[xs, ys][ok[xs, ys]])
        cols.append(ids[dx:, ys2][ok[xs, ys]])
        w.append(np.full(len(rows[-1]), np.hypot(dx, dy) * f))
    graph = coo_matrix(
        (np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(ids.size,) * 2
    )
    return graph, n


def _attach(main: np.ndarray, pix: np.ndarray, f: int) -> tuple[np.ndarray, np.ndarray]:
    """Per fine pixel (K, 2): the flat index of the nearest lattice point (of the 3 x 3 around
    it) in ``main`` (a bool per lattice point, lattice-shaped), and the octile offset to it in
    pixels; -1 where none is."""
    at = np.full(len(pix), -1, dtype=np.int64)
    off = np.zeros(len(pix))
    steps = np.stack(np.meshgrid(np.arange(-1, 2), np.arange(-1, 2), indexing="ij"), -1)
    for k, p in enumerate(pix):
        cand = (p - f // 2) // f + steps.reshape(-1, 2)
        ok = np.all((cand >= 0) & (cand < np.array(main.shape)), axis=1)
        cand = cand[ok][main[tuple(cand[ok].T)]]
        if len(cand):
            d = _octile(cand * f + f // 2 - p)
            i = int(np.argmin(d))  # the first of equals
            at[k], off[k] = np.ravel_multi_index(tuple(cand[i]), main.shape), d[i]
    return at, off


def node_distances(
    region: SearchRegion2D, cells: np.ndarray, budget: int = PATH_PIXELS
) -> np.ndarray:
    """Shortest path lengths (m) along the floor between the given reachable cells (K, 2): K x K.

    On the fine raster (as :func:`floor_distances`, the same numbers) when it has at most
    ``budget`` pixels; otherwise on the sub-lattice of every f-th fine pixel
    (:func:`lattice_graph`, f from :func:`coarsening`), each cell joined to the nearest lattice
    point of the lattice's largest connected piece (plus the octile length to it). A cell with
    no such point near it (beside a passage the lattice misses) takes its lengths from the fine
    raster, so that connected cells always get finite lengths. Unreachable pairs are inf.
    """
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    if region.fine_reachable is None:
        flat = np.ravel_multi_index(tuple(cells.T), region.shape)
        return floor_distances(region, cells)[:, flat]
    free = region.fine_reachable
    pix = region.fine_pixel(region.centers(cells))
    f = coarsening(free.shape, budget)
    if f == 1:
        ids = np.ravel_multi_index(tuple(pix.T), free.shape)
        dist = dijkstra(_grid_graph(free, region.fine).tocsr(), directed=False, indices=ids)
        dist = dist[:, ids]
    else:
        graph, shape = lattice_graph(free, f)
        graph = graph.tocsr()
        _, comp = connected_components(graph, directed=False)
        sizes = np.bincount(comp, weights=(graph.getnnz(axis=0) + graph.getnnz(axis=1)) > 0)
        main = (comp == np.argmax(sizes)).reshape(tuple(shape))
        at, off = _attach(main, pix, f)
        ok = at >= 0
        dist = np.full((len(cells), len(cells)), np.inf)
        if ok.any():
            d = dijkstra(graph, directed=False, indices=at[ok])[:, at[ok]]
            d = (d + off[ok][:, None] + off[ok][None, :]) * region.fine
            dist[np.ix_(ok, ok)] = d
        if not ok.all():  # exact for those nodes (and symmetric)
            ids = np.ravel_multi_index(tuple(pix.T), free.shape)
            graph = _grid_graph(free, region.fine).tocsr()
            fine = dijkstra(graph, directed=False, indices=ids[~ok])[:, ids]
            dist[~ok] = fine
            dist[:, ~ok] = fine.T
        dist = np.minimum(dist, dist.T)  # both are lengths of real paths
    reach = region.reachable[tuple(cells.T)]
    dist[~reach, :] = np.inf
    dist[:, ~reach] = np.inf
    dist[np.arange(len(cells)), np.arange(len(cells))] = 0.0
    return dist


def coverage_dropped(covered: float, sampled: float, threshold: float) -> bool:
    """Whether a graph whose views cover the share ``covered`` of the unfound belief, and
    covered ``sampled`` when it was sampled, is stale: its coverage has fallen below
    ``threshold`` of what it was. Relative, not absolute: in an area much larger than what a
    dozen nodes see, no graph covers ``threshold`` of the belief, and an absolute test would
    resample at every plan (a graph that covered everything is resampled below ``threshold``,
    as before). A graph that covers none of the belief is always stale."""
    return covered <= 0.0 or covered < threshold * sampled


def disc_index(region: SearchRegion2D, xy: np.ndarray, radius: float):
    """Per point (N, 2), the cells whose centres lie within ``radius`` of it, as flat cell
    indices (N, S) and a bool mask (N, S) of the ones that count (the rest are padding). Only
    the window of cells around each point is looked at, so the work is the points' (each a disc
    of cells), not the area's."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    w = int(np.ceil(radius / region.cell_size)) + 1
    steps = np.stack(np.meshgrid(np.arange(-w, w + 1), np.arange(-w, w + 1), indexing="ij"), -1)
    base = np.floor((xy - region.origin) / region.cell_size).astype(np.int64)
    idx = base[:, None, :] + steps.reshape(1, -1, 2)  # (N, S, 2)
    inside = np.all((idx >= 0) & (idx < np.array(region.shape)), axis=2)
    idx = np.where(inside[..., None], idx, 0)
    d2 = ((xy[:, None, :] - region.centers(idx.reshape(-1, 2)).reshape(idx.shape)) ** 2).sum(2)
    flat = np.ravel_multi_index((idx[..., 0], idx[..., 1]), region.shape)
    return flat, inside & (d2 <= radius**2)


def mass_within(region: SearchRegion2D, xy: np.ndarray, mass: np.ndarray, radius: float):
    """Per point (N, 2), the ``mass`` [ix, iy] of the cells whose centres lie within ``radius``
    of it (:func:`disc_index`)."""
    flat, near = disc_index(region, xy, radius)
    return np.where(near, np.asarray(mass, float).ravel()[flat], 0.0).sum(axis=1)


def coverage_nodes(
    region: SearchRegion2D, cand: np.ndarray, mass: np.ndarray, start, config: GraphConfig2D
) -> np.ndarray:
    """Node positions by greedy coverage: ``start`` first, then, up to ``config.num_nodes``,
    the candidate (N, 2) at least ``min_separation`` from every node whose disc of
    ``score_radius`` holds the most ``mass`` no node's disc holds yet (ties: the first; once
    everything is covered, the first candidate far enough from the nodes). The discs are
    :func:`mass_within`'s, found once."""
    left = np.asarray(mass, float).ravel().copy()
    r, sep = config.score_radius, config.min_separation
    flat, near = disc_index(region, cand, r)
    chosen = [np.asarray(start, float)[:2]]
    start_flat, start_near = disc_index(region, chosen[0], r)
    left[start_flat[start_near]] = 0.0
    ok = np.linalg.norm(cand - chosen[0], axis=1) >= sep
    while len(chosen) < config.num_nodes and ok.any():
        gain = np.where(ok, np.where(near, left[flat], 0.0).sum(axis=1), -1.0)
        i = int(np.argmax(gain))
        chosen.append(cand[i])
        left[flat[i][near[i]]] = 0.0
        ok &= np.linalg.norm(cand - cand[i], axis=1) >= sep
    return np.array(chosen)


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
    scores = mass_within(region, cand, mass, config.score_radius)
    robot_cell, _ = region.cell_of(np.asarray(robot_xy, float)[None])
    start = np.asarray(robot_xy, float)[:2]
    if not region.reachable[tuple(robot_cell[0])]:
        start = region.centers(
            cells[np.argmin(np.linalg.norm(region.centers(cells) - start, axis=1))][None]
        )[0]
    if config.selection == "coverage":
        positions = coverage_nodes(region, cand, mass, start, config)
    else:
        chosen = [start]
        for i in np.argsort(-scores, kind="stable"):
            if len(chosen) >= config.num_nodes:
                break
            if min(np.linalg.norm(cand[i] - c) for c in chosen) >= config.min_separation:
                chosen.append(cand[i])
        positions = np.array(chosen)
    node_cells, _ = region.cell_of(positions)
    dist = node_distances(region, node_cells)
    dist = np.where(np.isfinite(dist), dist, 1e6)
    k = len(positions)
    adj = degree_limited_edges(dist, config.degree)
    neighbors = [tuple(int(j) for j in np.flatnonzero(adj[i])) for i in range(k)]
    return TopoGraph(positions, neighbors, dist)
