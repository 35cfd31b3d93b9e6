"""ColumnMap: voxel columns to 2D cells, mass-conserving spread (2D -> 3D, plain and weighted) and
projection (3D -> 2D), and the seen fraction of a cell's column."""

from __future__ import annotations

import numpy as np
import pytest

from genmos.global2d.project import ColumnMap
from genmos.global2d.region2d import SearchRegion2D
from genmos.local3d.grid import VoxelGrid

CELL = 0.3


@pytest.fixture(scope="module")
def setup():
    """A 6 x 5 region of 0.3 m cells and a 16^3 grid of 0.1 m voxels that overlaps it only in part
    and is not aligned with it (cells get 2 to 4 columns a side, some columns fall outside)."""
    region = SearchRegion2D.from_occupancy_grid(
        np.zeros((6, 5), bool), (0.0, 0.0), CELL, (0.15, 0.15)
    )
    grid = VoxelGrid((-0.25, 0.12, 0.0), 0.1, 16)
    mask = np.random.default_rng(0).random((16, 16, 16)) < 0.7
    mask[:, :, 12:] = False  # the top of the region is outside the search box
    mask[5, 5, :] = False  # a column with no in-region voxel
    return region, grid, mask, ColumnMap(region, grid, mask)


def column_cell(region: SearchRegion2D, grid: VoxelGrid, i: int, j: int) -> int:
    """The flat cell index of column (i, j), or -1, one column at a time."""
    x = grid.origin[0] + (i + 0.5) * grid.resolution
    y = grid.origin[1] + (j + 0.5) * grid.resolution
    ix, iy = (
        int(np.floor((x - region.origin[0]) / CELL)),
        int(np.floor((y - region.origin[1]) / CELL)),
    )
    if 0 <= ix < region.shape[0] and 0 <= iy < region.shape[1]:
        return ix * region.shape[1] + iy
    return -1


def test_columns_fall_in_the_cell_of_their_centre(setup):
    region, grid, mask, cm = setup
    n_cells = region.shape[0] * region.shape[1]
    counts = np.zeros(n_cells)
    for i in range(16):
        for j in range(16):
            c = column_cell(region, grid, i, j)
            assert cm.cell_of_column[i, j] == c
            if c >= 0:
                counts[c] += mask[i, j].sum()
    assert np.array_equal(cm.counts, counts)
    assert np.array_equal(cm.cells_with_voxels(), counts > 0)
    assert 0 < cm.cells_with_voxels().sum() < n_cells  # the test covers both kinds of cell


def random_cell_mass(rng, n: int) -> np.ndarray:
    m = rng.random(n)
    return m / m.sum()


@pytest.mark.parametrize("seed", range(3))
def test_spread_then_project_gives_back_the_cell_masses(setup, seed):
    region, grid, mask, cm = setup
    mass = random_cell_mass(np.random.default_rng(seed), cm.n_cells)
    voxels = cm.spread(mass)
    assert voxels.shape == mask.shape
    assert np.all(voxels[~mask] == 0) and np.all(voxels >= 0)
    has = cm.cells_with_voxels()
    back = cm.project(voxels)
    assert np.allclose(back[has], mass[has], rtol=1e-12)
    assert np.all(back[~has] == 0)
    assert voxels.sum() == pytest.approx(mass[has].sum(), rel=1e-12)
    # plain spread: equal shares over a cell's in-region voxels, at every height
    for i, j, k in np.argwhere(mask)[::37]:
        c = cm.cell_of_column[i, j]
        if c >= 0:
            assert voxels[i, j, k] == pytest.approx(mass[c] / cm.counts[c], rel=1e-12)


