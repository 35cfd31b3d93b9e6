"""Local octrees sit on the area's map grid by whole voxels (#14 defect 1): a world point falls in
the same voxel of both grids, points exactly on voxel faces included (the lobby's box clouds put
many there), so the local occupancy is the map's, voxel for voxel."""

from __future__ import annotations

import numpy as np
import pytest
from test_hierarchy import make_search, points_in, world  # noqa: F401

from genmos.geometry import Box3D
from genmos.local3d.grid import VoxelGrid


def test_a_grid_on_an_anchor_counts_voxels_from_the_anchor():
    parent = VoxelGrid((0.0, 0.0, 0.0), 0.1, 64)
    child = VoxelGrid.on(parent, (2.5 - 1.6, 0.9, 0.0), 32)  # 0.8999999999999999
    assert child.offset == (9, 9, 0)
    assert np.allclose(child.origin, (0.9, 0.9, 0.0), atol=1e-12)  # the anchor + whole voxels
    faces = np.arange(9, 41) * 0.1  # 0.9, 1.0, ..., 4.0 as floats (many just off a face)
    pts = np.stack(np.meshgrid(faces, faces, faces[:20] - 0.9, indexing="ij"), -1).reshape(-1, 3)
    pv, pin = parent.to_voxel(pts)
    cv, cin = child.to_voxel(pts)
    assert cin.sum() > 0.9 * len(pts)
    assert np.array_equal(pv[cin], cv[cin] + np.array(child.offset))
    # at coarser levels too: a point's level-l voxel is the parent of its ground voxel
    for level in (1, 2, 3):
        cv2, cin2 = child.to_voxel(pts, level)
        assert np.array_equal(cin2, cin)
        assert np.array_equal(cv2[cin2], cv[cin2] >> level)
    # the centres of the same voxel are the same numbers
    c = np.array([[0, 0, 0], [5, 7, 3]])
    assert np.array_equal(child.center(c), parent.center(c + np.array(child.offset)))


def test_an_origin_off_the_anchor_lattice_is_refused():
    with pytest.raises(ValueError, match="origin"):
        VoxelGrid((0.95, 0.0, 0.0), 0.1, 32, anchor=(0.0, 0.0, 0.0))


def test_a_local_search_sees_the_map_occupancy_voxel_for_voxel(world):  # noqa: F811
    hs = make_search(world)
    box = Box3D([2.5, 2.5, 0.75], [3.2, 3.2, 1.5])  # box.min = 2.5 - 1.6 = 0.8999999999999999
    agent = hs._create_local(box, points_in(world, box))
    off = np.array(agent.grid.offset)
    assert np.allclose(agent.grid.lo, hs.map_grid.lo + off * hs.map_grid.resolution, atol=1e-12)
    m, n = agent.grid.size, hs.map_grid.shape
    local = agent.occupancy.dense(0)
    in_map = [slice(off[i], min(off[i] + m, n[i])) for i in range(3)]
    mapped = hs.map_occ.dense(0)[tuple(in_map)]
    part = local[tuple(slice(0, s) for s in mapped.shape)]
    # the local cloud is the box's points (the map has all): compare where the box is
    inside = np.zeros_like(part)
    k = agent.grid.to_voxel(points_in(world, box))[0]
    inside[tuple(k[np.all(k < np.array(part.shape), axis=1)].T)] = True
    assert part.sum() > 100
    assert np.array_equal(part, mapped & inside)


def test_the_map_grid_is_the_local_voxels_times_a_power_of_two():
    from genmos.global2d.areamap import map_grid

    lo, hi = np.zeros(3), np.array([5.0, 5.0, 1.5])
    assert map_grid(lo, hi, 0.1, 0.1).resolution == 0.1
    assert map_grid(lo, hi, 0.1, 0.2).resolution == 0.2  # never finer than the local voxels
    assert map_grid(lo, hi, 0.15, 0.1).resolution == 0.2
    # no cap: a 40 x 40 m floor keeps the local 0.1 m voxels (the capped cube had 0.4 m)
    big = map_grid(lo, np.array([40.0, 40.0, 1.5]), 0.1, 0.1)
    assert big.resolution == 0.1 and big.shape == (416, 416, 16)
    assert np.all(big.hi >= [40.0, 40.0, 1.5])
