"""OctreeBelief against a dense brute-force reference: values, probabilities, sampling, numerics.

The reference keeps the paper's ``log Val`` of every ground voxel in an (m, m, m) array and
applies each update / set_values block by block with plain numpy slicing; a node's value is the
logsumexp of its block, the normaliser is the logsumexp of everything.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import logsumexp
from scipy.stats import chisquare

from genmos.local3d import octree_belief
from genmos.local3d.octree_belief import OctreeBelief

LN8 = np.log(8.0)


@pytest.fixture(autouse=True, params=["leaves", "dense"])
def storage(request, monkeypatch):
    """Every test here runs twice: beliefs kept as leaves, and beliefs that turn dense at their
    first update (what a fragmented belief does), which must give the same values and samples'
    distribution."""
    if request.param == "dense":
        monkeypatch.setattr(octree_belief, "DENSE_AT_BYTES_PER_VOXEL", -1.0)
    return request.param


class DenseBelief:
    """Brute-force reference: log Val per ground voxel, block updates by slicing."""

    def __init__(self, size: int, default_value: float = 1.0):
        self.size = size
        self.logv = np.full((size, size, size), np.log(default_value))

    @staticmethod
    def _block(level, c):
        k = 1 << level
        return tuple(slice(int(v) * k, (int(v) + 1) * k) for v in c)

    def update(self, level, coords, factors):
        for c, f in zip(coords, factors, strict=True):
            self.logv[self._block(level, c)] += np.log(f)

    def set_values(self, level, coords, values):
        """Each node's value over its non-zero cells (zeros stay zero); the last value wins."""
        last = {tuple(int(x) for x in c): v for c, v in zip(coords, values, strict=True)}
        for c, v in last.items():
            block = self.logv[self._block(level, c)]
            alive = np.isfinite(block)
            if alive.any():
                with np.errstate(divide="ignore"):
                    block[alive] = np.log(v) - np.log(alive.sum())

    def log_value(self, level):
        s, k = self.size >> level, 1 << level
        blocks = (
            self.logv.reshape(s, k, s, k, s, k).transpose(0, 2, 4, 1, 3, 5).reshape(s, s, s, -1)
        )
        with np.errstate(divide="ignore"):
            return logsumexp(blocks, axis=-1)

    @property
    def log_norm(self):
        with np.errstate(divide="ignore"):
            return float(logsumexp(self.logv))

    def prob(self, level):
        return np.exp(self.log_value(level) - self.log_norm)


def all_coords(side: int) -> np.ndarray:
    return np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), -1).reshape(-1, 3)


def assert_matches(belief: OctreeBelief, ref: DenseBelief, leaf_invariants) -> None:
    leaf_invariants(belief.tree)
    log_norm = ref.log_norm
    assert belief.log_normalizer == pytest.approx(log_norm, abs=1e-8)
    for level in range(belief.depth + 1):
        ref_log_value = ref.log_value(level)
        expected = np.exp(ref_log_value - log_norm)
        np.testing.assert_allclose(belief.dense(level), expected, rtol=1e-9, atol=1e-15)
        coords = all_coords(belief.size >> level)
        np.testing.assert_allclose(
            belief.prob(level, coords), expected[tuple(coords.T)], rtol=1e-9, atol=1e-15
        )
        lv, ev = belief.log_value(level, coords), ref_log_value[tuple(coords.T)]
        assert np.array_equal(lv == -np.inf, ev == -np.inf), "zero values must stay exactly zero"
        np.testing.assert_allclose(lv[ev > -np.inf], ev[ev > -np.inf], rtol=0, atol=1e-8)
    # the normaliser is the root's value
    root = belief.log_value(belief.depth, np.zeros((1, 3), dtype=int))[0]
    assert root == pytest.approx(belief.log_normalizer, abs=1e-9)
    assert belief.dense(0).sum() == pytest.approx(1.0, abs=1e-9)


