"""A seeded search does not depend on how a belief is stored: leaves (split or merged) or one
value per voxel (dense) hold the same belief, and must give the same samples, looks and actions.

The bug this guards against: a step of a seeded search changed when only the memory layout did
(a leaf and the voxels it holds took their draws differently; view scores equal up to the last
bit were told apart by rounding)."""

from __future__ import annotations

import numpy as np
import pytest
from test_local_agent import POINTS, START, config, detect

from genmos.agent import Observation
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.octree_belief import OctreeBelief
from genmos.local3d.views import best_view_per_node


def fragmented(size: int = 16, seed: int = 0) -> OctreeBelief:
    """A belief stored dense (past the fragmentation bound) with long runs of one density: a
    block of voxels updated one by one, the rest left at the prior."""
    b = OctreeBelief(size)
    rng = np.random.default_rng(seed)
    half = np.argwhere(np.ones((size, size, size // 2), bool))
    b.update(0, half, rng.random(len(half)) + 0.5)
    assert b.is_dense
    return b


def as_leaves(belief: OctreeBelief) -> OctreeBelief:
    """The same belief as leaves (asking a dense belief for its tree stores it as leaves again)."""
    other = belief.copy()
    other.tree  # noqa: B018 - the property converts
    assert not other.is_dense
    return other


@pytest.mark.parametrize("seed", range(5))
def test_seeded_samples_are_the_same_voxels_in_either_layout(seed):
    dense = fragmented(seed=seed)
    leaves = as_leaves(dense)
    assert leaves.num_leaves < dense.num_leaves  # the prior's half is coarse leaves
    assert np.array_equal(dense.dense(), leaves.dense())
    a = dense.sample(np.random.default_rng(seed), 2048)
    b = leaves.sample(np.random.default_rng(seed), 2048)
    assert np.array_equal(a, b)
    ra, rb = np.random.default_rng(seed), np.random.default_rng(seed)
    assert [dense.sample_one(ra) for _ in range(50)] == [leaves.sample_one(rb) for _ in range(50)]


def test_samples_still_follow_the_belief():
    b = fragmented()
    n = 200_000
    counts = np.bincount(
        np.ravel_multi_index(b.sample(np.random.default_rng(1), n).T, (16, 16, 16)), minlength=16**3
    )
    p = b.dense().ravel()
    # chi-square over the voxels: mean 4095, sd ~ 90
    chi2 = float(((counts - n * p) ** 2 / (n * p)).sum())
    assert chi2 < 4095 + 6 * 90, chi2


def test_a_view_score_tie_up_to_rounding_goes_to_the_first_view():
    x = 0.1 + 0.2  # a sum of belief mass, rounded one way
    y = np.nextafter(x, 1.0)  # the same sum in another order
    assert best_view_per_node([0.0, x, y, 0.1, y, x], 2) == [1, 4]
    assert best_view_per_node([0.0, x, x * 1.01, 0.1, y, x], 2) == [2, 4]  # not a tie
    excluded = np.array([False, True, False, False, False, False])
    assert best_view_per_node([0.0, y, x, 0.1, y, x], 2, exclude=excluded) == [2, 4]


def test_a_seeded_search_takes_the_same_actions_whatever_the_layout():
    """Two agents with one seed; before every plan the second's beliefs change layout."""

    def relayout(agent: LocalSearchAgent) -> None:
        for b in agent.octree_beliefs.values():
            if b.is_dense:
                b.tree  # noqa: B018 - stored as leaves again
            else:
                b._cells = np.repeat(b._tree.logd, 1 << (3 * b._tree.levels.astype(np.int64)))
                b._tree, b._cum = None, None

    runs = []
    for change in (False, True):
        agent = LocalSearchAgent(config(seed=3), POINTS, START)
        pose, actions = START, []
        agent.update(Observation(pose, detect(agent, pose)))
        for _ in range(6):
            if change:
                relayout(agent)
            action = agent.plan()
            actions.append(repr(action))
            pose = getattr(action, "pose", pose)
            agent.update(Observation(pose, detect(agent, pose), action_id=action.action_id))
            if agent.done:
                break
        runs.append(actions)
    assert runs[0] == runs[1]
