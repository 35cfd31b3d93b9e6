"""ViewGraph: the belief-dependent graph of camera positions the planner moves between.

Paper section IV-C. Candidate positions are drawn in the free, reachable part of the region
(camera height band, obstacles inflated); each is scored by the belief mass around it, read at a
coarse octree level; the best K are kept greedily with a minimum separation (the robot's own
position is always node 0), and edges join them into one connected graph of limited degree:
a minimum spanning tree under the degree cap first (connectivity), then nearest neighbours up to
the degree bound.

The graph is resampled when the belief mass the nodes cover drops below a threshold; every
resample draws fresh candidates from the agent's generator (the reference implementation drew
the same candidates each time from a fixed seed).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from genmos.local3d.config import ViewGraphConfig
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.visibility import visible_mass


@dataclass
class ViewGraph:
    """Node positions (K, 3) world, an adjacency list, edge lengths and all-pairs path lengths."""

    positions: np.ndarray
    neighbors: list[tuple[int, ...]]
    path_length: np.ndarray  # (K, K) shortest path length along edges (m)

    def __len__(self) -> int:
        return len(self.positions)

    @property
    def edges(self) -> list[tuple[int, int]]:
        return sorted({(min(i, j), max(i, j)) for i, ns in enumerate(self.neighbors) for j in ns})

    def nearest(self, position: np.ndarray) -> int:
        return int(np.argmin(np.linalg.norm(self.positions - np.asarray(position), axis=1)))

    def is_connected(self) -> bool:
        return bool(np.all(np.isfinite(self.path_length)))


def free_space(grid: VoxelGrid, occupancy: OccupancyOctree, inflation: float) -> np.ndarray:
    """Ground voxels [x, y, z] that are not within ``inflation`` metres of an obstacle.

    The inflated obstacles are cached by ``occupancy`` until its map changes, so resampling the
    graph over an unchanged map does not recompute them.
    """
    return ~occupancy.inflated(inflation)


def belief_mass_grid(beliefs, level: int) -> np.ndarray:
    """Sum over targets of the probability of every node at ``level`` (an array [x, y, z])."""
    total = None
    for belief in beliefs:
        dense = belief.dense(level)
        total = dense if total is None else total + dense
    return total


def _mass_near(
    points: np.ndarray, centers: np.ndarray, mass: np.ndarray, radius: float
) -> np.ndarray:
    """For each point, the mass of coarse cells whose centre is within ``radius``."""
    d2 = ((points[:, None, :] - centers[None, :, :]) ** 2).sum(axis=2)
    return (d2 <= radius * radius) @ mass


def coverage(
    positions: np.ndarray, grid: VoxelGrid, mass: np.ndarray, level: int, radius: float
) -> float:
    """Belief mass (averaged over targets when ``mass`` sums them) within ``radius`` of any node."""
    centers = grid.center(np.argwhere(np.ones(mass.shape, bool)), level)
    d2 = ((centers[:, None, :] - positions[None, :, :]) ** 2).sum(axis=2)
    covered = (d2 <= radius * radius).any(axis=1)
    return float(mass.ravel()[covered].sum() / max(mass.sum(), 1e-300))


def candidate_positions(
    grid: VoxelGrid,
    free: np.ndarray,
    height_range: tuple[float, float],
    count: int,
    rng: np.random.Generator,
    reachable: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """``count`` positions drawn uniformly in the grid's box within ``height_range``
    (``view_graph.height_range``), kept where ``free`` (finest-level voxels) holds and
    ``reachable`` (a filter on world positions (N, 3) -> bool) agrees; (M, 3), contiguous."""
    lo, hi = grid.lo.copy(), grid.hi.copy()
    zlo, zhi = height_range
    lo[2], hi[2] = max(lo[2], zlo), min(hi[2], zhi)
    if hi[2] <= lo[2]:
        raise ValueError(
            f"view_graph.height_range {height_range} is outside the octree's heights "
            f"[{grid.lo[2]:.2f}, {grid.hi[2]:.2f}] m"
        )
    cand = lo + rng.random((count, 3)) * (hi - lo)
    idx, inside = grid.to_voxel(cand)
    ok = inside.copy()
    ok[inside] = free[tuple(idx[inside].T)]
    if reachable is not None and ok.any():
        ok[ok] = reachable(cand[ok])
    return np.ascontiguousarray(cand[ok])


def sample_view_graph(
    grid: VoxelGrid,
    occupancy: OccupancyOctree,
    beliefs,
    robot_position: np.ndarray,
    config: ViewGraphConfig,
    rng: np.random.Generator,
    region_mask: np.ndarray | None = None,
    reachable: Callable[[np.ndarray], np.ndarray] | None = None,
) -> ViewGraph:
    """Sample a belief-dependent view graph (node 0 is the robot's position).

    Args:
        beliefs: the targets' OctreeBeliefs (their summed mass scores candidates).
        region_mask: ground voxels of the search region; candidates must lie in its (x, y)
            footprint. ``None``: the whole grid.
        reachable: optional filter on world positions (N, 3) -> bool, e.g. a robot's floor map.
    """
    free = free_space(grid, occupancy, config.inflation)
    if region_mask is not None:
        footprint = region_mask.any(axis=2)
        free &= footprint[:, :, None]
    cand = candidate_positions(
        grid, free, config.height_range, config.num_candidates, rng, reachable
    )

    level = min(config.score_level, grid.depth)
    level = max(level, grid.depth - 4)  # keep the coarse grid at most 16^3 cells
    mass = belief_mass_grid(beliefs, level).ravel()
    centers = grid.center(np.argwhere(np.ones((grid.side(level),) * 3, bool)), level)
    if not len(cand):
        scores = np.zeros(0)
    elif config.score_by == "visible":
        scores = visible_mass(
            np.ascontiguousarray(occupancy.dense(level)),
            grid.lo,
            grid.voxel_size(level),
            np.ascontiguousarray(cand),
            np.ascontiguousarray(mass, dtype=np.float64),
            0.0,
            config.score_radius,
        )
    elif config.score_by == "near":
        scores = _mass_near(cand, centers, mass, config.score_radius)
    else:
        raise ValueError(
            f"view_graph.score_by: expected 'visible' or 'near', got {config.score_by!r}"
        )

    chosen = [np.asarray(robot_position, dtype=float)]
    order = np.argsort(-scores, kind="stable")
    high = int(chosen[0][2] >= config.high_min_height)
    for i in order:
        if len(chosen) >= config.num_nodes:
            break
        p = cand[i]
        is_high = p[2] >= config.high_min_height
        # the last free slots are kept for high nodes until view_graph.high_nodes are in
        if not is_high and config.num_nodes - len(chosen) <= config.high_nodes - high:
            continue
        if min(np.linalg.norm(p - c) for c in chosen) >= config.min_separation:
            chosen.append(p)
            high += int(is_high)
    positions = np.array(chosen)
    return connect(positions, config.degree, occupancy, free)


def degree_limited_edges(weight: np.ndarray, degree: tuple[int, int]) -> np.ndarray:
    """Adjacency (K, K) for nodes with pairwise ``weight``: the minimum spanning tree under the
    degree cap ``degree[1]``, then nearest neighbours until each node has ``degree[0]`` edges
    (never past the cap). Shared by the 3D view graph and the 2D topological graph."""
    k = len(weight)
    adj = np.zeros((k, k), dtype=bool)
    lo_deg, hi_deg = degree
    _spanning_tree(weight, hi_deg, adj)
    for i in range(k):  # K <= ~20 nodes
        for j in np.argsort(weight[i]):
            if adj[i].sum() >= lo_deg:
                break
            if j != i and not adj[i, j] and adj[j].sum() < hi_deg:
                adj[i, j] = adj[j, i] = True
    return adj


def _segment_free(a: np.ndarray, b: np.ndarray, grid: VoxelGrid, free: np.ndarray) -> bool:
    n = max(int(np.ceil(np.linalg.norm(b - a) / (grid.resolution / 2))), 2)
    pts = a + np.linspace(0, 1, n)[:, None] * (b - a)
    idx, inside = grid.to_voxel(pts)
    return bool(np.all(free[tuple(idx[inside].T)]))


def _spanning_tree(weight: np.ndarray, max_degree: int, adj: np.ndarray) -> None:
    """Add to ``adj`` a spanning tree of the complete graph ``weight`` with degrees <= ``max_degree``.

    Kruskal's algorithm that skips edges at full nodes: it is the minimum spanning tree whenever
    that tree respects the cap, and always spans when ``max_degree >= 2`` (every tree has an
    unsaturated leaf, so two components can always be joined). With a cap below 2 the skipped
    edges join what is left: connectivity comes first.
    """
    k = len(weight)
    parent = list(range(k))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    iu, ju = np.triu_indices(k, 1)
    skipped = []
    for e in np.argsort(weight[iu, ju], kind="stable"):
        i, j = int(iu[e]), int(ju[e])
        ri, rj = root(i), root(j)
        if ri == rj:
            continue
        if adj[i].sum() >= max_degree or adj[j].sum() >= max_degree:
            skipped.append((i, j))
            continue
        parent[ri] = rj
        adj[i, j] = adj[j, i] = True
    for i, j in skipped:
        ri, rj = root(i), root(j)
        if ri != rj:
            parent[ri] = rj
            adj[i, j] = adj[j, i] = True


def connect(
    positions: np.ndarray,
    degree: tuple[int, int],
    occupancy: OccupancyOctree | None = None,
    free: np.ndarray | None = None,
) -> ViewGraph:
    """Edges for the nodes: a spanning tree (so the graph is connected) plus nearest neighbours.

    Edges through obstacles cost double (the robot must go around), so the tree prefers free
    ones. The tree is the minimum spanning tree under the degree cap ``degree[1]`` (see
    :func:`_spanning_tree`); then nodes get nearest-neighbour edges until they have ``degree[0]``
    edges, never adding one to a node that already has ``degree[1]``.
    """
    k = len(positions)
    dist = np.linalg.norm(positions[:, None, :] - positions[None, :, :], axis=2)
    weight = dist.copy()
    if occupancy is not None and free is not None:
        for i in range(k):  # K <= ~20 nodes: K^2/2 segment checks, each vectorised
            for j in range(i + 1, k):
                if not _segment_free(positions[i], positions[j], occupancy.grid, free):
                    weight[i, j] = weight[j, i] = 2 * dist[i, j]
    adj = degree_limited_edges(weight, degree)
    neighbors = [tuple(int(j) for j in np.flatnonzero(adj[i])) for i in range(k)]
    # sparse, so that an edge of length 0 (coincident nodes) is still an edge: a dense matrix
    # treats (near-)zero entries as missing edges
    i, j = np.nonzero(adj)
    lengths = shortest_path(csr_matrix((weight[i, j], (i, j)), shape=(k, k)), directed=False)
    return ViewGraph(positions, neighbors, lengths)
