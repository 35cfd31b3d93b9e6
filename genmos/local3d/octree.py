"""The one tree structure: a linear region octree over a cube of ground cells.

A region octree partitions the cube ``size**3`` into *leaves*: nodes (at any level) whose ground
cells all hold the same value. Internal nodes are implicit: in Morton order every node is one
contiguous range of ground codes, so the leaves are just three sorted arrays (``starts``,
``levels``, ``logd``) and every query is a ``searchsorted``. Values are kept as the log of the
value *per ground cell* (``logd``), which has two consequences:

- splitting a leaf into its 8 children does not change any number (children share the density),
  and two leaves can be merged exactly when their densities are equal;
- values never overflow or underflow: a cell multiplied by 1e8 ten thousand times is a finite log.

The value of a node is the sum over its ground cells (Definition 1 of the GenMOS paper with the
default value 1 per ground cell gives ``|Ch^0(g^l)|``). A node that has not been split holds its
value uniformly; inserting it (:meth:`assign_log`) gives it an *initial value* (Definition 2).

:class:`genmos.local3d.octree_belief.OctreeBelief` (probabilities) and
:class:`genmos.local3d.occupancy.OccupancyOctree` (occupied / free) both sit on this class.
The hot paths are vectorised numpy; no per-node Python loop.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from genmos.local3d import morton

LN8 = float(np.log(8.0))


def check_size(size: int) -> int:
    """Return log2(size); raise ValueError unless size is a power of two in [1, 1024]."""
    if not isinstance(size, int | np.integer) or size < 1 or size & (size - 1) or size > 1024:
        raise ValueError(f"octree size must be a power of two between 1 and 1024, got {size!r}")
    return int(size).bit_length() - 1


@lru_cache(maxsize=6)
def _morton_order(size: int) -> np.ndarray:
    order = morton.morton_order(size)
    order.flags.writeable = False
    return order


def unique_sorted(codes: np.ndarray) -> np.ndarray:
    """Sorted unique values (numpy's hash-based ``np.unique`` is slower for int64 codes)."""
    s = np.sort(np.asarray(codes, dtype=np.int64))
    if s.size:
        s = s[np.concatenate(([True], s[1:] != s[:-1]))]
    return s


def _last_of_each(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sorted unique codes, index in ``codes`` of the last occurrence of each)."""
    order = np.argsort(codes, kind="stable")
    s = codes[order]
    last = np.concatenate((s[1:] != s[:-1], [True])) if s.size else np.zeros(0, bool)
    return s[last], order[last]


def _logsumexp_segments(values: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """log(sum(exp(v))) over consecutive segments of ``values`` with the given (>= 1) lengths."""
    offsets = np.cumsum(lengths) - lengths
    seg_max = np.maximum.reduceat(values, offsets)
    finite = np.isfinite(seg_max)
    shift = np.where(finite, seg_max, 0.0)
    sums = np.add.reduceat(np.exp(values - np.repeat(shift, lengths)), offsets)
    with np.errstate(divide="ignore"):
        return np.where(finite, shift + np.log(sums), -np.inf)


def _split_leaves(
    starts: np.ndarray, levels: np.ndarray, logd: np.ndarray, level: int, codes: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split the sorted leaves given until each node (level, code) is a union of leaves.

    ``codes`` are sorted node codes at ``level``, each inside one of the leaves. Top down, one
    level per pass: at pass ``lev`` only the ancestors of the targets are looked up, and every
    leaf still containing a target is one level above ``lev``, so it splits into exactly 8. No
    leaf is split that need not be. Returns the new (starts, levels, logd).
    """
    for lev in range(int(levels.max()) - 1, level - 1, -1):
        nodes = codes >> (3 * (lev - level))
        if nodes.size > 1:
            nodes = nodes[np.concatenate(([True], nodes[1:] != nodes[:-1]))]
        firsts = nodes << (3 * lev)
        idx = np.searchsorted(starts, firsts, side="right") - 1
        # The leaves given need not tile the cube: keep those that really hold the node.
        holds = (levels[idx] > lev) & (
            firsts < starts[idx] + (1 << (3 * levels[idx].astype(np.int64)))
        )
        idx = idx[holds]
        if idx.size == 0:
            continue
        split = np.zeros(starts.size, dtype=bool)
        split[idx] = True
        counts = np.where(split, 8, 1)
        new_levels = np.repeat(levels - split.astype(np.int8), counts)
        within = np.arange(new_levels.size, dtype=np.int64) - np.repeat(
            np.cumsum(counts) - counts, counts
        )
        starts = np.repeat(starts, counts) + (within << (3 * new_levels.astype(np.int64)))
        levels = new_levels
        logd = np.repeat(logd, counts)
    return starts, levels, logd


class LinearOctree:
    """Leaves of a region octree in Morton order, with the log value per ground cell of each.

    Args:
        size: cells per side of the cube, a power of two (up to 1024).
        log_density: log of the value every ground cell starts with (``-inf`` for 0).
    """

    def __init__(self, size: int, log_density: float = 0.0):
        self.depth = check_size(size)
        self.size = int(size)
        self.starts = np.zeros(1, dtype=np.int64)
        self.levels = np.full(1, self.depth, dtype=np.int8)
        self.logd = np.full(1, float(log_density))

    # ----------------------------------------------------------------------------- building
    @classmethod
    def from_dense(cls, log_density: np.ndarray) -> LinearOctree:
        """Build the smallest octree whose ground cells hold ``log_density`` (shape (m, m, m))."""
        log_density = np.asarray(log_density, dtype=np.float64)
        size = log_density.shape[0]
        if log_density.shape != (size, size, size):
            raise ValueError(f"log_density must be a cube (m, m, m), got {log_density.shape}")
        tree = cls(size)
        n = size**3
        tree.starts = np.arange(n, dtype=np.int64)
        tree.levels = np.zeros(n, dtype=np.int8)
        tree.logd = log_density.ravel()[_morton_order(size)]
        tree.prune()
        return tree

    def copy(self) -> LinearOctree:
        other = LinearOctree.__new__(LinearOctree)
        other.depth, other.size = self.depth, self.size
        other.starts, other.levels, other.logd = (
            self.starts.copy(),
            self.levels.copy(),
            self.logd.copy(),
        )
        return other

    # ----------------------------------------------------------------------------- addressing
    def node_codes(self, level: int, coords: np.ndarray) -> np.ndarray:
        """Morton codes of nodes at ``level`` given their (N, 3) integer coordinates at that level."""
        if not 0 <= level <= self.depth:
            raise ValueError(f"level must be in [0, {self.depth}], got {level}")
        coords = np.asarray(coords)
        if coords.ndim != 2 or coords.shape[1] != 3:
            raise ValueError(f"coords must have shape (N, 3), got {coords.shape}")
        if coords.size and not np.issubdtype(coords.dtype, np.integer):
            raise ValueError(f"coords must be integers, got dtype {coords.dtype}")
        side = self.size >> level
        if coords.size and (coords.min() < 0 or coords.max() >= side):
            raise ValueError(f"coords out of range: at level {level} each must be in [0, {side})")
        return morton.encode_xyz(coords)

    def _leaf_of(self, ground_codes: np.ndarray) -> np.ndarray:
        """Index of the leaf containing each ground code."""
        return np.searchsorted(self.starts, ground_codes, side="right") - 1

    # ----------------------------------------------------------------------------- editing
    def split_to(self, level: int, codes: np.ndarray) -> None:
        """Split leaves until each node (level, code) is a union of leaves.

        Top down, one level per pass: at pass ``lev`` only the (few, at coarse levels) ancestors
        of the targets are looked up, and every leaf still containing a target is one level
        above ``lev``, so it splits into exactly 8. No leaf is split that need not be.
        """
        self._split_sorted(level, unique_sorted(codes))

    def _split_sorted(self, level: int, codes: np.ndarray) -> None:
        if codes.size == 0:
            return
        idx = self._leaf_of(codes << (3 * level))
        coarse = self.levels[idx] > level
        if not coarse.any():
            return
        # Split only the leaves that hold a target, apart from the rest, then put the pieces in
        # their place in one pass over the leaves.
        leaves = unique_sorted(idx[coarse])
        pieces = _split_leaves(
            self.starts[leaves], self.levels[leaves], self.logd[leaves], level, codes[coarse]
        )
        first = np.searchsorted(pieces[0], self.starts[leaves], side="left")
        count = np.diff(np.append(first, pieces[0].size))
        counts = np.ones(self.starts.size, dtype=np.int64)
        counts[leaves] = count
        slot0 = (np.cumsum(counts) - counts)[leaves]
        slots = np.repeat(slot0 - first, count) + np.arange(pieces[0].size)
        for name, piece in zip(("starts", "levels", "logd"), pieces, strict=True):
            merged = np.repeat(getattr(self, name), counts)
            merged[slots] = piece
            setattr(self, name, merged)

    def _leaves_in(self, level: int, codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For sorted unique node codes already split to: (indices of the leaves inside the
        nodes, in order, and the index in ``codes`` of the node holding each)."""
        firsts = codes << (3 * level)
        ia = np.searchsorted(self.starts, firsts, side="left")
        if level == 0:  # a ground cell is one leaf
            return ia, np.arange(codes.size)
        ib = np.searchsorted(self.starts, firsts + (1 << (3 * level)), side="left")
        lengths = ib - ia
        node = np.repeat(np.arange(codes.size), lengths)
        leaf = np.arange(node.size, dtype=np.int64) + np.repeat(
            ia - (np.cumsum(lengths) - lengths), lengths
        )
        return leaf, node

    def add_log(self, level: int, codes: np.ndarray, log_factors: np.ndarray) -> None:
        """Multiply every ground cell of each node (level, code) by exp(log_factor).

        Repeated codes multiply repeatedly. Cost: O(|V| log |G|), plus one pass over the leaves
        when leaves must be split.
        """
        codes = np.asarray(codes, dtype=np.int64)
        log_factors = np.broadcast_to(np.asarray(log_factors, dtype=np.float64), codes.shape)
        order = np.argsort(codes, kind="stable")
        codes, log_factors = codes[order], log_factors[order]
        if codes.size > 1 and not np.all(codes[1:] != codes[:-1]):
            head = np.concatenate(([True], codes[1:] != codes[:-1]))
            log_factors = np.add.reduceat(log_factors, np.flatnonzero(head))
            codes = codes[head]
        self._split_sorted(level, codes)
        leaf, node = self._leaves_in(level, codes)
        self.logd[leaf] += log_factors[node]
        self._prune_above(level, codes)

    def assign_log(self, level: int, codes: np.ndarray, log_density: np.ndarray | float) -> None:
        """Make each node (level, code) one leaf whose ground cells hold ``log_density``.

        This is *inserting a node with an initial value*: whatever was below it is replaced. For a
        repeated code the last value wins.
        """
        codes = np.asarray(codes, dtype=np.int64)
        values = np.broadcast_to(np.asarray(log_density, dtype=np.float64), codes.shape)
        if codes.size > 1 and not np.all(codes[1:] > codes[:-1]):  # else: sorted and unique
            codes, last = _last_of_each(codes)
            values = values[last]
        self._split_sorted(level, codes)
        leaf, node = self._leaves_in(level, codes)
        # After the split each node is a run of leaves: its first leaf becomes the node.
        head = np.concatenate(([True], node[1:] != node[:-1])) if node.size else node.astype(bool)
        self.levels[leaf[head]] = level
        self.logd[leaf[head]] = values[node[head]]
        if not head.all():
            keep = np.ones(self.starts.size, dtype=bool)
            keep[leaf[~head]] = False
            self.starts, self.levels, self.logd = (
                self.starts[keep],
                self.levels[keep],
                self.logd[keep],
            )
        self._prune_above(level, codes)

    def shift(self, delta: float) -> None:
        """Add ``delta`` to every log density (multiply all values by exp(delta))."""
        self.logd += delta

    def prune(self) -> None:
        """Merge every complete group of 8 sibling leaves with equal densities, bottom up.

        Every edit of this class prunes what it touched (:meth:`_prune_above`), so a tree is
        always pruned; this full pass is for leaves set by hand (:meth:`from_dense`).
        """
        for level in range(self.depth):
            span_parent = 1 << (3 * (level + 1))
            n = self.starts.size
            cand = np.flatnonzero(
                (self.levels[: max(n - 7, 0)] == level)
                & (self.starts[: max(n - 7, 0)] % span_parent == 0)
            )
            self._merge_groups(level, cand)

    def _prune_above(self, level: int, codes: np.ndarray) -> None:
        """Prune where an edit of the nodes (level, sorted unique ``codes``) can have made 8
        siblings equal: the groups that hold an edited node or one of its ancestors.

        Below an edited node every leaf changed by the same amount (or was replaced), so no new
        group can merge there; elsewhere nothing changed. With a pruned tree before the edit,
        this gives the tree :meth:`prune` would.
        """
        for lev in range(level, self.depth):
            parents = codes >> (3 * (lev + 1 - level))
            if parents.size > 1:
                parents = parents[np.concatenate(([True], parents[1:] != parents[:-1]))]
            firsts = parents << (3 * (lev + 1))
            cand = np.searchsorted(self.starts, firsts, side="left")
            ok = cand < self.starts.size - 7
            cand = cand[ok]
            cand = cand[(self.starts[cand] == firsts[ok]) & (self.levels[cand] == lev)]
            if not self._merge_groups(lev, cand) and lev > level:
                break  # no group merged here, so no parent above can have become mergeable

    def _merge_groups(self, level: int, cand: np.ndarray) -> bool:
        """Merge the groups whose first leaf is at index ``cand`` (the first child of a parent,
        at ``level``) when all 8 children are leaves of equal density; True if any merged."""
        if cand.size == 0:
            return False
        ok = np.ones(cand.size, dtype=bool)
        for k in range(1, 8):  # the 8 siblings, not the leaves: a fixed 7 steps
            ok &= (self.levels[cand + k] == level) & (self.logd[cand + k] == self.logd[cand])
        heads = cand[ok]
        if heads.size == 0:
            return False
        drop = np.zeros(self.starts.size, dtype=bool)
        drop[(heads[:, None] + np.arange(1, 8)).ravel()] = True
        self.levels[heads] = level + 1
        keep = ~drop
        self.starts, self.levels, self.logd = (
            self.starts[keep],
            self.levels[keep],
            self.logd[keep],
        )
        return True

    # ----------------------------------------------------------------------------- queries
    @property
    def num_leaves(self) -> int:
        return int(self.starts.size)

    @property
    def nbytes(self) -> int:
        return int(self.starts.nbytes + self.levels.nbytes + self.logd.nbytes)

    def leaf_log_mass(self) -> np.ndarray:
        """Log value of every leaf (density times its number of ground cells)."""
        return self.logd + self.levels.astype(np.float64) * LN8

    def log_total(self) -> float:
        """Log of the root's value (the sum over all ground cells)."""
        return float(_logsumexp_segments(self.leaf_log_mass(), np.array([self.starts.size]))[0])

    def log_mass(self, level: int, codes: np.ndarray) -> np.ndarray:
        """Exact log value of each node (level, code): the sum over its ground cells."""
        codes = np.asarray(codes, dtype=np.int64)
        out = np.empty(codes.shape, dtype=np.float64)
        firsts = codes << (3 * level)
        idx = self._leaf_of(firsts)
        single = self.levels[idx] >= level
        out[single] = self.logd[idx[single]] + level * LN8
        multi = ~single
        if multi.any():
            a = firsts[multi]
            ia = np.searchsorted(self.starts, a, side="left")
            ib = np.searchsorted(self.starts, a + (1 << (3 * level)), side="left")
            lengths = ib - ia
            leaf_idx = np.repeat(ia - (np.cumsum(lengths) - lengths), lengths) + np.arange(
                lengths.sum()
            )
            out[multi] = _logsumexp_segments(self.leaf_log_mass()[leaf_idx], lengths)
        return out

    def dense_log_density(self) -> np.ndarray:
        """The ground cells' log densities as an (m, m, m) array indexed [x, y, z]."""
        flat = np.empty(self.size**3, dtype=np.float64)
        flat[_morton_order(self.size)] = np.repeat(
            self.logd, 1 << (3 * self.levels.astype(np.int64))
        )
        return flat.reshape(self.size, self.size, self.size)

    def dense_log_mass(self, level: int) -> np.ndarray:
        """Log value of every node at ``level`` as an (m_l, m_l, m_l) array indexed [x, y, z]."""
        side = self.size >> level
        masses = self.log_mass(level, np.arange(side**3, dtype=np.int64))
        flat = np.empty(side**3, dtype=np.float64)
        flat[_morton_order(side)] = masses
        return flat.reshape(side, side, side)
