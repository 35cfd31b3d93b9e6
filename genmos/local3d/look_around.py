"""Look-around: the chain of looks the planner can take at one node before it leaves it.

A Move is followed by one implicit Look, the view of the node that sees the most belief mass.
Within one plan that look is fixed, so a turn in place after it looks the same way again and
gains nothing: the planner valued a node by one look, left after it, and came back later for
the others (the slowest occupancy-32 trials spent about a third of their robot time going back
to positions already visited). :func:`look_chains` gives each node's looks in turn, each the
view that sees the most of what the looks before it left unseen, as a map from a look to the
next one; the planner's model takes the next look on a turn in place
(``planner.look_around``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse


def look_chains(
    look_matrix: scipy.sparse.csr_matrix,
    visible: np.ndarray,
    mass: np.ndarray,
    first: list[int],
    n_looks: int,
    exclude: np.ndarray | None = None,
    min_share: float = 0.0,
) -> dict[int, int]:
    """Per node, ``n_looks`` looks chained greedily: ``first[n]`` (the node's first look),
    then each time the node's view with the highest ``look_matrix`` score of the mass no look
    before it saw (``visible``: bool rows of the node views over the voxels). Views where
    ``exclude`` is set (one per node view), or already in the chain, are not chosen; a look
    that would add no mass ends the node's chain, and so does one whose score is below
    ``min_share`` times the first look's (a turn that sees little of what the node's own look
    saw is not worth chaining: it makes every node worth lingering at). Returns {look: the
    next look}."""
    n_nodes = len(first)
    if n_looks < 1:
        raise ValueError(f"look_around: expected at least 1 look, got {n_looks}")
    if not 0.0 <= min_share <= 1.0:
        raise ValueError(f"look_around_share: expected a share in [0, 1], got {min_share}")
    if n_nodes == 0 or n_looks == 1:
        return {}
    d = look_matrix.shape[0] // n_nodes
    mass = np.asarray(mass, dtype=float)
    chains: dict[int, int] = {}
    for n in range(n_nodes):
        block = slice(n * d, (n + 1) * d)
        taken = np.zeros(d, dtype=bool)
        if exclude is not None:
            taken |= np.asarray(exclude[block], bool)
        residual = mass.copy()
        look = first[n]
        floor = min_share * float(np.asarray(look_matrix[look] @ mass).ravel()[0])
        for _ in range(n_looks - 1):
            taken[look - n * d] = True
            residual[np.asarray(visible[look], bool)] = 0.0
            scores = np.asarray(look_matrix[block] @ residual, dtype=float).ravel()
            scores[taken] = -np.inf
            nxt = int(np.argmax(scores))
            if not scores[nxt] > 0 or scores[nxt] < floor:
                break
            chains[look] = n * d + nxt
            look = n * d + nxt
    return chains
