"""GridBelief: exact against a dense brute-force reference, normalised once after every update,
stable under many alpha = 1e8 updates, exact sampling, and input checks."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from genmos.global2d.belief2d import GridBelief

ALPHA, BETA = 1e8, 0.1


def random_prior(rng: np.random.Generator, shape=(7, 5)) -> np.ndarray:
    prior = rng.random(shape) * 3
    prior[rng.random(shape) < 0.3] = 0.0  # cells outside the region
    prior.flat[0] = 1.0  # some mass in any case
    return prior


def detector_factors(rng: np.random.Generator, shape) -> np.ndarray:
    """One frame of the detector model: a random field of view at beta, maybe a detection at alpha."""
    f = np.ones(shape)
    f[rng.random(shape) < 0.4] = BETA
    if rng.random() < 0.3:
        f.flat[rng.integers(f.size)] = ALPHA
    return f


@pytest.mark.parametrize("seed", range(5))
def test_random_update_sequences_match_a_dense_reference(seed):
    rng = np.random.default_rng(seed)
    prior = random_prior(rng)
    belief = GridBelief(prior)
    ref = prior / prior.sum()
    assert np.allclose(belief.prob, ref, rtol=1e-12, atol=0)
    for _ in range(40):
        factors = (
            detector_factors(rng, prior.shape)
            if rng.random() < 0.7
            else rng.uniform(0.01, 10, prior.shape)
        )
        belief.update(factors)
        ref = ref * factors
        ref = ref / ref.sum()
        p = belief.prob
        assert p.sum() == pytest.approx(1.0, abs=1e-12)  # normalised once: exactly a distribution
        assert np.allclose(p, ref, rtol=1e-9, atol=1e-300)
        assert np.array_equal(p == 0, prior == 0)  # zero stays zero, nothing else becomes zero


def test_one_update_is_bayes_rule_exactly():
    """After one update the belief is prior * factors / sum(prior * factors), computed with
    exact rationals (the reference normalised twice and summed to 1.103)."""
    prior = np.array([[1.0, 2.0, 0.0], [3.0, 4.0, 5.0]])
    factors = np.array([[0.1, 1.0, 0.1], [0.1, 1.0, 1.0]])
    belief = GridBelief(prior)
    belief.update(factors)
    raw = [[Fraction(p) * Fraction(f) for p, f in zip(pr, fr)] for pr, fr in zip(prior, factors)]
    total = sum(sum(row) for row in raw)
    want = np.array([[float(v / total) for v in row] for row in raw])
    assert np.allclose(belief.prob, want, rtol=1e-14, atol=0)
    assert belief.prob.sum() == pytest.approx(1.0, abs=1e-15)


def test_many_positive_updates_do_not_overflow():
    """alpha = 1e8 applied 100 times (1e800) stays finite in log space."""
    prior = np.ones((4, 4))
    belief = GridBelief(prior)
    factors = np.ones((4, 4))
    factors[2, 3] = ALPHA
    for _ in range(100):
        belief.update(factors)
    p = belief.prob
    assert np.all(np.isfinite(p)) and p.sum() == pytest.approx(1.0)
    assert p[2, 3] == pytest.approx(1.0)
    # the other cells have underflowed to about 1e-800 relative: the log keeps them ordered and > -inf
    lp = belief.log_prob
    assert np.all(np.isfinite(lp)) and lp[0, 0] == pytest.approx(-100 * np.log(ALPHA), rel=1e-9)
    # and the belief can come back: 100 updates the other way restore the uniform belief
    back = np.where(factors == ALPHA, 1 / ALPHA, 1.0)
    for _ in range(100):
        belief.update(back)
    assert np.allclose(belief.prob, 1 / 16, rtol=1e-6)


def test_sampling_is_exact():
    rng = np.random.default_rng(3)
    prior = random_prior(rng, (4, 3))
    belief = GridBelief(prior)
    belief.update(rng.uniform(0.5, 2, prior.shape))
    p = belief.prob
    n = 40_000
    cells = belief.sample(np.random.default_rng(5), n)
    assert cells.shape == (n, 2)
    assert np.all(prior[tuple(cells.T)] > 0)  # never a cell outside the region
    counts = np.zeros(prior.shape)
    np.add.at(counts, tuple(cells.T), 1)
    sigma = np.sqrt(n * p * (1 - p))
    assert np.all(np.abs(counts - n * p) <= 5 * sigma + 1e-9)


def test_sampling_is_seeded():
    belief = GridBelief(np.arange(12, dtype=float).reshape(3, 4))
    a = belief.sample(np.random.default_rng(9), 50)
    b = belief.sample(np.random.default_rng(9), 50)
    assert np.array_equal(a, b)


def test_prob_is_a_fresh_array():
    belief = GridBelief(np.ones((2, 2)))
    p = belief.prob
    p[:] = 7.0
    assert np.allclose(belief.prob, 0.25)
    lp = belief.log_prob
    lp[:] = 0.0
    assert np.allclose(belief.prob, 0.25)


@pytest.mark.parametrize(
    "prior",
    [
        np.zeros((3, 3)),
        -np.ones((3, 3)),
        np.ones(4),
        np.full((2, 2), np.nan),
        np.full((2, 2), np.inf),
    ],
    ids=["no-mass", "negative", "1d", "nan", "inf"],
)
def test_bad_priors_are_rejected(prior):
    with pytest.raises(ValueError):
        GridBelief(prior)


@pytest.mark.parametrize(
    "factors",
    [
        np.zeros((3, 3)),
        -np.ones((3, 3)),
        np.ones((3, 2)),
        np.full((3, 3), np.inf),
        np.full((3, 3), np.nan),
    ],
    ids=["zero", "negative", "shape", "inf", "nan"],
)
def test_bad_factors_are_rejected_and_leave_the_belief_alone(factors):
    belief = GridBelief(np.arange(1, 10, dtype=float).reshape(3, 3))
    before = belief.prob
    with pytest.raises(ValueError):
        belief.update(factors)
    assert np.array_equal(belief.prob, before)


def test_from_log_normalises_unnormalised_log_values_once():
    rng = np.random.default_rng(8)
    p = rng.random((5, 4))
    p[0, 0] = 0.0
    with np.errstate(divide="ignore"):
        logs = np.log(p) + 900.0  # far beyond what exp() can hold
    b = GridBelief.from_log(logs)
    assert np.allclose(b.prob, p / p.sum(), rtol=1e-12)
    assert b.prob[0, 0] == 0.0 and b.prob.sum() == pytest.approx(1.0)
    with pytest.raises(ValueError, match="no mass"):
        GridBelief.from_log(np.full((2, 2), -np.inf))
    with pytest.raises(ValueError, match="log prior"):
        GridBelief.from_log(np.array([[0.0, np.nan]]))