# --------------------------------------------------------------------------- paper semantics
@pytest.mark.parametrize("default", [1.0, 0.25, 3.0])
def test_untouched_values_are_the_default_times_children(default):
    belief = OctreeBelief(16, default)
    for level in range(5):
        coords = all_coords(16 >> level)[:7]
        # Val(g^l) = default * |Ch^0(g^l)| = default * 8**l  (Definition 1)
        np.testing.assert_allclose(np.exp(belief.log_value(level, coords)), default * 8.0**level)
        np.testing.assert_allclose(belief.prob(level, coords), 8.0**level / 16**3)
    assert np.exp(belief.log_normalizer) == pytest.approx(default * 16**3)
    assert belief.num_leaves == 1


def test_set_values_gives_the_initial_value_and_parents_sum_children(leaf_invariants):
    belief = OctreeBelief(8)
    belief.set_values(1, np.array([[1, 2, 3]]), 100.0)  # Val_1 of a level-1 node (Definition 2)
    assert np.exp(belief.log_value(1, np.array([1, 2, 3]))[0]) == pytest.approx(100.0)
    np.testing.assert_allclose(
        np.exp(belief.log_value(0, np.array([[2, 4, 6], [3, 5, 7]]))), 100.0 / 8
    )
    # its level-2 parent: 100 + 7 untouched level-1 siblings of value 8
    assert np.exp(belief.log_value(2, np.array([0, 1, 1]))[0]) == pytest.approx(100 + 7 * 8)
    assert np.exp(belief.log_normalizer) == pytest.approx(512 - 8 + 100)
    leaf_invariants(belief.tree)


def test_set_values_on_a_node_partly_outside_the_region_leaves_zero_mass_outside():
    """A prior node cut by the region's edge gives its value to its in-region voxels only."""
    from genmos.local3d.prior import region_belief

    mask = np.zeros((8, 8, 8), bool)
    mask[:5] = True  # the region ends inside the level-1 nodes with x in 4..5
    belief = region_belief(mask)
    belief.set_values(1, np.array([[2, 1, 1], [3, 0, 0]]), 50.0)
    dense = belief.dense(0)
    assert dense[~mask].sum() == 0.0
    assert np.exp(belief.log_value(1, np.array([2, 1, 1]))[0]) == pytest.approx(50.0)
    assert np.exp(belief.log_value(1, np.array([3, 0, 0]))[0]) == 0.0  # wholly outside: stays 0
    # the node's value is shared by its 4 in-region voxels
    assert np.allclose(np.exp(belief.log_value(0, np.array([[4, 2, 2], [4, 3, 3]]))), 12.5)


def test_setting_a_node_back_to_its_default_prunes_it():
    belief = OctreeBelief(16)
    belief.set_values(0, np.array([[3, 3, 3]]), 5.0)
    assert belief.num_leaves > 1
    belief.set_values(0, np.array([[3, 3, 3]]), 1.0)
    assert belief.num_leaves == 1


def test_update_then_inverse_update_prunes_back_to_one_leaf():
    belief = OctreeBelief(16)
    coords = np.array([[0, 0, 0], [15, 15, 15], [7, 8, 9]])
    belief.update(0, coords, 4.0)
    assert belief.num_leaves > 1
    belief.update(0, coords, 0.25)  # powers of two: exact in floating point
    assert belief.tree.num_leaves == 1  # (a dense belief gives its leaves, pruned)


factor = st.one_of(st.sampled_from([1e8, 0.1, 2.0, 0.5]), st.floats(1e-3, 1e3))
value = st.one_of(st.sampled_from([0.0, 0.0, 1.0, 1e8, 0.1]), st.floats(0.0, 1e3))
operation = st.tuples(
    st.sampled_from(["update", "set"]),
    st.integers(0, 4),
    st.lists(
        st.tuples(st.tuples(*[st.integers(0, 15)] * 3), factor, value), min_size=1, max_size=5
    ),
)


