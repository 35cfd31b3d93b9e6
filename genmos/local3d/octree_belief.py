"""OctreeBelief: the belief over one target's location in a cube of ground voxels.

Semantics follow the GenMOS paper (section "Octree Belief"): ``Val(g^l)`` is stored at every
level as the sum of its ground cells; a ground cell never inserted has the *default value*
(``default_value``, 1 unless a region prior says otherwise); a node inserted with
:meth:`OctreeBelief.set_values` gets an *initial value*; the normaliser is the root's value, so
``b(g^l) = Val(g^l) / Val(root)``. Children equal to their default are pruned.

Everything is exact (up to float rounding) and numerically safe: values are kept in log space
on a :class:`~genmos.local3d.octree.LinearOctree`, and after each update the internal scale is
re-centred (the paper's ``Val`` are still available as :meth:`log_value`). Sampling is exact:
a searchsorted on the cumulative masses of the runs of equal density, O(log |G|) each, and
batched for planners.

A belief updated from many poses fragments: many voxels end up leaves of their own, and leaves
(a start, a level and a value each) then cost more to update, and to keep, than one value per
voxel. Past :data:`DENSE_AT_BYTES_PER_VOXEL` the belief keeps one log density per ground voxel
instead, in Morton order (so a node is still one contiguous run). Values and probabilities are
the same in both forms, and so are seeded samples (drawn by runs of equal density, which do not
depend on the form); :attr:`OctreeBelief.tree` gives the leaves whenever they are asked for.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from genmos.local3d import morton
from genmos.local3d.octree import LinearOctree, _last_of_each, _morton_order

# An updated belief whose leaves take more bytes per ground voxel than this is kept dense (one
# float64 per voxel, 8 bytes). A leaf takes 17 bytes, so this is about a quarter of the voxels as
# leaves: past that, an update that splits and merges leaves costs more than one that adds to
# the voxels directly, and the dense form is at most twice the leaves' memory.
DENSE_AT_BYTES_PER_VOXEL = 4.0


def _logsumexp_rows(a: np.ndarray) -> np.ndarray:
    """log(sum(exp(row))) of each row of a 2D array, exact for rows of -inf."""
    top = a.max(axis=1)
    shift = np.where(np.isfinite(top), top, 0.0)
    with np.errstate(divide="ignore"):
        return np.where(
            np.isfinite(top), shift + np.log(np.exp(a - shift[:, None]).sum(axis=1)), -np.inf
        )


def _block_log_mass(cells: np.ndarray, level: int, codes: np.ndarray | None = None) -> np.ndarray:
    """Log value of nodes at ``level`` (all, in Morton order, or those of ``codes``) from one log
    density per ground voxel in Morton order."""
    blocks = cells.reshape(-1, 1 << (3 * level))
    if codes is not None:
        blocks = blocks[codes]
    return blocks[:, 0].copy() if level == 0 else _logsumexp_rows(blocks)


def _leaves_of_cells(cells: np.ndarray, size: int) -> LinearOctree:
    """The smallest LinearOctree holding ``cells`` (Morton-ordered log densities)."""
    tree = LinearOctree(size)
    tree.starts = np.arange(cells.size, dtype=np.int64)
    tree.levels = np.zeros(cells.size, dtype=np.int8)
    tree.logd = cells.copy()
    tree.prune()
    return tree


@lru_cache(maxsize=8)
def _addressing(size: int) -> LinearOctree:
    """A one-leaf tree of ``size``: node codes and their checks, in either form of a belief."""
    return LinearOctree(size)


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
        self._tree = tree
        self._cells: np.ndarray | None = None  # dense form: log density per voxel, Morton order
        self.size = tree.size
        self.depth = tree.depth
        self._log_scale = 0.0  # paper's log Val = tree log value + _log_scale
        self._cum: np.ndarray | None = None
        self._recentre()

    # ----------------------------------------------------------------------------- storage
    @property
    def tree(self) -> LinearOctree:
        """The belief's leaves (a dense belief is stored as leaves again when asked for them)."""
        if self._cells is not None:
            self._tree = _leaves_of_cells(self._cells, self.size)
            self._cells = None
        return self._tree

    @property
    def is_dense(self) -> bool:
        """Whether the belief is held as one log density per ground voxel (see the module)."""
        return self._cells is not None

    def _densify_if_fragmented(self) -> None:
        if self._cells is None and self._tree.nbytes > DENSE_AT_BYTES_PER_VOXEL * self.size**3:
            tree = self._tree
            self._cells = np.repeat(tree.logd, 1 << (3 * tree.levels.astype(np.int64)))
            self._tree = None

    def _logd(self) -> np.ndarray:
        """Every stored log density: the leaves', or the voxels' when dense."""
        return self._cells if self._cells is not None else self._tree.logd

    def _log_mass(self, level: int, codes: np.ndarray) -> np.ndarray:
        if self._cells is not None:
            return _block_log_mass(self._cells, level, codes)
        return self._tree.log_mass(level, codes)

    # ----------------------------------------------------------------------------- values
    @property
    def log_normalizer(self) -> float:
        """log Val(root): the paper's normaliser, in log space."""
        return self._log_total + self._log_scale

    def log_value(self, level: int, coords: np.ndarray) -> np.ndarray:
        """log Val(g^l) of each node at (N, 3) ``coords`` of ``level``."""
        return self._log_mass(level, self._node_codes(level, coords)) + self._log_scale

    def log_prob(self, level: int, coords: np.ndarray) -> np.ndarray:
        return self._log_mass(level, self._node_codes(level, coords)) - self._log_total

    def _node_codes(self, level: int, coords: np.ndarray) -> np.ndarray:
        return _addressing(self.size).node_codes(level, _as_coords(coords))

    def prob(self, level: int, coords: np.ndarray) -> np.ndarray:
        """Exact probability that the target is in each node (level, coords)."""
        return np.exp(self.log_prob(level, coords))

    def dense(self, level: int = 0) -> np.ndarray:
        """Probability of every node at ``level`` as an array indexed [x, y, z] (sums to 1)."""
        return np.exp(self._dense_log_mass(level) - self._log_total)

    def dense_log_value(self, level: int = 0) -> np.ndarray:
        """log Val of every node at ``level`` as an array indexed [x, y, z] (the paper's values,
        not normalised: a belief built from values and then updated by factors holds the values
        times the factors)."""
        return self._dense_log_mass(level) + self._log_scale

    def _dense_log_mass(self, level: int) -> np.ndarray:
        if self._cells is None:
            return self._tree.dense_log_mass(level)
        side = self.size >> level
        flat = np.empty(side**3, dtype=np.float64)
        flat[_morton_order(side)] = _block_log_mass(self._cells, level)
        return flat.reshape(side, side, side)

    def mode(self, level: int = 0) -> tuple[np.ndarray, float]:
        """The most likely node at ``level`` (coords) and its probability."""
        if level == 0:
            logd = self._logd()
            best = int(np.argmax(logd))  # the densest leaf holds the densest voxel
            start = best if self._cells is not None else int(self._tree.starts[best])
            coords = morton.decode(np.array([start], dtype=np.int64))[0]
            return coords, float(np.exp(logd[best] - self._log_total))
        grid = self.dense(level)
        idx = np.unravel_index(int(np.argmax(grid)), grid.shape)
        return np.array(idx), float(grid[idx])

    @property
    def num_leaves(self) -> int:
        """Leaves of the tree (every voxel when the belief is dense)."""
        return self.size**3 if self._cells is not None else self._tree.num_leaves

    @property
    def nbytes(self) -> int:
        return int(self._cells.nbytes) if self._cells is not None else self._tree.nbytes

    # ----------------------------------------------------------------------------- editing
    def set_values(self, level: int, coords: np.ndarray, values: np.ndarray | float) -> None:
        """Insert nodes with initial values Val_1, each spread evenly over the node's ground cells
        that have a value now (a voxel of value 0 is outside the search region and stays so: a
        node partly outside the region gives all its value to its in-region part, and a node
        wholly outside stays 0). For a repeated node the last value wins.

        A value of 0 excludes the node from the search space. Raises ValueError (and changes
        nothing) if the values would leave no voxel with a non-zero value.
        """
        coords = _as_coords(coords)
        values = np.broadcast_to(np.asarray(values, dtype=np.float64), (len(coords),))
        if not np.all(np.isfinite(values) & (values >= 0)):
            raise ValueError("values must be finite and >= 0")
        codes, last = _last_of_each(self.tree.node_codes(level, coords))
        values = values[last]
        zero_leaves = ~np.isfinite(self.tree.logd)
        if zero_leaves.any():
            # log of the number of in-region ground cells of each node
            support = self.tree.copy()
            support.logd = np.where(zero_leaves, -np.inf, 0.0)
            log_cells = support.log_mass(level, codes)
        else:
            log_cells = np.full(codes.shape, level * np.log(8.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            logd = np.where(
                np.isfinite(log_cells), np.log(values) - log_cells - self._log_scale, -np.inf
            )
        # Only zeros can empty the belief; keep the old leaves then, so a refused call is a no-op.
        backup = self.tree.copy() if np.any(values == 0) or zero_leaves.any() else None
        self.tree.assign_log(level, codes, logd)
        if zero_leaves.any():  # the voxels that were 0 inside the nodes are 0 again
            zl, zs = backup.levels[zero_leaves], backup.starts[zero_leaves]
            for lv in np.unique(zl):
                at = zl == lv
                self.tree.assign_log(int(lv), zs[at] >> (3 * int(lv)), -np.inf)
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
        self.update_codes(level, self._node_codes(level, coords), factors)

    def update_codes(self, level: int, codes: np.ndarray, factors: np.ndarray | float) -> None:
        """:meth:`update` for nodes given by Morton code (no validation: for internal callers)."""
        codes = np.asarray(codes, dtype=np.int64)
        log_factors = np.broadcast_to(np.log(np.asarray(factors, dtype=np.float64)), codes.shape)
        if self._cells is None:
            self._tree.add_log(level, codes, log_factors)
            self._densify_if_fragmented()
        else:
            span = 1 << (3 * level)
            cells = ((codes << (3 * level))[:, None] + np.arange(span)).ravel()
            np.add.at(self._cells, cells, np.repeat(log_factors, span))
        self._recentre()

    def copy(self) -> OctreeBelief:
        other = OctreeBelief.__new__(OctreeBelief)
        other.size, other.depth = self.size, self.depth
        other._tree = self._tree.copy() if self._tree is not None else None
        other._cells = self._cells.copy() if self._cells is not None else None
        other._log_scale, other._log_total, other._cum = self._log_scale, self._log_total, None
        return other

    def _recentre(self) -> None:
        """Keep the stored log densities near 0 so no exp() ever overflows."""
        logd = self._logd()
        top = float(np.max(logd, initial=-np.inf))
        if not np.isfinite(top):
            raise ValueError(
                "the belief has no mass: every voxel has value 0 (empty search region?)"
            )
        if top != 0.0:
            logd -= top
            self._log_scale += top
        if self._cells is None:
            self._log_total = self._tree.log_total()
        else:
            self._log_total = float(_logsumexp_rows(self._cells[None, :])[0])
        self._cum = None

    # ----------------------------------------------------------------------------- sampling
    def _cumulative(self) -> np.ndarray:
        """Cumulative masses of the belief's runs: maximal runs of ground voxels of one density,
        in Morton order (``_starts``, ``_spans``).

        The runs depend on the values only, not on the layout (leaves split or merged, or one
        value per voxel), so a seeded draw picks the same voxel whichever way the belief is
        stored; leaves or voxels directly would not (a voxel, and a leaf holding it, take their
        draws differently, and their sums round differently)."""
        if self._cum is None:
            if self._cells is None:
                starts, logd = self._tree.starts, self._tree.logd
            else:
                starts, logd = None, self._cells
            first = np.empty(logd.size, dtype=bool)
            first[0] = True
            np.not_equal(logd[1:], logd[:-1], out=first[1:])
            idx = np.flatnonzero(first)
            self._starts = idx.astype(np.int64) if starts is None else starts[idx]
            ends = np.append(self._starts[1:], np.int64(self.size) ** 3)
            self._spans = (ends - self._starts).astype(np.float64)
            self._cum = np.cumsum(np.exp(logd[idx]) * self._spans)
        return self._cum

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` exact, independent samples of the target's ground voxel, as an (n, 3) int array:
        a run of equal density by its mass, then a voxel of it uniformly (two draws each)."""
        cum = self._cumulative()
        run = np.searchsorted(cum, rng.random(n) * cum[-1], side="right")
        run = np.minimum(run, cum.size - 1)
        spans = self._spans[run]
        within = np.minimum((rng.random(n) * spans).astype(np.int64), spans.astype(np.int64) - 1)
        return morton.decode(self._starts[run] + within)

    def sample_one(self, rng: np.random.Generator) -> tuple[int, int, int]:
        """One exact sample (a fast scalar path for planners that draw one state at a time)."""
        cum = self._cumulative()
        run = min(int(np.searchsorted(cum, rng.random() * cum[-1], side="right")), cum.size - 1)
        span = int(self._spans[run])
        return morton.decode_one(int(self._starts[run]) + min(int(rng.random() * span), span - 1))
