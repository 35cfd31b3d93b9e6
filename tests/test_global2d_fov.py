"""The 2D fan field of view: range and angle limits, occlusion by occluder cells on hand-made maps,
and exact agreement with a brute-force segment-against-square reference on random maps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from genmos.global2d.fov2d import fan_visible
from genmos.global2d.region2d import SearchRegion2D

N = 9  # hand-made maps: N x N cells of 1 m, origin (0, 0): cell (i, j) has centre (i + .5, j + .5)


def grid_region(occluders: np.ndarray, cell: float = 1.0, origin=(0.0, 0.0)) -> SearchRegion2D:
    """A region whose only obstacles are ``occluders`` (the robot stands in a free corner)."""
    free = np.argwhere(~occluders)[0]
    robot = np.asarray(origin) + (free + 0.5) * cell
    return SearchRegion2D.from_occupancy_grid(occluders, origin, cell, robot, robot_radius=0.0)


def empty(n: int = N) -> np.ndarray:
    return np.zeros((n, n), dtype=bool)


def fan_reference(
    region: SearchRegion2D, xy, yaw: float, fov_deg: float, far: float, near: float = 0.0
) -> np.ndarray:
    """Range and angle test alone, one cell at a time with scalar math."""
    out = np.zeros(region.shape, dtype=bool)
    for i in range(region.shape[0]):
        for j in range(region.shape[1]):
            cx, cy = region.origin + (np.array([i, j]) + 0.5) * region.cell_size
            dx, dy = cx - xy[0], cy - xy[1]
            dist = math.hypot(dx, dy)
            diff = math.atan2(dy, dx) - yaw
            ang = abs(math.atan2(math.sin(diff), math.cos(diff)))
            out[i, j] = near <= dist <= far and ang <= math.radians(fov_deg) / 2 + 1e-12
    return out


def segment_touches(p: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether segment p->q meets the closed square [lo, hi] somewhere past p (Liang-Barsky)."""
    t0, t1 = 0.0, 1.0
    d = q - p
    for k in range(2):
        if abs(d[k]) < 1e-12:
            if not lo[k] <= p[k] <= hi[k]:
                return False
            continue
        a, b = sorted(((lo[k] - p[k]) / d[k], (hi[k] - p[k]) / d[k]))
        t0, t1 = max(t0, a), min(t1, b)
    return t1 >= t0 - 1e-12 and t1 > 1e-9


def occlusion_reference(region: SearchRegion2D, xy, yaw, fov_deg, far, near=0.0) -> np.ndarray:
    """Brute force: a fan cell is seen unless the segment to its centre meets an occluder square
    (other than itself, and other than the squares the camera stands in or on)."""
    xy = np.asarray(xy, float)
    out = fan_reference(region, xy, yaw, fov_deg, far, near)
    s = region.cell_size
    for cell in np.argwhere(out):
        q = region.origin + (cell + 0.5) * s
        for occ in np.argwhere(region.occluders):
            if tuple(occ) == tuple(cell):
                continue
            lo = region.origin + occ * s
            if np.all((xy >= lo - 1e-9) & (xy <= lo + s + 1e-9)):  # the camera's own square
                continue
            if segment_touches(xy, q, lo, lo + s):
                out[tuple(cell)] = False
                break
    return out


def test_without_occluders_the_fan_is_range_and_angle():
    region = grid_region(empty())
    rng = np.random.default_rng(1)
    for _ in range(20):
        xy = rng.random(2) * N
        yaw = float(rng.uniform(-2 * np.pi, 2 * np.pi))
        fov, far = float(rng.uniform(20, 120)), float(rng.uniform(1, 8))
        near = float(rng.uniform(0, 1))
        got = fan_visible(region, xy, yaw, fov, far, near)
        assert np.array_equal(got, fan_reference(region, xy, yaw, fov, far, near))