@settings(max_examples=100, deadline=None)
@given(
    st.sampled_from([8, 16]), st.lists(operation, min_size=1, max_size=8), st.integers(0, 2**32 - 1)
)
def test_random_updates_and_set_values_match_dense_reference(leaf_invariants, size, ops, seed):
    belief, ref = OctreeBelief(size), DenseBelief(size)
    depth = size.bit_length() - 1
    for kind, level, items in ops:
        level = min(level, depth)
        coords = np.array([c for c, _, _ in items], dtype=np.int64) % (size >> level)
        if kind == "update":
            factors = np.array([f for _, f, _ in items])
            belief.update(level, coords, factors)
            ref.update(level, coords, factors)
        else:
            values = np.array([v for _, _, v in items])
            trial = DenseBelief(size)
            trial.logv = ref.logv.copy()
            trial.set_values(level, coords, values)
            if trial.log_norm == -np.inf:  # would empty the belief: refused, nothing changes
                before = belief.dense(0)
                with pytest.raises(ValueError, match="no mass"):
                    belief.set_values(level, coords, values)
                assert np.array_equal(belief.dense(0), before)
            else:
                belief.set_values(level, coords, values)
                ref = trial
        assert_matches(belief, ref, leaf_invariants)
    # exact support: samples never land on a zero-probability voxel
    samples = belief.sample(np.random.default_rng(seed), 2000)
    assert np.all(ref.prob(0)[tuple(samples.T)] > 0)
    one = np.array([belief.sample_one(np.random.default_rng(seed + i)) for i in range(20)])
    assert np.all(ref.prob(0)[tuple(one.T)] > 0)


# --------------------------------------------------------------------------- sampling
def _scene(size: int, seed: int) -> tuple[OctreeBelief, DenseBelief]:
    """A belief with a mix of zeros, big and small factors at several levels (fixed seed)."""
    rng = np.random.default_rng(seed)
    belief, ref = OctreeBelief(size), DenseBelief(size)
    for step in range(6):
        level = int(rng.integers(0, 3))
        coords = rng.integers(0, size >> level, size=(4, 3))
        if step % 3 == 2:
            values = rng.choice([0.0, 0.5, 30.0], size=4)
            belief.set_values(level, coords, values)
            ref.set_values(level, coords, values)
        else:
            factors = rng.choice([1e8 ** (1 / 4), 0.1, 3.0], size=4)
            belief.update(level, coords, factors)
            ref.update(level, coords, factors)
    return belief, ref


def _chisquare_pvalue(counts: np.ndarray, probs: np.ndarray) -> float:
    """Chi-square p-value; cells expected to get < 5 samples are pooled into one bin."""
    n = counts.sum()
    expected = probs * n
    big = expected >= 5
    obs = np.append(counts[big], counts[~big].sum())
    exp = np.append(expected[big], expected[~big].sum())
    if exp[-1] < 5:  # pooled bin too small to test on its own: merge it into the largest
        obs, exp = obs[:-1].copy(), exp[:-1].copy()
        obs[np.argmax(exp)] += counts[~big].sum()
        exp[np.argmax(exp)] += expected[~big].sum()
    exp *= obs.sum() / exp.sum()
    return float(chisquare(obs, exp).pvalue)


@pytest.mark.parametrize("size,seed", [(8, 0), (8, 1), (16, 2)])
def test_batch_sampling_frequencies_pass_chi_square(size, seed):
    belief, ref = _scene(size, seed)
    probs = ref.prob(0).ravel()
    samples = belief.sample(np.random.default_rng(100 + seed), 300_000)
    counts = np.bincount(np.ravel_multi_index(samples.T, (size,) * 3), minlength=size**3)
    assert counts[probs == 0].sum() == 0, "a zero-probability voxel was sampled"
    assert (probs == 0).any(), "the scene should contain zero-probability voxels"
    assert _chisquare_pvalue(counts, probs) > 1e-3


def test_batch_sampling_chi_square_detects_a_wrong_sampler():
    # The test's power: the same check rejects samples drawn from a slightly wrong distribution.
    belief, ref = _scene(8, 0)
    probs = ref.prob(0).ravel()
    wrong = probs.copy()
    wrong[np.argmax(wrong)] *= 1.05
    wrong /= wrong.sum()
    idx = np.random.default_rng(5).choice(probs.size, size=300_000, p=wrong)
    assert _chisquare_pvalue(np.bincount(idx, minlength=probs.size), probs) < 1e-3


