"""How much memory a robot's session may take: the estimate of an agent config, and the bounds.

A CreateAgent config fixes the size of what the agent will allocate (the octree, its views,
the planning tables), so the server can refuse an oversized one up front, with the estimate in
the message, instead of failing (or aborting) once the map arrives. ``genmos serve
--max-session-mb`` bounds one session; ``--max-total-mb`` bounds all sessions together (the
number of robots times their memory).

The estimate is a model calibrated on measured peaks of a local agent's build, first plan and
update (tracemalloc: octree 32 -> 105 MB, 128 -> 270 MB for one target) and rounded up: a fixed
part, the view tables at the planning level (at most 32 cells a side, one row per view), and
per-voxel work at the finest level, plus a dense belief per target.
"""

from __future__ import annotations

import os
from typing import Any

from genmos.local3d.config import DEFAULT_HEADINGS
from genmos.local3d.views import directions_per_node

MIB = 1 << 20
DEFAULT_SESSION_MB = 4096
BASE_BYTES = 64 * MIB  # code, the candidate scoring, small tables
PER_VOXEL_BYTES = 96  # occupancy, visibility and priors at level 0, peak
PER_TARGET_VOXEL_BYTES = 8  # a target's dense float64 belief at level 0
VIEW_BYTES_PER_CELL = 4  # visible, Find cone and best-view tables per view and cell
PLANNING_MAX_SIDE = 32  # genmos.local3d.views.planning_level


def local_agent_bytes(
    octree_size: int,
    targets: int,
    num_nodes: int,
    headings: int = DEFAULT_HEADINGS,
    belief_looks: int = 0,
) -> int:
    """Estimated peak bytes of a local 3D search of ``octree_size`` voxels a side, whose view
    graph nodes have ``headings`` x 5 fixed views and ``belief_looks`` more each."""
    voxels = int(octree_size) ** 3
    side = min(int(octree_size), PLANNING_MAX_SIDE)
    per_node = directions_per_node(int(headings)) + int(belief_looks)
    views = (int(num_nodes) * per_node + 1) * side**3 * VIEW_BYTES_PER_CELL
    return BASE_BYTES + views + voxels * (PER_VOXEL_BYTES + PER_TARGET_VOXEL_BYTES * int(targets))


def agent_spec_bytes(spec: Any) -> int:
    """The estimate for a mission AgentSpec (local, or hierarchical with its local octrees)."""
    search = spec.search
    if search.mode == "hierarchical" and search.hierarchical is not None:
        size = search.hierarchical.local_octree_size
    else:
        size = search.octree_size
    vg = search.view_graph
    return local_agent_bytes(size, len(spec.targets), vg.num_nodes, vg.headings, vg.belief_looks)


def default_total_mb() -> int:
    """Three quarters of this machine's memory (4 GiB if it cannot be read)."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 4096
    return max(256, int(total * 0.75) // MIB)


def check_session_bytes(estimate: int, max_session_bytes: int) -> None:
    """ValueError, with the estimate and the bound, when one session would be too large."""
    if estimate > max_session_bytes:
        raise ValueError(
            f"config: this agent would need about {estimate / MIB:,.0f} MiB (octree, views and "
            f"tables), more than the {max_session_bytes / MIB:,.0f} MiB a session may use on "
            "this server: choose a smaller search.octree_size (or fewer view_graph.num_nodes), "
            "or start the server with a larger --max-session-mb"
        )
