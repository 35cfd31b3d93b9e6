"""OctreeBelief: the belief over one target's location in a cube of ground voxels.

Semantics follow the GenMOS paper (section "Octree Belief"): ``Val(g^l)`` is stored at every
level as the sum of its ground cells; a ground cell never inserted has the *default value*
(``default_value``, 1 unless a region prior says otherwise); a node inserted with
:meth:`OctreeBelief.set_values` gets an *initial value*; the normaliser is the root's value, so
``b(g^l) = Val(g^l) / Val(root)``. Children equal to their default are pruned.

Everything is exact (up to float rounding) and numerically safe: values are kept in log space
on a :class:`~genmos.local3d.octree.LinearOctree`, and after each update the internal scale is
re-centred (the paper's ``Val`` are still available as :meth:`log_value`). Sampling is exact:
a searchsorted on the cumulative leaf masses, O(log |G|) each, and batched for planners.
"""

from __future__ import annotations

import numpy as np

from genmos.local3d import morton
from genmos.local3d.octree import LinearOctree


def _as_coords(coords: np.ndarray | tuple) -> np.ndarray:
    coords = np.asarray(coords)
    return coords.reshape(1, 3) if coords.shape == (3,) else coords


class OctreeBelief:
    """Belief over a target's location in a cube of ``size**3`` ground voxels.

    Args:
        size: voxels per side, a power of two (up to 1024).
        default_value: value of every not-yet-inserted ground voxel (> 0). A region prior with
            zeros outside the region is built with :func:`genmos.local3d.prior.region_belief`.
    """

    def __init__(self, size: int, default_value: float = 1.0, *, tree: LinearOctree | None = None):
        if tree is None:
            if not (np.isfinite(default_value) and default_value > 0):
                raise ValueError(
                    f"default_value must be a positive finite number, got {default_value}"
                )
            tree = LinearOctree(size, float(np.log(default_value)))
        self.tree = tree
        self.size = tree.size
        self.depth = tree.depth
        self._log_scale = 0.0  # paper's log Val = tree log value + _log_scale
        self._cum: np.ndarray | None = None
        self._recentre()

    # ----------------------------------------------------------------------------- values
    @property
    def log_normalizer(self) -> float:
        """log Val(root): the paper's normaliser, in log space."""
        return self._log_total + self._log_scale

    def log_value(self, level: int, coords: np.ndarray) -> np.ndarray:
        """log Val(g^l) of each node at (N, 3) ``coords`` of ``level``."""
        codes = self.tree.node_codes(level, _as_coords(coords))
        return self.tree.log_mass(level, codes) + self._log_scale

    def log_prob(self, level: int, coords: np.ndarray) -> np.ndarray:
        codes = self.tree.node_codes(level, _as_coords(coords))
        return self.tree.log_mass(level, codes) - self._log_total

    def prob(self, level: int, coords: np.ndarray) -> np.ndarray:
        """Exact probability that the target is in each node (level, coords)."""
        return np.exp(self.log_prob(level, coords))

    def dense(self, level: int = 0) -> np.ndarray:
        """Probability of every node at ``level`` as an array indexed [x, y, z] (sums to 1)."""
        return np.exp(self.tree.dense_log_mass(level) - self._log_total)

    def mode(self, level: int = 0) -> tuple[np.ndarray, float]:
        """The most likely node at ``level`` (coords) and its probability."""
        if level == 0:
            best = int(np.argmax(self.tree.logd))  # the densest leaf holds the densest voxel
            coords = morton.decode(self.tree.starts[best : best + 1])[0]
            return coords, float(np.exp(self.tree.logd[best] - self._log_total))
        grid = self.dense(level)
        idx = np.unravel_index(int(np.argmax(grid)), grid.shape)
        return np.array(idx), float(grid[idx])

    @property
    def num_leaves(self) -> int:
        return self.tree.num_leaves

    @property
    def nbytes(self) -> int:
        return self.tree.nbytes

    # ----------------------------------------------------------------------------- editing
    def set_values(self, level: int, coords: np.ndarray, values: np.ndarray | float) -> None:
        """Insert nodes with initial values Val_1 (each spread evenly over its ground cells).

        A value of 0 excludes the node from the search space. Raises ValueError (and changes
        nothing) if the values would leave no voxel with a non-zero value.
        """
        values = np.broadcast_to(np.asarray(values, dtype=np.float64), (len(_as_coords(coords)),))
        if not np.all(np.isfinite(values) & (values >= 0)):
            raise ValueError("values must be finite and >= 0")
        codes = self.tree.node_codes(level, _as_coords(coords))
        with np.errstate(divide="ignore"):
            logd = np.log(values) - level * np.log(8.0) - self._log_scale
        # Only zeros can empty the belief; keep the old leaves then, so a refused call is a no-op.
        backup = self.tree.copy() if np.any(values == 0) else None
        self.tree.assign_log(level, codes, logd)
        if backup is not None and not np.isfinite(self.tree.logd).any():
            self.tree.starts, self.tree.levels, self.tree.logd = (
                backup.starts,
                backup.levels,
                backup.logd,
            )
            raise ValueError(
                "set_values would give every voxel the value 0 (the belief would have no mass); "
                "keep at least one node of the search region > 0"
            )
        self._recentre()

    def update(self, level: int, coords: np.ndarray, factors: np.ndarray | float) -> None:
        """Multiply Val of each node (level, coords) by its factor (> 0): the belief update.

        Nodes may be given at any level; a repeated node is multiplied repeatedly.
        O(|V| log |G|) plus one vectorised pass over the leaves.
        """
        coords = _as_coords(coords)
        factors = np.broadcast_to(np.asarray(factors, dtype=np.float64), (len(coords),))
        if not np.all(np.isfinite(factors) & (factors > 0)):
            raise ValueError("update factors must be finite and > 0 (alpha, beta, gamma > 0)")
        if len(coords) == 0:
            return
        self.update_codes(level, self.tree.node_codes(level, coords), factors)

    def update_codes(self, level: int, codes: np.ndarray, factors: np.ndarray | float) -> None:
        """:meth:`update` for nodes given by Morton code (no validation: for internal callers)."""
        self.tree.add_log(level, codes, np.log(np.asarray(factors, dtype=np.float64)))
        self._recentre()

    def copy(self) -> OctreeBelief:
        other = OctreeBelief(self.size, tree=self.tree.copy())
        other._log_scale = self._log_scale
        return other

    def _recentre(self) -> None:
        """Keep the stored log densities near 0 so no exp() ever overflows."""
        finite = self.tree.logd[np.isfinite(self.tree.logd)]
        if finite.size == 0:
            raise ValueError(
                "the belief has no mass: every voxel has value 0 (empty search region?)"
            )
        top = float(finite.max())
        if top != 0.0:
            self.tree.shift(-top)
            self._log_scale += top
        self._log_total = self.tree.log_total()
        self._cum = None

    # ----------------------------------------------------------------------------- sampling
    def _cumulative(self) -> np.ndarray:
        if self._cum is None:
            self._cum = np.cumsum(np.exp(self.tree.leaf_log_mass()))
            self._spans = (1 << (3 * self.tree.levels.astype(np.int64))).astype(np.float64)
        return self._cum

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` exact, independent samples of the target's ground voxel, as an (n, 3) int array."""
        cum = self._cumulative()
        leaf = np.searchsorted(cum, rng.random(n) * cum[-1], side="right")
        leaf = np.minimum(leaf, cum.size - 1)
        spans = self._spans[leaf]
        within = np.minimum((rng.random(n) * spans).astype(np.int64), spans.astype(np.int64) - 1)
        return morton.decode(self.tree.starts[leaf] + within)

    def sample_one(self, rng: np.random.Generator) -> tuple[int, int, int]:
        """One exact sample (a fast scalar path for planners that draw one state at a time)."""
        cum = self._cumulative()
        leaf = min(int(np.searchsorted(cum, rng.random() * cum[-1], side="right")), cum.size - 1)
        span = int(self._spans[leaf])
        return morton.decode_one(
            int(self.tree.starts[leaf]) + min(int(rng.random() * span), span - 1)
        )
