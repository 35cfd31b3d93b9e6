"""node_distances: the K x K floor lengths between graph nodes. On the fine raster (small areas)
they are floor_distances' numbers exactly; on the sub-lattice of larger areas they are lengths of
real paths, within a stated bound of the shortest ones, and connected cells always get finite
lengths; and mass_within, the windowed candidate score."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from genmos.bench.globalplan import tiled_lobby
from genmos.global2d.graph2d import (
    PATH_PIXELS,
    coarsening,
    floor_distances,
    lattice_graph,
    mass_within,
    node_distances,
)
from genmos.global2d.region2d import FINE, SearchRegion2D
from genmos.scene import boxes_points


def lobby_region(n: int) -> SearchRegion2D:
    points, area = tiled_lobby(n, 0.05)
    return SearchRegion2D.from_point_cloud(points, (2.8, 0.45), 0.3, area)


def some_cells(region: SearchRegion2D, k: int, seed: int) -> np.ndarray:
    cells = np.argwhere(region.reachable)
    return cells[np.random.default_rng(seed).choice(len(cells), k, replace=False)]


def exact(region: SearchRegion2D, cells: np.ndarray) -> np.ndarray:
    return floor_distances(region, cells)[:, np.ravel_multi_index(tuple(cells.T), region.shape)]


def test_coarsening_is_the_smallest_power_of_two_within_the_budget():
    assert coarsening((114, 114)) == 1  # the 25 m^2 lobby: the fine raster itself
    assert coarsening((256, 256)) == 1 and coarsening((257, 256)) == 2
    assert coarsening((816, 816)) == 4  # 1,600 m^2
    for shape in [(1, 1), (300, 7), (1000, 1000), (5000, 30)]:
        f = coarsening(shape)
        assert np.ceil(shape[0] / f) * np.ceil(shape[1] / f) <= PATH_PIXELS
        assert f == 1 or np.ceil(shape[0] / (f // 2)) * np.ceil(shape[1] / (f // 2)) > PATH_PIXELS


@pytest.mark.parametrize("seed", range(3))
def test_small_areas_get_the_fine_rasters_numbers_exactly(seed):
    region = lobby_region(1)  # the bench hier lobby: its search must not change
    cells = some_cells(region, 12, seed)
    assert np.array_equal(node_distances(region, cells), exact(region, cells))


@pytest.mark.parametrize("budget, f", [(2**14, 2), (2**12, 4)])
def test_lattice_lengths_are_within_the_bound_of_the_shortest(budget, f):
    """The bound the module states: never shorter than the fine raster's shortest path but for
    the joins (2 x sqrt 2 x f fine pixels), and at most 10% + 5 lattice steps longer."""
    region = lobby_region(2)  # 100 m^2, four rooms joined by doors, furniture everywhere
    assert coarsening(region.fine_reachable.shape, budget) == f
    for seed in range(3):
        cells = some_cells(region, 12, seed)
        got, want = node_distances(region, cells, budget), exact(region, cells)
        assert np.isfinite(got).all()
        assert np.all(got >= want - 2 * np.sqrt(2) * f * FINE)
        assert np.all(got <= 1.1 * want + 5 * f * FINE)
        assert np.array_equal(got, got.T) and np.all(np.diag(got) == 0)


def test_lattice_edges_are_fine_paths_of_the_same_length():
    """Every lattice edge's f straight or diagonal fine steps lie on free pixels."""
    rng = np.random.default_rng(3)
    free = rng.random((37, 29)) > 0.15
    for f in (2, 4):
        graph, shape = lattice_graph(free, f)
        g = graph.tocoo()
        a = np.array(np.unravel_index(g.row, tuple(shape))).T * f + f // 2
        b = np.array(np.unravel_index(g.col, tuple(shape))).T * f + f // 2
        step = (b - a) // f
        assert set(map(tuple, np.abs(step))) <= {(1, 0), (0, 1), (1, 1)}
        assert np.allclose(g.data, np.linalg.norm(step, axis=1) * f)
        for k in range(f + 1):
            p = a + k * step
            assert np.all(free[p[:, 0], p[:, 1]])


