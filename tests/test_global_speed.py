"""The fast paths of a global plan give the old numbers: box masses from a summed-area table
against per-box sums, box centres against the brute-force search; the tiled lobby's rooms are
joined by their doors."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from genmos.global2d.region2d import SearchRegion2D
from genmos.global2d.views2d import BoxMass, best_box_center, local_box_cells, local_box_center


def brute_best_box_center(robot_xy, extent, region, mass, area_lo, area_hi, margin=0.3):
    """The search as it was: every candidate box's mass summed over all cells."""
    robot = np.asarray(robot_xy, float)[:2]
    reach = max(extent / 2 - margin, 0.0)
    offsets = np.arange(-reach, reach + 1e-9, region.cell_size)
    offsets = np.unique(np.concatenate([offsets, -offsets, [0.0]]))
    cand = robot + np.stack(np.meshgrid(offsets, offsets, indexing="ij"), -1).reshape(-1, 2)
    cand = np.array([local_box_center(c, extent, area_lo, area_hi) for c in cand])
    centers = region.centers()
    inside = np.all(np.abs(centers[None, :, :] - cand[:, None, :]) <= extent / 2, axis=2)
    held = inside.astype(float) @ np.asarray(mass, float).ravel()
    dist = np.linalg.norm(cand - robot, axis=1)
    return cand[np.lexsort((dist, -np.round(held, 12)))[0]]


def region_of(nx: int, ny: int, cell: float, origin=(0.0, 0.0)) -> SearchRegion2D:
    return SearchRegion2D.from_occupancy_grid(
        np.zeros((nx, ny), bool), origin, cell, (origin[0] + cell / 2, origin[1] + cell / 2)
    )


@settings(max_examples=60, deadline=None)
@given(
    nx=st.integers(1, 25),
    ny=st.integers(1, 25),
    cell=st.sampled_from([0.1, 0.25, 0.3]),
    extent=st.floats(0.2, 4.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_box_mass_is_the_sum_over_the_box_cells(nx, ny, cell, extent, seed):
    rng = np.random.default_rng(seed)
    region = region_of(nx, ny, cell, origin=(-1.3, 0.7))
    mass = rng.random(nx * ny) * (rng.random(nx * ny) < 0.5)
    lo, hi = region.origin, region.origin + np.array([nx, ny]) * cell
    # box centres anywhere, on cell centres (the boundary case) and off the area
    centers = np.concatenate(
        [
            rng.uniform(lo - extent, hi + extent, (20, 2)),
            region.centers()[rng.integers(nx * ny, size=10)],
            region.centers()[rng.integers(nx * ny, size=5)] + extent / 2,
        ]
    )
    got = BoxMass(region, mass, extent).held(centers)
    want = [mass[local_box_cells(region, c, extent).ravel()].sum() for c in centers]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(4, 30),
    extent=st.sampled_from([1.6, 3.2]),
    prior=st.sampled_from(["random", "uniform", "corner", "sparse"]),
    seed=st.integers(0, 2**31 - 1),
)
def test_best_box_center_matches_the_brute_force_search(n, extent, prior, seed):
    rng = np.random.default_rng(seed)
    region = region_of(n, n, 0.25)
    side = n * 0.25
    if prior == "uniform":  # ties everywhere: the nearest box must win, as before
        mass = np.full(n * n, 1.0 / (n * n))
    elif prior == "corner":
        mass = np.all(region.centers() > side * 0.8, axis=1).astype(float)
    elif prior == "sparse":
        mass = (rng.random(n * n) < 0.05).astype(float)
    else:
        mass = rng.random(n * n)
        mass /= mass.sum()
    for robot in rng.uniform(0, side, (4, 2)):
        fast = best_box_center(robot, extent, region, mass, (0, 0), (side, side), margin=0.3)
        slow = brute_best_box_center(robot, extent, region, mass, (0, 0), (side, side))
        np.testing.assert_array_equal(fast, slow)


def test_one_box_mass_serves_many_calls():
    region = region_of(20, 20, 0.25)
    mass = np.random.default_rng(3).random(400)
    table = BoxMass(region, mass, 3.2)
    for robot in ((1.0, 1.0), (4.0, 2.5), (2.5, 4.9)):
        shared = best_box_center(robot, 3.2, region, mass, (0, 0), (5, 5), box_mass=table)
        np.testing.assert_array_equal(
            shared, brute_best_box_center(robot, 3.2, region, mass, (0, 0), (5, 5))
        )
