"""SearchRegion2D from point clouds (floor, obstacle and occlusion bands; reachability by clearance
and flood fill from the robot) and from occupancy grids."""

from __future__ import annotations

import numpy as np
import pytest

from genmos.global2d.region2d import FINE, SearchRegion2D
from genmos.scene import boxes_points, table

ROOM = ((0.0, 0.0, -0.1), (3.0, 3.0, 1.5))
FLOOR = ((0.0, 0.0, -0.05), (3.0, 3.0, 0.0))
ROBOT = (0.6, 1.5)
RADIUS = 0.25


def cloud(*boxes) -> np.ndarray:
    return boxes_points([FLOOR, *boxes], 0.03)


def region_of(points, robot=ROBOT, **kw) -> SearchRegion2D:
    kw.setdefault("robot_radius", RADIUS)
    return SearchRegion2D.from_point_cloud(points, robot, 0.3, ROOM, **kw)


def centers_grid(region: SearchRegion2D) -> np.ndarray:
    return region.centers().reshape(region.shape + (2,))


def obstacle_xy(points: np.ndarray, band=(0.1, 1.0)) -> np.ndarray:
    sel = (points[:, 2] >= band[0]) & (points[:, 2] <= band[1])
    return points[sel, :2]


def clearance(region: SearchRegion2D, points: np.ndarray) -> np.ndarray:
    """Distance (m) from each cell centre to the nearest obstacle-band point."""
    c = region.centers()
    obs = obstacle_xy(points)
    d = np.sqrt(((c[:, None, :] - obs[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
    return d.reshape(region.shape)


def test_grid_geometry_and_cell_lookup():
    region = region_of(cloud())
    assert (
        region.shape == (10, 10) and np.allclose(region.origin, (0, 0)) and region.cell_size == 0.3
    )
    cells = np.argwhere(np.ones(region.shape, bool))
    back, inside = region.cell_of(region.centers(cells))
    assert inside.all() and np.array_equal(back, cells)
    _, inside = region.cell_of(np.array([[-0.01, 1.0], [1.0, 3.01], [2.99, 0.0]]))
    assert inside.tolist() == [False, False, True]


def test_an_empty_room_is_all_search_and_reachable_away_from_nothing():
    region = region_of(cloud())
    assert region.search.all() and not region.obstacles.any() and not region.occluders.any()
    assert region.reachable.all()


def test_a_wall_splits_the_room_and_the_far_side_is_unreachable():
    wall = ((1.45, 0.0, 0.0), (1.55, 3.0, 1.2))
    pts = cloud(wall)
    region = region_of(pts)
    x = centers_grid(region)[..., 0]
    assert region.search.all()  # floor everywhere, wall cells too: targets may be anywhere known
    assert (
        region.obstacles[4].all() and region.obstacles[5].all()
    )  # cells [1.2, 1.5) and [1.5, 1.8)
    assert region.occluders[4].all() and region.occluders[5].all()  # 1.2 m tall: blocks the view
    assert not region.obstacles[:4].any() and not region.obstacles[6:].any()
    assert not region.reachable[x > 1.5].any()  # the far side
    assert region.reachable[
        x < 1.45 - RADIUS - FINE * 1.5
    ].all()  # the near side, clear of the wall
    # from the far side it is the other way round
    far = region_of(pts, robot=(2.4, 1.5))
    assert far.reachable[x > 1.55 + RADIUS + FINE * 1.5].all() and not far.reachable[x < 1.5].any()


@pytest.mark.parametrize(("gap", "through"), [(1.0, True), (0.3, False)])
def test_a_door_lets_the_robot_through_only_if_wide_enough(gap, through):
    lo, hi = 1.5 - gap / 2, 1.5 + gap / 2
    walls = (((1.45, 0.0, 0.0), (1.55, lo, 1.2)), ((1.45, hi, 0.0), (1.55, 3.0, 1.2)))
    region = region_of(cloud(*walls))
    x = centers_grid(region)[..., 0]
    assert region.reachable[x < 1.0].any()
    assert region.reachable[x > 2.0].any() == through


def test_reachable_cells_keep_the_robot_radius_from_obstacles():
    pts = cloud(((1.45, 0.0, 0.0), (1.55, 2.0, 1.2)), *table(2.3, 2.2, 0.8, 0.6, 0.7))
    region = region_of(pts)
    d = clearance(region, pts)
    # the clearance is worked out on a 0.05 m raster: allow one pixel diagonal of error
    assert np.all(d[region.reachable] > RADIUS - FINE * np.sqrt(2))
    # and the region is not trivially small: every cell well clear of obstacles and on the near
    # side of the wall's end, or past it, is reached (the room is connected around the wall)
    assert region.reachable[d > RADIUS + FINE * np.sqrt(2)].mean() > 0.95


def test_cells_under_a_table_are_search_cells_but_not_reachable():
    pts = cloud(*table(2.0, 1.5, 1.0, 0.8, 0.7))
    region = region_of(pts)
    c = centers_grid(region)
    under = (np.abs(c[..., 0] - 2.0) < 0.5) & (np.abs(c[..., 1] - 1.5) < 0.4)
    assert under.sum() >= 6
    assert region.search[under].all()
    assert region.obstacles[under].all()  # the top at 0.7 m is in the obstacle band
    assert not region.occluders[under].any()  # but below eye level (occlusion band 0.8-1.3 m)
    assert not region.reachable[under].any()
    assert region.reachable[c[..., 0] < 1.0].all()


def test_an_overhang_occludes_the_view_but_not_the_base():
    shelf = ((2.15, 0.0, 1.1), (3.0, 3.0, 1.2))  # a high board: above the obstacle band
    region = region_of(cloud(shelf))
    x = centers_grid(region)[..., 0]
    assert region.occluders[x > 2.0].all() and not region.occluders[x < 2.0].any()
    assert not region.obstacles.any()
    assert region.reachable.all()


def test_points_above_all_bands_or_outside_the_area_are_ignored():
    base = region_of(cloud())
    lamp = ((1.0, 1.0, 1.4), (1.3, 1.3, 1.45))  # above the occlusion band
    outside = ((5.0, 5.0, 0.0), (6.0, 6.0, 1.0))
    other = region_of(cloud(lamp, outside))
    for name in ("search", "obstacles", "occluders", "reachable"):
        assert np.array_equal(getattr(base, name), getattr(other, name)), name


def test_a_robot_off_the_free_floor_starts_from_the_nearest_free_spot():
    pts = cloud(*table(2.0, 1.5, 1.0, 0.8, 0.7))
    a = region_of(pts)
    b = region_of(pts, robot=(2.0, 1.5))  # under the table
    assert np.array_equal(a.reachable, b.reachable)


def test_without_floor_points_the_wall_still_splits_the_room():
    wall = ((1.45, 0.0, 0.09), (1.55, 3.0, 1.2))  # not even its foot in the floor band
    region = region_of(boxes_points([wall], 0.03))
    x = centers_grid(region)[..., 0]
    assert region.search.all()
    assert region.reachable[x < 1.0].all() and not region.reachable[x > 1.5].any()


def test_the_floor_is_assumed_where_no_obstacle_is_seen():
    """Floor points in the left half only (a depth sensor sees little floor far away): the right
    half is floor too, searched and reached; floor-band points are never obstacles."""
    half = ((0.0, 0.0, -0.05), (1.45, 3.0, 0.0))
    post = ((0.95, 0.95, 0.0), (1.15, 1.15, 0.5))
    region = region_of(boxes_points([half, post], 0.03))
    x = centers_grid(region)[..., 0]
    assert region.search.all()
    assert region.reachable[x > 1.6].all()
    assert region.obstacles.sum() == 1 and region.obstacles[3, 3]  # the post, not the floor


def test_errors():
    with pytest.raises(ValueError, match="area_box"):
        SearchRegion2D.from_point_cloud(np.zeros((0, 3)), ROBOT)
    with pytest.raises(ValueError, match="free floor"):
        region_of(cloud(((0.0, 0.0, 0.2), (3.0, 3.0, 0.3))))  # a lid over everything
    with pytest.raises(ValueError, match="2D"):
        SearchRegion2D.from_occupancy_grid(np.zeros(5, bool), (0, 0), 0.3, ROBOT)


def test_from_an_occupancy_grid():
    occ = np.zeros((10, 8), bool)
    occ[4, :] = True  # a wall
    occ[7, 2] = True
    region = SearchRegion2D.from_occupancy_grid(occ, (1.0, -1.0), 0.3, (1.3, 0.0))
    assert region.shape == (10, 8) and np.allclose(region.origin, (1.0, -1.0))
    assert region.search.all()
    assert np.array_equal(region.obstacles, occ) and np.array_equal(region.occluders, occ)
    assert region.reachable[:4].all() and not region.reachable[4:].any()
    view = np.zeros_like(occ)
    view[2, 2] = True
    other = SearchRegion2D.from_occupancy_grid(occ, (1.0, -1.0), 0.3, (1.3, 0.0), occluders=view)
    assert np.array_equal(other.occluders, view) and np.array_equal(
        other.reachable, region.reachable
    )
    # a radius of more than a cell keeps the robot two cells from the wall and the post
    wide = SearchRegion2D.from_occupancy_grid(occ, (1.0, -1.0), 0.3, (1.3, 0.0), robot_radius=0.35)
    assert wide.reachable[:3].all() and not wide.reachable[3:].any()
    far = SearchRegion2D.from_occupancy_grid(occ, (1.0, -1.0), 0.3, (3.0, 0.0), robot_radius=0.35)
    assert not far.reachable[7, 2] and not far.reachable[6, 2] and far.reachable[6, 5]


@pytest.mark.parametrize("side", [3.0, 3.1])
def test_walls_on_the_area_boundary_keep_the_robot_away(side):
    """Walls at both ends of the area (on its min and max faces, and just outside) count for the
    clearance like any other obstacle: the reachable cells are the same distance from all of them."""
    t = 0.05
    walls = [
        ((-t, 0.0, 0.0), (0.0, side, 1.2)),  # its face on the min boundary
        ((side, 0.0, 0.0), (side + t, side, 1.2)),  # its face on the max boundary
        ((0.0, -0.1, 0.0), (side, -0.05, 1.2)),  # just outside
        ((0.0, side + 0.05, 0.0), (side, side + 0.1, 1.2)),
    ]
    floor = ((-t, -t, -0.05), (side + t, side + t, 0.0))
    pts = boxes_points([floor, *walls], 0.03)
    region = SearchRegion2D.from_point_cloud(
        pts, (side / 2, side / 2), 0.3, ((0, 0, -0.1), (side, side, 1.5))
    )
    d = clearance(region, pts)
    assert np.all(d[region.reachable] > RADIUS - FINE * np.sqrt(2))
    assert region.reachable[d > RADIUS + FINE * np.sqrt(2)].all()
    assert region.obstacles[0].all() and region.obstacles[-1].all()  # the faces on the boundary


def test_an_area_of_whole_cells_has_no_extra_row():
    """2.1 / 0.3 is 7.000000000000001 in floating point: still 7 cells, not 8."""
    pts = boxes_points([((0.0, 0.0, -0.05), (2.1, 0.9, 0.0))], 0.03)
    region = SearchRegion2D.from_point_cloud(pts, (1.0, 0.45), 0.3, ((0, 0, -0.1), (2.1, 0.9, 1.0)))
    assert region.shape == (7, 3)
    assert region.search.all()  # the floor points on the max faces land in the edge cells


def test_the_fine_raster_agrees_with_the_cells():
    pts = cloud(((1.45, 0.0, 0.0), (1.55, 2.0, 1.2)), *table(2.3, 2.2, 0.8, 0.6, 0.7))
    region = region_of(pts)
    assert region.fine == FINE and region.fine_reachable is not None
    pix = region.fine_pixel(region.centers())
    assert np.array_equal(
        region.fine_reachable[tuple(pix.T)].reshape(region.shape), region.reachable
    )
    # it reaches robot_radius past the area, where the robot never is
    assert np.all(region.fine_origin < region.origin - RADIUS)
    pad = int(round((region.origin[0] - region.fine_origin[0]) / FINE))
    assert not region.fine_reachable[:pad].any() and not region.fine_reachable[:, :pad].any()
