"""Region prior (Algorithm 1, exact): full coverage of irregular regions, occupancy prior, fill."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.prior import (
    PriorValues,
    occupancy_prior,
    region_belief,
    region_mask,
    support_mask,
    support_prior,
    surface_weights,
)


def assert_exact_region(mask: np.ndarray, leaf_invariants) -> None:
    belief = region_belief(mask)
    leaf_invariants(belief.tree)
    dense = belief.dense(0)
    assert np.all(dense[mask] > 0), "an in-region voxel has probability 0"
    assert np.all(dense[~mask] == 0), "an outside voxel has non-zero probability"
    np.testing.assert_allclose(dense[mask], 1.0 / mask.sum(), rtol=1e-12)
    # and the sampler agrees: every sample is in the region
    samples = belief.sample(np.random.default_rng(0), 4000)
    assert mask[tuple(samples.T)].all()


def _sphere(m: int, r: float) -> np.ndarray:
    c = np.indices((m, m, m)) + 0.5 - m / 2
    return (c**2).sum(0) <= r * r


IRREGULAR = {
    "single voxel": lambda m: np.pad(
        np.ones((1, 1, 1), bool), ((5, m - 6), (2, m - 3), (m - 1, 0))
    ),
    "sphere": lambda m: _sphere(m, m / 2.7),
    "hollow shell": lambda m: _sphere(m, m / 2.2) & ~_sphere(m, m / 3.0),
    "L shape": lambda m: np.add.outer(np.arange(m) < 3, np.arange(m) < 5)[:, :, None].repeat(m, 2),
    "checkerboard": lambda m: (np.indices((m, m, m)).sum(0) % 2) == 0,
    "random sparse": lambda m: np.random.default_rng(3).random((m, m, m)) < 0.05,
    "all but one": lambda m: (
        ~np.pad(np.ones((1, 1, 1), bool), ((m - 1, 0), (m - 1, 0), (m - 1, 0)))
    ),
}


@pytest.mark.parametrize("m", [8, 16])
@pytest.mark.parametrize("name", list(IRREGULAR))
def test_hand_made_irregular_regions_are_covered_exactly(leaf_invariants, name, m):
    mask = IRREGULAR[name](m).astype(bool)
    assert mask.shape == (m, m, m) and mask.any()
    assert_exact_region(mask, leaf_invariants)


box = st.tuples(*[st.integers(0, 15)] * 6)


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from([8, 16]),
    st.lists(box, min_size=1, max_size=4),
    st.lists(box, max_size=3),
    st.lists(st.tuples(*[st.integers(0, 15)] * 3), max_size=20),
)
def test_generated_irregular_regions_are_covered_exactly(leaf_invariants, m, adds, cuts, dots):
    mask = np.zeros((m, m, m), bool)
    for boxes, value in ((adds, True), (cuts, False)):
        for b in boxes:
            lo = [min(b[i], b[i + 3]) % m for i in range(3)]
            hi = [max(b[i], b[i + 3]) % m + 1 for i in range(3)]
            mask[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = value
    for d in dots:
        mask[tuple(np.array(d) % m)] ^= True
    if not mask.any():
        with pytest.raises(ValueError, match="empty"):
            region_belief(mask)
        return
    assert_exact_region(mask, leaf_invariants)


def test_region_mask_from_box_uses_voxel_centres():
    grid = VoxelGrid((-0.8, 0.0, 0.1), 0.1, 16)
    lo, hi = (-0.5, 0.33, 0.2), (0.05, 1.0, 0.61)
    mask = region_mask(grid, (lo, hi))
    centres = grid.center(np.argwhere(np.ones((16,) * 3, bool)))
    expected = np.all((centres >= lo) & (centres <= hi), axis=1).reshape(16, 16, 16)
    assert np.array_equal(mask, expected)
    assert mask.any() and not mask.all()
    assert region_mask(grid).all()


@pytest.mark.parametrize(
    "bad", [((0, 0, 0), (0, 1, 1)), ((1, 1, 1), (0, 2, 2)), ((0, 0), (1, 1)), ((0, 0, 0), (1, 1))]
)
def test_bad_region_box_is_a_clear_error(bad):
    grid = VoxelGrid((0, 0, 0), 0.1, 8)
    with pytest.raises(ValueError, match="region box"):
        region_mask(grid, bad)


def test_empty_region_is_a_clear_error():
    grid = VoxelGrid((0, 0, 0), 0.1, 8)
    mask = region_mask(grid, ((5, 5, 5), (6, 6, 6)))  # entirely outside the grid
    assert not mask.any()
    with pytest.raises(ValueError, match="empty"):
        region_belief(mask)


# --------------------------------------------------------------------------- occupancy prior
def _occupancy(m: int = 16) -> OccupancyOctree:
    occ = OccupancyOctree(VoxelGrid((0, 0, 0), 0.1, m))
    occ.add_voxels(np.array([[1, 1, 1], [9, 2, 14], [10, 3, 13], [15, 15, 15], [6, 12, 0]]))
    return occ


def test_occupancy_prior_is_exactly_100_per_voxel_for_occupied_level2_nodes(leaf_invariants):
    occ = _occupancy()
    mask = np.ones((16,) * 3, bool)
    mask[:, :, 14:] = False  # the region excludes part of some occupied nodes
    prior = occupancy_prior(occ)
    assert prior.level == 2
    np.testing.assert_array_equal(prior.values, 100 * 4**3)
    belief = region_belief(mask, [prior])
    leaf_invariants(belief.tree)
    dense = belief.dense(0)
    occupied_node = occ.dense(2).repeat(4, 0).repeat(4, 1).repeat(4, 2)
    boosted, plain = mask & occupied_node, mask & ~occupied_node
    assert boosted.any() and plain.any()
    unit = dense[plain]
    np.testing.assert_allclose(unit, unit[0], rtol=1e-12)
    np.testing.assert_allclose(dense[boosted] / unit[0], 100.0, rtol=1e-12)
    assert np.all(dense[~mask] == 0)
    assert dense.sum() == pytest.approx(1.0)
    # the whole-node value is PriorVal where the node is fully inside the region
    full = np.array([0, 0, 0])  # node of voxel (1, 1, 1)
    ratio = np.exp(belief.log_value(2, full) - belief.log_value(0, np.array([0, 0, 5])))[0]
    assert ratio == pytest.approx(100 * 4**3, rel=1e-12)


def test_prior_values_at_level_1_and_validation():
    mask = np.ones((8,) * 3, bool)
    prior = PriorValues(1, np.array([[0, 0, 0], [3, 3, 3]]), np.array([80.0, 8.0]))
    belief = region_belief(mask, [prior])
    np.testing.assert_allclose(np.exp(belief.log_value(1, prior.coords)), [80.0, 8.0])
    np.testing.assert_allclose(
        belief.prob(0, np.array([[0, 0, 0], [7, 7, 7], [4, 0, 0]])),
        np.array([10.0, 1.0, 1.0]) / (512 - 8 + 80),
    )
    with pytest.raises(ValueError, match="finite and >= 0"):
        region_belief(mask, [PriorValues(1, np.array([[0, 0, 0]]), np.array([-1.0]))])
    with pytest.raises(ValueError, match="out of range"):
        region_belief(mask, [PriorValues(1, np.array([[0, 4, 0]]), np.array([1.0]))])
    with pytest.raises(ValueError, match="prior level"):
        region_belief(mask, [PriorValues(4, np.zeros((1, 3), int), np.array([1.0]))])


# --------------------------------------------------------------------------- fill below obstacles
def test_fill_below_obstacles_includes_the_space_under_a_table_top():
    grid = VoxelGrid((0, 0, 0), 0.1, 16)
    occ = OccupancyOctree(grid)
    # a table top 0.1 m thick at z in [0.7, 0.8), spanning x in [0.4, 1.0), y in [0.4, 0.8)
    top = np.argwhere(np.ones((6, 4, 1), bool)) + [4, 4, 7]
    occ.add_voxels(top)
    region_box = ((0.0, 0.0, 0.85), (1.6, 1.6, 1.6))  # only the space above the table
    plain = region_mask(grid, region_box)
    filled = region_mask(grid, region_box, occupancy=occ, fill_below_obstacles=True)
    under = np.zeros_like(plain)
    under[4:10, 4:8, 0:8] = True  # the top and everything below it, down to the floor
    assert not (plain & under).any()
    assert np.array_equal(filled, plain | under)
    belief = region_belief(filled)
    assert np.all(belief.dense(0)[under] > 0)
    assert np.all(belief.dense(0)[~filled] == 0)
    with pytest.raises(ValueError, match="occupancy"):
        region_mask(grid, region_box, fill_below_obstacles=True)


def _support_reference(occ: np.ndarray, above: int) -> np.ndarray:
    """Voxel by voxel: top-surface voxels (occupied, free or grid top above) and ``above`` more."""
    out = np.zeros_like(occ)
    n = occ.shape[2]
    for i, j, k in np.argwhere(occ):
        if k + 1 >= n or not occ[i, j, k + 1]:
            for dz in range(above + 1):
                if k + dz < n:
                    out[i, j, k + dz] = True
    return out


@settings(max_examples=40, deadline=None)
@given(
    voxels=st.lists(st.tuples(*[st.integers(0, 7)] * 3), min_size=0, max_size=60),
    above=st.integers(0, 3),
)
def test_support_mask_matches_a_voxel_by_voxel_reference(voxels, above):
    occ = np.zeros((8, 8, 8), bool)
    for v in voxels:
        occ[v] = True
    np.testing.assert_array_equal(support_mask(occ, above), _support_reference(occ, above))


def test_support_prior_raises_surfaces_not_the_air_or_the_inside_of_things():
    occ = OccupancyOctree(VoxelGrid((0, 0, 0), 0.1, 16))
    floor = np.argwhere(np.ones((16, 16, 1), bool))
    table = np.argwhere(np.ones((4, 4, 3), bool)) + [4, 4, 4]  # a 3-voxel-thick slab at z 4..6
    occ.add_voxels(np.concatenate([floor, table]))
    belief = region_belief(np.ones((16,) * 3, bool), [support_prior(occ, 100.0, above=1)])
    dense = belief.dense(0)
    unit = dense[0, 0, 5]  # plain air
    assert dense[0, 0, 0] / unit == pytest.approx(100.0)  # the floor's top voxel
    assert dense[0, 0, 1] / unit == pytest.approx(100.0)  # and the one above it
    assert dense[5, 5, 7] / unit == pytest.approx(100.0)  # on the table top
    assert dense[5, 5, 5] / unit == pytest.approx(1.0)  # inside the slab: not a surface
    assert dense[5, 5, 0] / unit == pytest.approx(100.0)  # the floor under the table
    assert dense[5, 5, 8] / unit == pytest.approx(1.0)  # two above the table top: air


def _surface_reference(occ: np.ndarray, above: int, power: float) -> np.ndarray:
    """Surfaces by a flood fill over 26 neighbours, then each one's n ** power over its voxels
    (and the ones above), scaled to sum to the support mask's count."""
    top = occ.copy()
    top[:, :, :-1] &= ~occ[:, :, 1:]
    label = -np.ones(occ.shape, int)
    sizes = []
    for start in map(tuple, np.argwhere(top)):
        if label[start] >= 0:
            continue
        todo, label[start], n = [start], len(sizes), 0
        while todo:
            v = todo.pop()
            n += 1
            for d in np.ndindex(3, 3, 3):
                w = tuple(np.add(v, d) - 1)
                if all(0 <= c < s for c, s in zip(w, occ.shape)) and top[w] and label[w] < 0:
                    label[w] = len(sizes)
                    todo.append(w)
        sizes.append(n)
    out = np.zeros(occ.shape)
    for v in map(tuple, np.argwhere(top)):
        for dz in range(above + 1):
            if v[2] + dz < occ.shape[2]:
                w = (v[0], v[1], v[2] + dz)
                out[w] = max(out[w], sizes[label[v]] ** (power - 1.0))
    return out * (out > 0).sum() / out.sum() if out.any() else out


