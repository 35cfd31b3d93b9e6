"""Shared test helpers: the leaf invariants every LinearOctree must keep; SIGINT handled as in
a terminal, for the tests that press Ctrl-C."""

from __future__ import annotations

import signal

import numpy as np
import pytest


def assert_leaf_invariants(tree) -> None:
    """Leaves start sorted, each aligned to 8**level, together partition [0, m^3) exactly, and
    no complete group of 8 sibling leaves with equal density is left unpruned."""
    starts = tree.starts
    levels = tree.levels.astype(np.int64)
    spans = np.int64(1) << (3 * levels)
    assert starts.dtype == np.int64 and starts.size == levels.size == tree.logd.size >= 1
    assert starts[0] == 0, "the first leaf must start at ground code 0"
    assert np.all(starts[1:] > starts[:-1]), "leaf starts must be strictly increasing"
    assert np.all(starts % spans == 0), "a leaf at level l must start at a multiple of 8**l"
    assert np.array_equal(starts[1:], (starts + spans)[:-1]), "leaves must tile without gap/overlap"
    assert starts[-1] + spans[-1] == tree.size**3, "the leaves must end at m^3"
    assert np.all((levels >= 0) & (levels <= tree.depth))
    assert not np.any(np.isnan(tree.logd))
    n = starts.size
    if n >= 8:
        head = np.flatnonzero((starts[: n - 7] % (spans[: n - 7] << 3)) == 0)
        same = np.ones(head.size, dtype=bool)
        for k in range(1, 8):
            same &= (levels[head + k] == levels[head]) & (tree.logd[head + k] == tree.logd[head])
        assert not same.any(), f"unpruned sibling groups at leaves {head[same][:5]}"


@pytest.fixture(scope="session")
def leaf_invariants():
    return assert_leaf_invariants


@pytest.fixture
def sigint_handled():
    """SIGINT with Python's own handler for the test, as a terminal's process has it: a shell
    starts background jobs with SIGINT ignored, and then ``_thread.interrupt_main``'s simulated
    Ctrl-C does nothing (the test would wait out its plan or its hanging move)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)