def test_range_limits():
    region = grid_region(empty())
    xy = (0.5, 4.5)  # centre of cell (0, 4), looking along +x
    seen = fan_visible(region, xy, 0.0, 10.0, far=2.5, near=1.5)
    row = [bool(seen[i, 4]) for i in range(N)]
    # centres at distances 0, 1, 2, 3...: only the one at 2 m lies in [1.5, 2.5]
    assert row == [False, False, True] + [False] * (N - 3)
    assert seen.sum() == 1


def test_angle_limits():
    region = grid_region(empty())
    xy = (0.5, 4.5)
    seen = fan_visible(region, xy, 0.0, 60.0, far=20.0)
    assert seen[3, 5]  # 18.4 deg off the axis
    assert not seen[3, 6]  # 33.7 deg: outside the 30 deg half angle
    assert not seen[3, 2]  # the same on the other side
    assert seen[6, 7]  # 26.6 deg
    middle = fan_visible(region, (4.5, 4.5), 0.0, 60.0, far=20.0)
    assert not middle[:4].any()  # nothing behind the camera
    assert np.array_equal(middle[5:], fan_reference(region, (4.5, 4.5), 0.0, 60.0, 20.0)[5:])


@pytest.mark.parametrize("yaw", [np.pi, -np.pi, 3 * np.pi])
def test_heading_wraps_around(yaw):
    region = grid_region(empty())
    xy = (8.5, 4.5)  # right edge, looking along -x
    seen = fan_visible(region, xy, yaw, 60.0, far=20.0)
    assert seen[5, 5] and seen[0, 4] and not seen[5, 6]
    assert not seen[8:, :4].any()
    assert np.array_equal(seen, fan_visible(region, xy, np.pi, 60.0, far=20.0))


def test_a_wall_cell_hides_the_cells_behind_it_and_is_seen_itself():
    occ = empty()
    occ[3, 4] = True
    region = grid_region(occ)
    seen = fan_visible(region, (0.5, 4.5), 0.0, 10.0, far=20.0)
    assert seen[1, 4] and seen[2, 4]  # in front of the wall
    assert seen[3, 4]  # the first occluder on the line is seen
    assert not seen[4:, 4].any()  # everything behind it is hidden


def test_only_the_first_of_two_occluders_is_seen():
    occ = empty()
    occ[3, 4] = occ[4, 4] = True
    region = grid_region(occ)
    seen = fan_visible(region, (0.5, 4.5), 0.0, 10.0, far=20.0)
    assert seen[3, 4] and not seen[4, 4] and not seen[5, 4]


def test_a_full_wall_hides_the_far_side_but_a_door_lets_a_line_through():
    occ = empty()
    occ[4, :] = True
    region = grid_region(occ)
    xy = (1.5, 4.5)
    seen = fan_visible(region, xy, 0.0, 120.0, far=20.0)
    assert not seen[5:].any()
    fan = fan_reference(region, np.array(xy), 0.0, 120.0, 20.0)
    assert seen[4, 3:6].all()  # the wall cells straight ahead are seen
    assert not (seen[4] & ~fan[4]).any()  # (oblique ones may hide behind their neighbours)
    assert np.array_equal(seen, occlusion_reference(region, xy, 0.0, 120.0, 20.0))
    assert np.array_equal(seen[:4], fan[:4])
    occ[4, 4] = False  # a door straight ahead
    seen = fan_visible(grid_region(occ), xy, 0.0, 120.0, far=20.0)
    assert seen[5:, 4].all()  # the line through the door
    assert not seen[5:, 0].any() and not seen[5:, 8].any()


def test_a_diagonal_wall_of_corner_touching_cells_is_a_wall():
    """Occluders (i, 8 - i) touch only at corners; no segment from one side reaches the other
    (the squares are closed: a segment through the corner between two of them is blocked)."""
    occ = empty()
    for i in range(N):
        occ[i, N - 1 - i] = True
    region = grid_region(occ)
    ii, jj = np.meshgrid(np.arange(N), np.arange(N), indexing="ij")
    beyond = ii + jj > N - 1
    for xy in [(0.5, 0.5), (1.5, 0.5), (2.5, 3.5), (0.5, 2.5), (3.2, 1.7), (1.0, 2.0)]:
        for yaw in np.radians([0, 30, 45, 60, 90]):
            seen = fan_visible(region, xy, yaw, 90.0, far=20.0)
            assert not (seen & beyond).any(), (xy, np.degrees(yaw), np.argwhere(seen & beyond))