@settings(max_examples=30, deadline=None)
@given(
    voxels=st.lists(st.tuples(*[st.integers(0, 7)] * 3), min_size=0, max_size=60),
    above=st.integers(0, 2),
    power=st.sampled_from([0.0, 0.25, 0.5, 1.0]),
)
def test_surface_weights_match_a_flood_fill_reference(voxels, above, power):
    occ = np.zeros((8, 8, 8), bool)
    for v in voxels:
        occ[v] = True
    w = surface_weights(occ, above, power)
    np.testing.assert_allclose(w, _surface_reference(occ, above, power), rtol=1e-12)
    np.testing.assert_array_equal(w > 0, support_mask(occ, above))
    if power == 1.0:  # the support prior as it was: one weight on every support voxel
        np.testing.assert_array_equal(w, support_mask(occ, above).astype(float))


def test_surface_weights_give_a_small_table_its_share_of_the_mass():
    """A 16 x 16 floor (256 top voxels) and a 2 x 2 table top on a post (4): with area_power
    0.5 the two surfaces hold mass 16 : 2 (not 252 : 4, the table's post hides 1 floor voxel)."""
    occ = np.zeros((16, 16, 8), bool)
    occ[:, :, 0] = True
    occ[7:9, 7:9, 1:5] = True  # the table: a 2 x 2 post whose top is the table top
    w = surface_weights(occ, above=0, area_power=0.5)
    floor, table = w[:, :, 0].sum(), w[7:9, 7:9, 4].sum()
    assert table / floor == pytest.approx(np.sqrt(4) / np.sqrt(252))
    assert w.sum() == pytest.approx(256.0)  # the support mass stays what it was
    region = np.ones(occ.shape, bool)
    region[:, :, 3:] = False  # the table top outside the region: the floor alone
    w = surface_weights(occ, above=0, area_power=0.5, region=region)
    assert w[7:9, 7:9, 4].sum() == 0.0
    np.testing.assert_allclose(w[:, :, 0][w[:, :, 0] > 0], 1.0)