def test_sample_one_frequencies_pass_chi_square():
    belief, ref = _scene(8, 3)
    probs = ref.prob(0).ravel()
    rng = np.random.default_rng(11)
    samples = np.array([belief.sample_one(rng) for _ in range(30_000)])
    counts = np.bincount(np.ravel_multi_index(samples.T, (8,) * 3), minlength=512)
    assert counts[probs == 0].sum() == 0
    assert _chisquare_pvalue(counts, probs) > 1e-3


def test_coarse_level_sampling_frequencies_pass_chi_square():
    belief, ref = _scene(16, 4)
    samples = belief.sample(np.random.default_rng(8), 200_000) >> 2
    counts = np.bincount(np.ravel_multi_index(samples.T, (4,) * 3), minlength=64)
    assert _chisquare_pvalue(counts, ref.prob(2).ravel()) > 1e-3


def test_same_seed_same_samples():
    belief, _ = _scene(16, 5)
    a = belief.sample(np.random.default_rng(42), 1000)
    b = belief.sample(np.random.default_rng(42), 1000)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, belief.sample(np.random.default_rng(43), 1000))
    r1, r2 = np.random.default_rng(9), np.random.default_rng(9)
    assert [belief.sample_one(r1) for _ in range(50)] == [belief.sample_one(r2) for _ in range(50)]
    assert belief.sample(np.random.default_rng(0), 0).shape == (0, 3)


def test_samples_of_a_point_mass_are_that_voxel():
    belief = OctreeBelief(16)
    for _ in range(3):  # 1e24 against 4095 others: about 4e-21 of the mass elsewhere
        belief.update(0, np.array([[3, 9, 14]]), 1e8)
    samples = belief.sample(np.random.default_rng(0), 5000)
    assert np.all(samples == [3, 9, 14])
    assert belief.sample_one(np.random.default_rng(1)) == (3, 9, 14)


# --------------------------------------------------------------------------- mode, copy, errors
def test_mode_matches_dense_argmax():
    belief, ref = _scene(16, 6)
    for level in (0, 1, 2):
        coords, p = belief.mode(level)
        dense = ref.prob(level)
        assert p == pytest.approx(dense.max(), rel=1e-9)
        assert dense[tuple(coords)] == pytest.approx(dense.max(), rel=1e-9)


def test_copy_is_independent():
    belief, ref = _scene(8, 7)
    other = belief.copy()
    other.update(0, np.array([[1, 1, 1]]), 1e8)
    np.testing.assert_allclose(belief.dense(0), ref.prob(0), rtol=1e-9, atol=1e-15)
    assert other.prob(0, np.array([1, 1, 1]))[0] > belief.prob(0, np.array([1, 1, 1]))[0]
    assert other.log_normalizer > belief.log_normalizer


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, np.inf])
def test_bad_update_factors_are_refused_and_change_nothing(bad):
    belief, _ = _scene(8, 8)
    before = belief.dense(0)
    with pytest.raises(ValueError, match="factors"):
        belief.update(0, np.array([[0, 0, 0], [1, 1, 1]]), np.array([2.0, bad]))
    assert np.array_equal(belief.dense(0), before)


@pytest.mark.parametrize("bad", [-1.0, np.nan, np.inf])
def test_bad_set_values_are_refused_and_change_nothing(bad):
    belief, _ = _scene(8, 9)
    before = belief.dense(0)
    with pytest.raises(ValueError, match="values"):
        belief.set_values(0, np.array([[0, 0, 0]]), bad)
    assert np.array_equal(belief.dense(0), before)