def test_weighted_spread_conserves_mass_and_follows_the_weights(setup):
    region, grid, mask, cm = setup
    rng = np.random.default_rng(4)
    mass = random_cell_mass(rng, cm.n_cells)
    weights = rng.random(mask.shape) * (rng.random(mask.shape) < 0.5)  # many zero weights
    zero_cell = int(np.flatnonzero(cm.cells_with_voxels())[0])
    in_zero = (cm.cell_of_column[:, :, None] == zero_cell) & mask
    weights[in_zero] = 0.0  # one cell whose voxels all weigh 0: equal shares there
    voxels = cm.spread(mass, weights)
    has = cm.cells_with_voxels()
    assert np.allclose(cm.project(voxels)[has], mass[has], rtol=1e-12)
    assert np.all(voxels[~mask] == 0)
    assert np.allclose(voxels[in_zero], mass[zero_cell] / in_zero.sum(), rtol=1e-12)
    # elsewhere: proportional to the weights within each cell
    for c in np.flatnonzero(has):
        if c == zero_cell:
            continue
        sel = (cm.cell_of_column[:, :, None] == c) & mask
        w = weights[sel]
        if w.sum() > 0:
            assert np.allclose(voxels[sel], mass[c] * w / w.sum(), rtol=1e-12, atol=1e-300)


def test_project_of_a_3d_belief_is_its_column_marginal(setup):
    region, grid, mask, cm = setup
    rng = np.random.default_rng(5)
    belief = rng.random(mask.shape) * mask
    belief /= belief.sum()
    cells = cm.project(belief)
    want = np.zeros(cm.n_cells)
    for i, j, k in np.argwhere(mask):
        c = column_cell(region, grid, i, j)
        if c >= 0:
            want[c] += belief[i, j, k]
    assert np.allclose(cells, want, rtol=1e-12)
    # what falls outside the region's cells is not counted
    outside = cm.cell_of_column[:, :, None].repeat(16, axis=2) < 0
    assert cells.sum() == pytest.approx(1.0 - belief[outside].sum())


def test_a_half_seen_column_has_seen_fraction_one_half():
    region = SearchRegion2D.from_occupancy_grid(
        np.zeros((4, 4), bool), (0.0, 0.0), CELL, (0.15, 0.15)
    )
    grid = VoxelGrid((0.0, 0.0, 0.0), 0.1, 16)  # aligned: every cell holds 3 x 3 columns
    mask = np.ones((16, 16, 16), bool)
    cm = ColumnMap(region, grid, mask)
    target = np.ravel_multi_index((1, 2), region.shape)
    cols = np.argwhere(cm.cell_of_column == target)
    assert len(cols) == 9
    seen = np.array([[i, j, k] for i, j in cols for k in range(8)])  # the lower half of each column
    f = cm.seen_fraction(seen)
    assert f[target] == pytest.approx(0.5)
    assert np.all(np.delete(f, target) == 0)
    # 2 of its 9 columns seen whole, at all heights
    seen = np.array([[i, j, k] for i, j in cols[:2] for k in range(16)])
    assert cm.seen_fraction(seen)[target] == pytest.approx(2 / 9)
    assert np.all(cm.seen_fraction(np.zeros((0, 3), int)) == 0)


def test_seen_fraction_counts_only_in_region_voxels(setup):
    region, grid, mask, cm = setup
    rng = np.random.default_rng(6)
    seen = np.argwhere(rng.random(mask.shape) < 0.3)
    f = cm.seen_fraction(seen)
    want_seen = np.zeros(cm.n_cells)
    for i, j, k in seen:
        c = column_cell(region, grid, i, j)
        if c >= 0 and mask[i, j, k]:
            want_seen[c] += 1
    want = np.divide(want_seen, cm.counts, out=np.zeros(cm.n_cells), where=cm.counts > 0)
    assert np.allclose(f, want)
    assert np.all((f >= 0) & (f <= 1))
    all_voxels = np.argwhere(np.ones(mask.shape, bool))
    assert np.allclose(cm.seen_fraction(all_voxels), cm.cells_with_voxels().astype(float))


def test_cell_log_mass_is_the_log_of_the_column_marginal_without_overflow(setup):
    region, grid, mask, cm = setup
    rng = np.random.default_rng(6)
    values = rng.random(mask.shape) * mask
    logs = np.where(mask, np.log(np.maximum(values, 1e-300)), -np.inf)
    want = cm.project(np.where(mask, values, 0.0))
    got = cm.cell_log_mass(logs)
    has = want > 0
    assert np.allclose(np.exp(got[has]), want[has], rtol=1e-10)
    assert np.all(np.isneginf(got[~cm.cells_with_voxels()]))
    # shifted by 2000 in log space (e^2000 overflows): the same, shifted
    assert np.allclose(cm.cell_log_mass(logs + 2000.0)[has], got[has] + 2000.0, rtol=1e-12)
