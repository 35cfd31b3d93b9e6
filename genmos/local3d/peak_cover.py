"""Peak cover: a view-graph node for the belief peak that no node of the graph can see.

The graph's nodes are the best-scored candidates, each scored by all the belief mass it could
see (:func:`~genmos.local3d.view_graph.sample_view_graph`). A small pocket of high belief that
only a few positions see (a shelf top above most camera heights) scores low beside the room's
large open volumes, and can stay out of every view of every graph: its belief then stays at
the peak, and the search spends its time elsewhere. :func:`peak_node` proposes one more node,
the free position that sees the most of that unseen peak (``view_graph.cover_peak`` of them
are added in turn by the local search agent to every graph but its first, each after the
views are rebuilt).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import ViewGraphConfig
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.view_graph import candidate_positions
from genmos.local3d.visibility import visible_mass

#: a planning voxel counts as part of the peak when its mass is at least this share of the
#: highest voxel's
PEAK_SHARE = 0.5
CANDIDATES = 500  # free positions drawn to choose the node from


def unseen_peak(mass: np.ndarray, seen: np.ndarray, share: float = PEAK_SHARE) -> np.ndarray:
    """``mass`` (flat, per planning voxel) kept where no view sees it (``seen`` False) and it
    is at least ``share`` of the highest voxel's mass; zero elsewhere."""
    mass = np.asarray(mass, dtype=float)
    if mass.size == 0 or mass.max() <= 0:
        return np.zeros_like(mass)
    return np.where(~np.asarray(seen, bool) & (mass >= share * mass.max()), mass, 0.0)


def peak_node(
    grid: VoxelGrid,
    occupancy: OccupancyOctree,
    free: np.ndarray,
    mass: np.ndarray,
    seen: np.ndarray,
    level: int,
    camera: FrustumCamera,
    config: ViewGraphConfig,
    rng: np.random.Generator,
    reachable: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray | None:
    """The position (world, (3,)) within the view graph's height band where ``free`` holds (the
    region's free space at the finest level, as :func:`~genmos.local3d.view_graph.free_space`
    gives it, cut to the region's footprint) that sees the most of the unseen peak
    (:func:`unseen_peak` of ``mass`` and ``seen``, flat over ``level``'s voxels) within the
    camera's range, in line of sight; None when the peak is seen or no position sees it."""
    hot = unseen_peak(mass, seen)
    if not hot.any():
        return None
    cand = candidate_positions(grid, free, config.height_range, CANDIDATES, rng, reachable)
    if not len(cand):
        return None
    scores = visible_mass(
        np.ascontiguousarray(occupancy.dense(level)),
        grid.lo,
        grid.voxel_size(level),
        cand,
        np.ascontiguousarray(hot),
        camera.near,
        camera.far,
    )
    best = int(np.argmax(scores))
    return cand[best].copy() if scores[best] > 0 else None