def test_a_node_beside_a_passage_the_lattice_misses_gets_exact_lengths():
    """Two rooms of 0.05 m pixels joined by a one-pixel passage at iy = 9, which no lattice line
    (f = 4: pixels 2, 6, 10, ...) nor diagonal passes: the smaller room's nodes take the fine
    raster's lengths, and every length is finite."""
    occ = np.zeros((40, 20), bool)
    occ[20, :] = True
    occ[20, 9] = False
    region = SearchRegion2D.from_occupancy_grid(occ, (0.0, 0.0), FINE, (0.1, 0.1), robot_radius=0)
    assert region.reachable[30, 5]  # the far room is reachable through the passage
    cells = np.array([[3, 5], [12, 15], [30, 5], [36, 17]])
    budget = 10 * 5  # 40 x 20 pixels coarsened by 4: 10 x 5 lattice points
    assert coarsening(region.fine_reachable.shape, budget) == 4
    got, want = node_distances(region, cells, budget), exact(region, cells)
    assert np.isfinite(got).all()
    np.testing.assert_allclose(got[2:], want[2:], rtol=1e-12)  # the far room's: the fine ones
    np.testing.assert_allclose(got[:, 2:], want[:, 2:], rtol=1e-12)
    assert np.all(got >= want - 2 * np.sqrt(2) * 4 * FINE)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), budget=st.sampled_from([2**10, 2**11, 2**12]))
def test_lattice_lengths_on_random_furniture_are_finite_and_never_too_short(seed, budget):
    rng = np.random.default_rng(seed)
    boxes = [((0.0, 0.0, -0.05), (4.0, 4.0, 0.0))]
    for _ in range(6):
        lo = rng.uniform(0.3, 3.3, 2)
        hi = lo + rng.uniform(0.1, 0.6, 2)
        boxes.append(((lo[0], lo[1], 0.0), (hi[0], hi[1], 0.8)))
    pts = boxes_points(boxes, 0.05)
    region = SearchRegion2D.from_point_cloud(pts, (0.1, 0.1), 0.3, ((0, 0, -0.1), (4, 4, 1.5)))
    cells = some_cells(region, min(8, int(region.reachable.sum())), seed)
    f = coarsening(region.fine_reachable.shape, budget)
    got, want = node_distances(region, cells, budget), exact(region, cells)
    assert np.array_equal(np.isfinite(got), np.isfinite(want))
    fin = np.isfinite(want)
    assert np.all(got[fin] >= want[fin] - 2 * np.sqrt(2) * f * FINE)


@settings(max_examples=40, deadline=None)
@given(
    nx=st.integers(1, 30),
    ny=st.integers(1, 30),
    cell=st.sampled_from([0.1, 0.3, 0.45]),
    radius=st.floats(0.05, 3.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_mass_within_is_the_all_cells_sum(nx, ny, cell, radius, seed):
    """The windowed score of graph candidates against the sum over every cell of the area."""
    rng = np.random.default_rng(seed)
    region = SearchRegion2D.from_occupancy_grid(
        np.zeros((nx, ny), bool), (-0.7, 1.3), cell, (-0.7 + cell / 2, 1.3 + cell / 2)
    )
    mass = rng.random((nx, ny)) * (rng.random((nx, ny)) < 0.6)
    lo, hi = region.origin, region.origin + np.array([nx, ny]) * cell
    xy = np.concatenate([rng.uniform(lo - 1, hi + 1, (30, 2)), region.centers()[:5]])
    d2 = ((xy[:, None, :] - region.centers()[None]) ** 2).sum(axis=2)
    want = (d2 <= radius**2) @ mass.ravel()
    np.testing.assert_allclose(mass_within(region, xy, mass, radius), want, rtol=1e-12, atol=1e-12)
