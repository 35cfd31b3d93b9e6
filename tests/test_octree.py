"""LinearOctree against a dense (m, m, m) array of log densities, operation by operation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import logsumexp

from genmos.local3d import morton
from genmos.local3d.octree import LinearOctree, check_size


def block_slices(level: int, xyz) -> tuple[slice, slice, slice]:
    k = 1 << level
    return tuple(slice(int(c) * k, (int(c) + 1) * k) for c in xyz)


def dense_level_logmass(logd: np.ndarray, level: int) -> np.ndarray:
    m, k = logd.shape[0], 1 << level
    s = m // k
    blocks = logd.reshape(s, k, s, k, s, k).transpose(0, 2, 4, 1, 3, 5).reshape(s, s, s, -1)
    with np.errstate(divide="ignore"):
        return logsumexp(blocks, axis=-1)


def assert_same_log(a: np.ndarray, b: np.ndarray) -> None:
    assert np.array_equal(np.isneginf(a), np.isneginf(b))
    fin = np.isfinite(b)
    np.testing.assert_allclose(a[fin], b[fin], rtol=0, atol=1e-9)


def test_check_size_accepts_powers_of_two_only():
    assert [check_size(s) for s in (1, 2, 8, 1024)] == [0, 1, 3, 10]
    for bad in (0, 3, 12, 2048, -8, 8.0):
        with pytest.raises(ValueError, match="power of two"):
            check_size(bad)


def test_fresh_tree_is_one_leaf(leaf_invariants):
    tree = LinearOctree(16, 0.0)
    leaf_invariants(tree)
    assert tree.num_leaves == 1
    assert tree.log_total() == pytest.approx(np.log(16**3))
    np.testing.assert_allclose(tree.dense_log_mass(2), np.log(64.0))


def test_from_dense_round_trips_and_is_minimal(leaf_invariants):
    rng = np.random.default_rng(3)
    logd = np.zeros((8, 8, 8))
    logd[:4, :4, :4] = -np.inf  # one whole level-2 node of zeros
    logd[4:6, 0:2, 6:8] = 1.5  # one level-1 node
    logd[7, 7, 7] = rng.normal()
    tree = LinearOctree.from_dense(logd)
    leaf_invariants(tree)
    assert np.array_equal(tree.dense_log_density(), logd)
    # The root splits into 8 level-2 leaves (the zero one stays whole); two of them split into 8
    # level-1 leaves each; the level-1 node holding (7, 7, 7) splits into 8 voxels: 8 + 7 + 7 + 7.
    assert tree.num_leaves == 29
    for level in range(4):
        assert_same_log(tree.dense_log_mass(level), dense_level_logmass(logd, level))


def test_node_codes_validates_its_input():
    tree = LinearOctree(8)
    with pytest.raises(ValueError, match="level"):
        tree.node_codes(4, np.zeros((1, 3), dtype=int))
    with pytest.raises(ValueError, match="shape"):
        tree.node_codes(0, np.zeros((2, 2), dtype=int))
    with pytest.raises(ValueError, match="integers"):
        tree.node_codes(0, np.zeros((1, 3)))
    with pytest.raises(ValueError, match="out of range"):
        tree.node_codes(1, np.array([[0, 4, 0]]))
    with pytest.raises(ValueError, match="out of range"):
        tree.node_codes(0, np.array([[-1, 0, 0]]))


def test_split_to_makes_nodes_unions_of_leaves_without_changing_values(leaf_invariants):
    tree = LinearOctree(16, 0.25)
    codes = morton.encode_xyz(np.array([[3, 5, 1], [0, 0, 0]]))
    tree.split_to(0, codes)
    # Both targets lie in level-3 node (0,0,0) and differ from level 2 down: 2 shared splits
    # (root, that level-3 node) plus 2 per target, each split adding 7 leaves.
    assert tree.num_leaves == 1 + 7 * (2 + 2 + 2)
    starts = set(tree.starts.tolist())
    assert set(codes.tolist()) <= starts
    np.testing.assert_array_equal(tree.dense_log_density(), 0.25)
    tree.prune()
    assert tree.num_leaves == 1


ops = st.lists(
    st.tuples(
        st.sampled_from(["add", "assign"]),
        st.integers(0, 4),
        st.lists(st.tuples(*[st.integers(0, 15)] * 3), min_size=1, max_size=6),
        st.sampled_from([0.0, np.log(1e8), np.log(0.1), -2.5, 3.0, -np.inf]),
    ),
    min_size=1,
    max_size=12,
)


@settings(max_examples=60, deadline=None)
@given(ops)
def test_random_edits_match_dense_reference(leaf_invariants, operations):
    """Each edit keeps the tree exact and pruned by itself (no full prune between edits)."""
    tree = LinearOctree(16, 0.0)
    ref = np.zeros((16, 16, 16))
    for kind, level, coords, value in operations:
        side = 16 >> level
        xyz = np.array(coords, dtype=np.int64) % side
        codes = tree.node_codes(level, xyz)
        if kind == "add":
            if not np.isfinite(value):
                continue
            tree.add_log(level, codes, value)
            for c in xyz:  # repeated nodes multiply repeatedly
                ref[block_slices(level, c)] += value
        else:
            tree.assign_log(level, codes, value)
            for c in xyz:
                ref[block_slices(level, c)] = value
        leaf_invariants(tree)
        assert np.array_equal(tree.dense_log_density() == -np.inf, ref == -np.inf)
        np.testing.assert_allclose(
            tree.dense_log_density()[ref > -np.inf], ref[ref > -np.inf], atol=1e-9
        )
    for level in range(5):
        assert_same_log(tree.dense_log_mass(level), dense_level_logmass(ref, level))
    with np.errstate(divide="ignore"):
        expected_total = logsumexp(ref)
    if expected_total == -np.inf:
        assert tree.log_total() == -np.inf
    else:
        assert tree.log_total() == pytest.approx(expected_total, abs=1e-9)


def test_assign_log_last_value_wins_for_repeated_codes():
    tree = LinearOctree(8)
    codes = morton.encode_xyz(np.array([[1, 1, 1], [1, 1, 1]]))
    tree.assign_log(0, codes, np.array([2.0, -3.0]))
    assert tree.dense_log_density()[1, 1, 1] == -3.0


def test_add_log_at_coarse_level_over_fine_leaves(leaf_invariants):
    rng = np.random.default_rng(5)
    logd = rng.normal(size=(8, 8, 8))
    tree = LinearOctree.from_dense(logd)
    tree.add_log(2, morton.encode_xyz(np.array([[1, 0, 1]])), 0.7)
    logd[4:8, 0:4, 4:8] += 0.7
    leaf_invariants(tree)
    np.testing.assert_allclose(tree.dense_log_density(), logd, atol=1e-12)


def test_nbytes_grows_with_what_is_inserted():
    tree = LinearOctree(256)
    small = tree.nbytes
    assert small < 1000
    xyz = np.random.default_rng(0).integers(0, 256, size=(1000, 3))
    tree.assign_log(0, tree.node_codes(0, xyz), 1.0)
    assert tree.nbytes > 50 * small
    assert tree.nbytes < 1000 * 8 * 7 * 17 * 2  # O(inserted * depth) leaves, never m^3