def test_emptying_the_belief_is_refused_and_changes_nothing():
    belief = OctreeBelief(8)
    belief.update(0, np.array([[1, 2, 3]]), 7.0)
    before, norm = belief.dense(0), belief.log_normalizer
    with pytest.raises(ValueError, match="no mass"):
        belief.set_values(3, np.zeros((1, 3), dtype=int), 0.0)
    assert np.array_equal(belief.dense(0), before)
    assert belief.log_normalizer == norm
    belief.update(0, np.array([[1, 2, 3]]), 2.0)  # still usable
    assert belief.prob(0, np.array([1, 2, 3]))[0] == pytest.approx(14 / (511 + 14))


def test_out_of_range_coords_are_refused():
    belief = OctreeBelief(8)
    with pytest.raises(ValueError, match="out of range"):
        belief.update(1, np.array([[0, 4, 0]]), 2.0)
    with pytest.raises(ValueError, match="out of range"):
        belief.prob(0, np.array([8, 0, 0]))
    assert belief.num_leaves == 1


@pytest.mark.parametrize("bad", [0.0, -2.0, np.nan, np.inf])
def test_bad_default_value_is_refused(bad):
    with pytest.raises(ValueError, match="default_value"):
        OctreeBelief(8, bad)


# --------------------------------------------------------------------------- numerical safety
N_UPDATES = 10_000


def _assert_sane(belief: OctreeBelief) -> None:
    dense = belief.dense(0)
    assert np.all(np.isfinite(dense))
    assert dense.sum() == pytest.approx(1.0, abs=1e-9)
    logp = belief.log_prob(0, all_coords(belief.size))
    assert np.all(np.isfinite(logp)), "every voxel keeps a finite log probability"
    assert np.isfinite(belief.log_normalizer)


@pytest.mark.parametrize("factor", [1e8, 0.1])
def test_ten_thousand_updates_on_one_voxel(factor):
    belief = OctreeBelief(8)
    voxel = np.array([[2, 5, 7]])
    with np.errstate(over="raise", invalid="raise"):
        for _ in range(N_UPDATES):
            belief.update(0, voxel, factor)
    _assert_sane(belief)
    logp = belief.log_prob(0, voxel)[0]
    assert np.isfinite(logp)
    # paper's Val of that voxel: factor**10000, in log space
    assert belief.log_value(0, voxel)[0] == pytest.approx(N_UPDATES * np.log(factor), rel=1e-9)
    if factor > 1:
        assert belief.prob(0, voxel)[0] == pytest.approx(1.0)
        assert np.all(belief.sample(np.random.default_rng(0), 100) == voxel)
    else:
        assert logp == pytest.approx(N_UPDATES * np.log(0.1) - np.log(511), rel=1e-9)
        assert belief.prob(0, np.array([[0, 0, 0]]))[0] == pytest.approx(1 / 511)