# --------------------------------------------------------------------------- priors as plugins
def _same_tree(a, b) -> bool:
    return all(
        np.array_equal(getattr(a.tree, k), getattr(b.tree, k)) for k in ("starts", "levels", "logd")
    )


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**16),
    level=st.integers(0, 3),
    weight=st.floats(0.5, 500.0),
    above=st.integers(0, 3),
)
def test_the_plugin_priors_give_the_beliefs_of_the_paper_construction(seed, level, weight, above):
    """The agents get their priors from the registry only; the beliefs are bit for bit those of
    the region_belief + PriorValues construction (same trees, so the same samples per seed)."""
    from genmos.local3d.config import TargetSpec
    from genmos.local3d.prior import prior_belief
    from genmos.plugins.builtin import GROUNDTRUTH_MASS

    rng = np.random.default_rng(seed)
    grid = VoxelGrid((0.0, 0.0, 0.0), 0.25, 16)
    occ = OccupancyOctree(grid)
    occ.add_points(rng.uniform(0, 4, (60, 3)))
    mask = region_mask(grid, ((0.3, 0.2, 0.0), (3.6, 3.1, 2.9)))

    def target(name, **params):
        return TargetSpec("cup", prior=name, prior_params=params)

    cases = [
        (target("uniform"), region_belief(mask)),
        (
            target("occupancy", level=level, weight=weight),
            region_belief(mask, [occupancy_prior(occ, level, weight)]),
        ),
        (
            target("support", weight=weight, above=above),
            region_belief(mask, [support_prior(occ, weight, above)]),
        ),
    ]
    inside = np.argwhere(mask)[rng.integers(mask.sum())]
    truth = region_belief(mask)
    others = float(mask.sum()) - 1.0
    truth.set_values(0, inside[None], GROUNDTRUTH_MASS / (1 - GROUNDTRUTH_MASS) * others)
    position = grid.center(inside[None])[0].tolist()
    cases.append((target("groundtruth", position=position), truth))
    for spec, expected in cases:
        assert _same_tree(prior_belief(spec, mask, grid, occ), expected), spec.prior


def test_a_prior_level_deeper_than_the_octree_is_one_clear_error():
    from genmos.local3d.config import TargetSpec
    from genmos.local3d.prior import prior_belief

    grid = VoxelGrid((0.0, 0.0, 0.0), 0.25, 8)
    spec = TargetSpec("cup", prior="occupancy", prior_params={"level": 4})
    with pytest.raises(ValueError, match=r"level must be an integer in 0..3 for an octree of 8"):
        prior_belief(spec, np.ones((8,) * 3, bool), grid, OccupancyOctree(grid))