def test_the_camera_cell_does_not_block():
    occ = empty()
    occ[0, 4] = True  # the camera stands in an occluder cell (under an overhang)
    region = grid_region(occ)
    seen = fan_visible(region, (0.5, 4.5), 0.0, 10.0, far=20.0)
    assert seen[1:, 4].all()


def test_occluders_are_independent_of_obstacles():
    obstacles = empty()
    occluders = empty()
    obstacles[3, 4] = True  # blocks the base, not the view
    occluders[5, 4] = True
    region = SearchRegion2D.from_occupancy_grid(
        obstacles, (0, 0), 1.0, (0.5, 0.5), occluders=occluders, robot_radius=0.0
    )
    seen = fan_visible(region, (0.5, 4.5), 0.0, 10.0, far=20.0)
    assert seen[3, 4] and seen[4, 4] and seen[5, 4] and not seen[6, 4]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_matches_brute_force_segment_tests_on_random_maps(seed):
    """Exact, not sampled: thin clips of a square's corner block too (a sampling step of a
    quarter cell let about 4% of the fan through such clips)."""
    rng = np.random.default_rng(seed)
    cell = 0.3
    for k in range(12):
        occ = rng.random((12, 12)) < 0.15
        region = grid_region(occ, cell=cell, origin=(-0.6, 0.3))
        if k % 3 == 0:
            xy = region.origin + (rng.integers(0, 12, 2) + 0.5) * cell  # a cell centre
        elif k % 3 == 1:
            xy = region.origin + rng.integers(0, 13, 2) * cell  # a cell corner
        else:
            xy = region.origin + rng.random(2) * 12 * cell
        yaw = float(rng.uniform(0, 2 * np.pi))
        fov, far, near = (
            float(rng.uniform(40, 120)),
            float(rng.uniform(1.0, 3.5)),
            float(rng.uniform(0, 0.3)),
        )
        got = fan_visible(region, xy, yaw, fov, far, near)
        want = occlusion_reference(region, xy, yaw, fov, far, near)
        assert np.array_equal(got, want), (k, xy, np.argwhere(got != want))


def test_adding_occluders_never_reveals_a_cell():
    rng = np.random.default_rng(7)
    for _ in range(10):
        occ = rng.random((14, 14)) < 0.1
        more = occ | (rng.random((14, 14)) < 0.1)
        xy, yaw = rng.random(2) * 14 * 0.3, float(rng.uniform(0, 2 * np.pi))
        a = fan_visible(grid_region(occ, 0.3), xy, yaw, 70.0, 3.0)
        b = fan_visible(grid_region(more, 0.3), xy, yaw, 70.0, 3.0)
        # a cell newly made an occluder may be seen now only if it was seen before
        assert not (b & ~a).any()


@pytest.mark.parametrize("seed", range(6))
def test_a_short_fan_in_a_large_area_is_the_reference_fan(seed):
    """fan_visible looks only at the cells within ``far`` of the camera: in an area much larger
    than the fan (the camera inside, on the edge or outside it) the result is still the
    all-cells reference."""
    rng = np.random.default_rng(seed)
    region = grid_region(empty(60), cell=0.3, origin=(-2.0, 1.0))
    for _ in range(15):
        xy = region.origin + rng.uniform(-1.0, 19.0, 2)
        yaw, fov, far = rng.uniform(-4, 4), rng.uniform(20, 180), rng.uniform(0.2, 4.0)
        near = rng.uniform(0, far / 2)
        got = fan_visible(region, xy, yaw, fov, far, near)
        assert np.array_equal(got, fan_reference(region, xy, yaw, fov, far, near))