@pytest.mark.parametrize("factor", [1e8, 0.1])
def test_ten_thousand_updates_on_different_voxels(factor):
    size = 8
    rng = np.random.default_rng(12)
    belief = OctreeBelief(size)
    counts = np.zeros((size,) * 3)
    picks = rng.integers(0, size, size=(N_UPDATES, 3))
    with np.errstate(over="raise", invalid="raise"):
        for xyz in picks:
            belief.update(0, xyz[None], factor)
    np.add.at(counts, tuple(picks.T), 1)
    _assert_sane(belief)
    expected_logp = counts * np.log(factor)
    expected_logp -= logsumexp(expected_logp)
    coords = all_coords(size)
    got = belief.log_prob(0, coords)
    np.testing.assert_allclose(got, expected_logp[tuple(coords.T)], rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(belief.dense(0), np.exp(expected_logp), rtol=1e-6, atol=1e-300)


def test_voxel_pushed_down_recovers_after_alpha_updates():
    belief = OctreeBelief(8)
    voxel = np.array([[4, 4, 4]])
    for _ in range(N_UPDATES):
        belief.update(0, voxel, 0.1)
    assert np.isfinite(belief.log_prob(0, voxel)[0])
    # 0.1**10000 * (1e8)**1250 == 1: after 1250 alpha updates the voxel is back to its default
    for _ in range(1250):
        belief.update(0, voxel, 1e8)
    assert belief.prob(0, voxel)[0] == pytest.approx(1 / 512, rel=1e-6)
    for _ in range(3):
        belief.update(0, voxel, 1e8)
    assert belief.prob(0, voxel)[0] == pytest.approx(1.0, abs=1e-12)
    _assert_sane(belief)


def test_batched_updates_of_the_whole_grid_stay_finite():
    belief = OctreeBelief(16)
    coords = all_coords(16)
    rng = np.random.default_rng(2)
    for _ in range(300):
        belief.update(0, coords, rng.choice([1e8, 0.1], size=len(coords)))
    _assert_sane(belief)


# --------------------------------------------------------------------------- memory
def test_untouched_256_belief_is_small():
    belief = OctreeBelief(256)
    assert belief.nbytes < 10 * 2**20
    assert belief.nbytes < 1024  # one leaf
    assert belief.prob(8, np.zeros((1, 3), dtype=int))[0] == pytest.approx(1.0)


def test_memory_grows_with_what_is_inserted():
    rng = np.random.default_rng(0)
    sizes = []
    belief = OctreeBelief(256)
    for n in (10, 100, 1000, 10_000):
        belief.set_values(0, rng.integers(0, 256, size=(n, 3)), 5.0)
        sizes.append(belief.nbytes)
    assert sizes == sorted(sizes) and sizes[-1] > 10 * sizes[0]
    # a handful of inserted voxels costs a handful of leaves per octree level, never m^3
    small = OctreeBelief(256)
    small.set_values(0, np.array([[1, 2, 3], [200, 100, 50]]), 5.0)
    assert small.num_leaves <= 2 * 8 * 7 + 1


def test_a_fragmented_belief_turns_dense_with_the_same_values(monkeypatch):
    rng = np.random.default_rng(7)
    coords = [rng.integers(0, 16, (300, 3)) for _ in range(12)]
    factors = [rng.uniform(0.05, 3.0, 300) for _ in range(12)]

    def updated(threshold):
        monkeypatch.setattr(octree_belief, "DENSE_AT_BYTES_PER_VOXEL", threshold)
        belief = OctreeBelief(16)
        for c, f in zip(coords, factors, strict=True):
            belief.update(0, c, f)
        return belief

    leaves, dense = updated(np.inf), updated(4.0)
    assert not leaves.is_dense and dense.is_dense
    assert leaves.nbytes > 4.0 * 16**3 and dense.nbytes == 8 * 16**3  # never above dense
    for level in range(5):
        np.testing.assert_allclose(dense.dense(level), leaves.dense(level), rtol=1e-12, atol=0)
    assert dense.log_normalizer == pytest.approx(leaves.log_normalizer, abs=1e-9)
    assert np.array_equal(dense.mode(0)[0], leaves.mode(0)[0])
    # samples: the same distribution (a chi-square over the coarse cells)
    n = 40_000
    cells = dense.sample(np.random.default_rng(1), n) // 8
    counts = np.bincount((cells[:, 0] * 2 + cells[:, 1]) * 2 + cells[:, 2], minlength=8)
    expected = leaves.dense(3).ravel() * n
    assert chisquare(counts, expected).pvalue > 1e-4
    leaf_tree = dense.tree  # asked for its leaves, it gives the pruned tree of the same values
    assert not dense.is_dense and leaf_tree.num_leaves == leaves.num_leaves


def test_dense_log_value_is_the_log_value_of_every_node():
    rng = np.random.default_rng(3)
    belief = OctreeBelief(8)
    belief.set_values(0, np.array([[1, 2, 3]]), 0.0)
    for _ in range(4):
        belief.update(0, rng.integers(0, 8, (20, 3)), rng.choice([0.1, 3.0, 1e8], 20))
    for level in range(belief.depth + 1):
        side = 8 >> level
        want = belief.log_value(level, all_coords(side)).reshape((side,) * 3)
        got = belief.dense_log_value(level)
        assert np.array_equal(got == -np.inf, want == -np.inf)
        np.testing.assert_allclose(got[np.isfinite(want)], want[np.isfinite(want)], atol=1e-9)
