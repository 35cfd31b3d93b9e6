"""GridBelief: one target's belief over the cells of a 2D search region.

A dense probability array (0 outside the region). An update multiplies cells by their factors
and normalises once, so probabilities always sum to 1 (the reference normalised twice and summed
to 1.103 after one update). Kept in log space like the octree belief, for the same reason:
alpha = 1e8 many times over must not overflow.
"""

from __future__ import annotations

import numpy as np


class GridBelief:
    """Belief over 2D cells; ``prior`` gives non-negative values (zero outside the region)."""

    def __init__(self, prior: np.ndarray):
        prior = np.asarray(prior, dtype=float)
        if (
            prior.ndim != 2
            or not np.all(np.isfinite(prior))
            or np.any(prior < 0)
            or not prior.any()
        ):
            raise ValueError("2D prior: expected a 2D array of finite values >= 0 with some mass")
        with np.errstate(divide="ignore"):
            self._log = np.log(prior)
        self._normalise()

    @classmethod
    def from_log(cls, log_values: np.ndarray) -> GridBelief:
        """A belief from unnormalised log values (-inf: no mass), normalised once."""
        log_values = np.asarray(log_values, dtype=float)
        if log_values.ndim != 2 or np.any(np.isnan(log_values)) or np.any(log_values == np.inf):
            raise ValueError("2D log prior: expected a 2D array of log values (< inf, not NaN)")
        belief = cls.__new__(cls)
        belief._log = log_values.copy()
        belief._normalise()
        return belief

    @property
    def shape(self) -> tuple[int, int]:
        return self._log.shape

    @property
    def prob(self) -> np.ndarray:
        """Probabilities [ix, iy] (a fresh array; sums to 1)."""
        return np.exp(self._log)

    @property
    def log_prob(self) -> np.ndarray:
        return self._log.copy()

    def update(self, factors: np.ndarray) -> None:
        """Multiply every cell by its factor (> 0, finite; shape of the grid) and normalise once."""
        factors = np.asarray(factors, dtype=float)
        if factors.shape != self.shape or not np.all(np.isfinite(factors) & (factors > 0)):
            raise ValueError(f"2D update factors must be finite, > 0 and shaped {self.shape}")
        self._log = self._log + np.log(factors)
        self._normalise()

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` exact samples of cells, as (n, 2) indices."""
        flat = rng.choice(self._log.size, size=n, p=self.prob.ravel())
        return np.stack(np.unravel_index(flat, self.shape), axis=1)

    def _normalise(self) -> None:
        top = self._log.max()
        if not np.isfinite(top):
            raise ValueError("the 2D belief has no mass left")
        total = np.log(np.exp(self._log - top).sum()) + top
        self._log = self._log - total
