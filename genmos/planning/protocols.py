"""What a search level must provide to be planned on (the 3D local and the 2D global searches
implement these; nothing here imports either level).

- :class:`Graph`: the nodes the robot moves between, their neighbours and path lengths.
- :class:`Views`: the views at the nodes and the robot's current one, with the visibility table
  (per view, a byte per cell of the level: what it sees, and what Find counts).
- :class:`ViewTable`: the current view and what the nodes' views see, derived once for both
  levels' view sets.
- :class:`CellBelief`: one target's belief over the level's cells (voxels, floor cells).
- :class:`Motion` and :class:`PlannerSettings`: the robot's speeds, the planner's parameters.
"""

from __future__ import annotations

from functools import cached_property
from typing import Protocol

import numpy as np


class Graph(Protocol):
    positions: np.ndarray  # (K, d) node positions
    neighbors: list  # per node, the neighbouring nodes
    path_length: np.ndarray  # (K, K) shortest path lengths (m)

    def __len__(self) -> int: ...


class Views(Protocol):
    """Per view (the nodes' views, then the current one): pose direction, node, table rows."""

    directions: np.ndarray  # (V, 3) unit view axes
    node_of: np.ndarray  # (V,) node of each view
    visible: np.ndarray  # (V, n_cells) bool: what each view sees
    rows: list[bytes]  # the same (or detection probabilities x 255) as bytes, one per view
    find_rows: list[bytes] | None  # what Find counts from each view (None: rows)
    best_view: np.ndarray  # (K, n_cells) the view at each node that best faces each cell
    level: int  # the level of the cells the beliefs are read at (0 for a flat level)

    @property
    def current(self) -> int: ...

    @property
    def seen_by_nodes(self) -> np.ndarray: ...

    def flat_index(self, cells: np.ndarray) -> np.ndarray: ...


class ViewTable:
    """What every level's views derive the same way from their poses and visibility table (a
    level's view set may inherit it): the current view, and what the nodes' views see.

    The node views' rows never change after the build (only the current view's row is
    refreshed), so :attr:`seen_by_nodes` is computed once per view set."""

    poses: list
    visible: np.ndarray

    @property
    def current(self) -> int:
        """The robot's current view: the last, after the nodes' views."""
        return len(self.poses) - 1

    @cached_property
    def seen_by_nodes(self) -> np.ndarray:
        """Bool over the cells: seen by some node view (the current view left out)."""
        return self.visible[:-1].any(axis=0)


class CellBelief(Protocol):
    """One target's belief over the level's cells."""

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray: ...

    def dense(self, level: int = 0) -> np.ndarray: ...


class Motion(Protocol):
    speed: float  # m/s
    turn_speed: float  # rad/s


class PlannerSettings(Protocol):
    kind: str
    num_sims: int
    max_depth: int
    planning_time: float
    discount: float
    exploration_const: float
    implicit_look: str
    turn_in_place: bool
