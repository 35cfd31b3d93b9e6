"""The hand-back look: one frame a local search's box still owes its raised surfaces.

A local search hands back to the global level when its box's mass or its step budget is spent.
Its planner weighs every view by the belief it sees, so a box whose floor holds most of the
mass can end without one look at a small raised surface in it (a low table top: 16 voxels
against the ~100 a steep floor look covers), and the global level may never come back.
:func:`handback_view` picks, from the ending search's views, the one that sees the most of
the belief over its raised voxels (those at least ``min_height`` over the box's floor); the
hierarchy takes that frame before it plans globally, if the view sees at least ``share`` of
what the box still holds (and, with ``max_distance``, is that near the robot) (:class:`~genmos.global2d.config.HandbackLook`).
"""

from __future__ import annotations

import numpy as np


def raised_voxels(centers_z: np.ndarray, floor_z: float, min_height: float) -> np.ndarray:
    """Bool, one per voxel: its centre (``centers_z``, world z) at least ``min_height`` over
    ``floor_z``."""
    return np.asarray(centers_z, float) >= float(floor_z) + float(min_height)


def handback_view(
    visible: np.ndarray,
    mass: np.ndarray,
    raised: np.ndarray,
    share: float,
    allowed: np.ndarray | None = None,
) -> int | None:
    """The node view (a row of ``visible`` but the last, which is the current pose's) that sees
    the most of ``mass`` over the ``raised`` voxels, if what it sees there is at least
    ``share`` of ``mass``'s total; None otherwise (ties: the lowest index).

    ``visible``: bool (V, n) per view, what it sees; ``mass``: (n,) the unfound belief per
    voxel; ``raised``: bool (n,); ``allowed``: bool (V - 1,), the node views that may be
    taken (None: all)."""
    visible = np.asarray(visible, bool)
    mass = np.asarray(mass, float)
    if visible.ndim != 2 or visible.shape[1] != mass.size or np.shape(raised) != mass.shape:
        raise ValueError(
            f"handback_view: visible {visible.shape}, mass {mass.shape} and raised "
            f"{np.shape(raised)} must agree on the voxels"
        )
    total = float(mass.sum())
    if len(visible) < 2 or total <= 0.0:
        return None
    seen = visible[:-1].astype(float) @ np.where(raised, mass, 0.0)
    if allowed is not None:
        if np.shape(allowed) != seen.shape:
            raise ValueError(
                f"handback_view: allowed {np.shape(allowed)} must have one entry per node view "
                f"{seen.shape}"
            )
        seen = np.where(allowed, seen, 0.0)
    best = int(np.argmax(seen))
    return best if seen[best] >= share * total and seen[best] > 0.0 else None
