"""What the recording and the report's pictures read from a search agent, whatever its kind.

A local agent (:class:`~genmos.local3d.agent.LocalSearchAgent`), a hierarchical one
(:class:`~genmos.global2d.hierarchy.HierarchicalSearch`) and a remote one
(:class:`~genmos.client.RemoteSearchAgent`) expose different parts of their state; every
function here returns what the agent has (or an empty result) and never raises for an agent
that lacks it, so a picture or a recording shows what can be shown.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Voxels:
    """Voxel centres (K, 3), their common size (m) and a value each (probability or 1)."""

    centres: np.ndarray
    size: float
    values: np.ndarray

    @staticmethod
    def empty() -> Voxels:
        return Voxels(np.zeros((0, 3)), 0.0, np.zeros(0))

    def __len__(self) -> int:
        return len(self.centres)


def _spacing(values: np.ndarray) -> float:
    u = np.unique(np.round(np.asarray(values, float), 6))
    d = np.diff(u)
    d = d[d > 1e-9]
    return float(d.min()) if d.size else 0.1


def is_hierarchical(agent) -> bool:
    return hasattr(agent, "beliefs2d") and hasattr(agent, "local_agents")


def active_local(agent):
    """The local agent that plans now: the agent itself (local), the active one (hierarchical)."""
    if is_hierarchical(agent):
        return getattr(agent, "active", None)
    return agent if hasattr(agent, "octree_beliefs") else None


def belief_3d(agent, object_id: str, level: int = 0) -> Voxels:
    """A target's 3D belief: a local agent's octree at ``level``; a hierarchical search's belief
    over the whole area (its coarse map; ``level`` ignored); a remote agent's ``object_belief``
    (which is 2D, z = 0, for a remote hierarchical search)."""
    try:
        if is_hierarchical(agent) and callable(getattr(agent, "belief3d", None)):
            centres, probs = agent.belief3d(object_id)
            return Voxels(np.asarray(centres), float(agent.map_grid.resolution), np.asarray(probs))
        if hasattr(agent, "octree_beliefs") and hasattr(agent, "grid"):
            centres, probs = agent.object_belief(object_id, level)
            return Voxels(np.asarray(centres), agent.grid.voxel_size(level), np.asarray(probs))
        centres, probs = agent.object_belief(object_id, level)
    except (KeyError, AttributeError, NotImplementedError, ValueError, RuntimeError):
        return Voxels.empty()
    centres = np.asarray(centres, dtype=float).reshape(-1, 3)
    probs = np.asarray(probs, dtype=float).reshape(-1)
    if not len(centres) or len(centres) != len(probs):
        return Voxels.empty()
    return Voxels(centres, min(_spacing(centres[:, 0]), _spacing(centres[:, 1])), probs)


def local_belief_3d(agent, object_id: str, level: int = 0) -> Voxels:
    """The active local search's 3D belief of a target (hierarchical: empty when none runs)."""
    local = active_local(agent)
    if local is None or local is agent:
        return belief_3d(agent, object_id, level) if local is agent else Voxels.empty()
    if object_id not in getattr(local, "octree_beliefs", {}):
        return Voxels.empty()
    return belief_3d(local, object_id, level)


def belief_2d(agent, object_id: str) -> tuple[np.ndarray, float, np.ndarray] | None:
    """A hierarchical search's 2D belief: (cell centres (K, 2), cell size, probabilities)."""
    if not is_hierarchical(agent) or object_id not in agent.beliefs2d:
        return None
    p = agent.beliefs2d[object_id].prob
    cells = np.argwhere(p > 0)
    return agent.region.centers(cells), float(agent.region.cell_size), p[tuple(cells.T)]


def occupied(agent) -> Voxels:
    """Occupied voxels of the agent's map: the area's coarse map (hierarchical) or the local
    octree; empty for a remote agent."""
    if is_hierarchical(agent):
        occ, grid = getattr(agent, "map_occ", None), getattr(agent, "map_grid", None)
    else:
        occ, grid = getattr(agent, "occupancy", None), getattr(agent, "grid", None)
    if occ is None or grid is None:
        return Voxels.empty()
    coords = occ.occupied_voxels(0)
    return Voxels(grid.center(coords, 0), grid.voxel_size(0), np.ones(len(coords)))


def local_boxes(agent) -> list[tuple[np.ndarray, np.ndarray, bool]]:
    """A hierarchical search's local regions: (lo, hi, active) of each."""
    if not is_hierarchical(agent):
        return []
    out = []
    for local in agent.local_agents.values():
        lo, hi = np.asarray(local.grid.lo, float), np.asarray(local.grid.hi, float)
        box = getattr(local.config, "region_box", None)
        if box is not None:
            lo, hi = np.asarray(box[0], float), np.asarray(box[1], float)
        out.append((lo, hi, local is agent.active))
    return out


def view_graph(agent) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """The view graph the agent plans on now: node positions (N, 3) and edges."""
    planner = active_local(agent) if is_hierarchical(agent) and agent.active else agent
    try:
        nodes = np.asarray(planner.view_graph_positions(), dtype=float).reshape(-1, 3)
        edges = list(planner.view_graph_edges()) if hasattr(planner, "view_graph_edges") else []
    except Exception:
        return np.zeros((0, 3)), []
    return nodes, [(int(a), int(b)) for a, b in edges]


def coarse_level(agent, max_side: int = 32) -> int:
    """The finest octree level of the (active) local agent with at most ``max_side`` voxels a
    side: what is read every step (a 128^3 belief read at level 2 is 32^3). 0 when there is
    no octree (hierarchical area belief, remote agents)."""
    local = active_local(agent)
    grid = getattr(local, "grid", None)
    if grid is None:
        return 0
    level = 0
    while grid.side(level) > max_side and level < grid.depth:
        level += 1
    return level


def top_mass(vox: Voxels, share: float = 0.95, cap: int = 4000) -> Voxels:
    """The fewest voxels holding ``share`` of the mass (at most ``cap``), most likely first."""
    if not len(vox):
        return vox
    order = np.argsort(-vox.values, kind="stable")
    total = vox.values.sum()
    if total <= 0:
        return Voxels.empty()
    csum = np.cumsum(vox.values[order]) / total
    n = min(int(np.searchsorted(csum, share) + 1), cap, len(order))
    keep = order[:n]
    return Voxels(vox.centres[keep], vox.size, vox.values[keep])
