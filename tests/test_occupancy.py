"""OccupancyOctree from arrays, open3d clouds and files, against brute-force voxelisation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree, PointCloudError, dilate_ball, load_points

GRID = VoxelGrid((-0.4, 0.2, 0.0), 0.1, 16)


def brute_voxelise(grid: VoxelGrid, points: np.ndarray, min_points: int = 1) -> np.ndarray:
    """Dense bool grid: voxels holding at least ``min_points`` finite points, by plain counting."""
    counts = np.zeros((grid.size,) * 3, dtype=np.int64)
    for p in points:
        if not np.all(np.isfinite(p)):
            continue
        idx = np.floor((p - np.asarray(grid.origin)) / grid.resolution).astype(int)
        if np.all((idx >= 0) & (idx < grid.size)):
            counts[tuple(idx)] += 1
    return counts >= min_points


def interior_points(grid: VoxelGrid, n: int, seed: int, spread: float = 1.0) -> np.ndarray:
    """Random points kept away from voxel faces (so float32 file round trips keep their voxel)."""
    rng = np.random.default_rng(seed)
    vox = rng.integers(0, grid.size, size=(n, 3))
    cells = vox + rng.uniform(0.1, 0.9, size=(n, 3))
    centre = grid.size / 2
    cells = centre + (cells - centre) * spread  # spread > 1 puts some points outside the grid
    return np.asarray(grid.origin) + cells * grid.resolution


def blocks_any(fine: np.ndarray, level: int) -> np.ndarray:
    m, k = fine.shape[0], 1 << level
    out = np.zeros((m // k,) * 3, dtype=bool)
    for idx in np.ndindex(out.shape):  # brute force on purpose
        i, j, h = (v * k for v in idx)
        out[idx] = fine[i : i + k, j : j + k, h : h + k].any()
    return out


def test_from_numpy_matches_brute_force_at_every_level():
    pts = interior_points(GRID, 400, 0)
    occ = OccupancyOctree(GRID)
    expected = brute_voxelise(GRID, pts)
    assert occ.add_points(pts) == expected.sum()
    assert np.array_equal(occ.dense(0), expected)
    all0 = np.argwhere(np.ones((16,) * 3, bool))
    for level in range(5):
        ref = blocks_any(expected, level)
        assert np.array_equal(occ.dense(level), ref)
        side = 16 >> level
        coords = np.argwhere(np.ones((side,) * 3, bool))
        assert np.array_equal(occ.is_occupied(coords, level), ref[tuple(coords.T)])
        assert occ.count(level) == ref.sum()
        assert np.array_equal(occ.occupied_voxels(level), np.argwhere(ref))
    assert np.array_equal(occ.is_occupied(all0), expected.ravel())


def test_min_points_filters_specks():
    pts = interior_points(GRID, 600, 1)
    occ = OccupancyOctree(GRID)
    occ.add_points(pts, min_points=2)
    assert np.array_equal(occ.dense(0), brute_voxelise(GRID, pts, 2))
    assert 0 < occ.count() < brute_voxelise(GRID, pts).sum()


def test_points_outside_the_grid_are_cropped():
    pts = interior_points(GRID, 500, 2, spread=1.8)
    inside = GRID.contains(pts)
    assert 0 < inside.sum() < len(pts)
    occ = OccupancyOctree(GRID)
    occ.add_points(pts)
    assert np.array_equal(occ.dense(0), brute_voxelise(GRID, pts[inside]))


def test_nan_and_inf_points_are_dropped():
    pts = interior_points(GRID, 50, 3)
    bad = pts.copy()
    bad[::3, 0] = np.nan
    bad[1::7, 2] = np.inf
    bad[2::11, 1] = -np.inf
    occ = OccupancyOctree(GRID)
    occ.add_points(bad)
    keep = np.all(np.isfinite(bad), axis=1)
    assert 0 < keep.sum() < len(bad)
    assert np.array_equal(load_points(bad), bad[keep])
    assert np.array_equal(occ.dense(0), brute_voxelise(GRID, bad[keep]))
    assert OccupancyOctree(GRID).add_points(np.full((10, 3), np.nan)) == 0


@pytest.mark.parametrize(
    "empty", [np.zeros((0, 3)), [], np.zeros((0,)), "open3d"], ids=["(0,3)", "list", "(0,)", "o3d"]
)
def test_empty_cloud_adds_nothing(empty):
    if isinstance(empty, str):
        import open3d as o3d

        empty = o3d.geometry.PointCloud()
    occ = OccupancyOctree(GRID)
    occ.add_voxels(np.array([[1, 2, 3]]))
    version = occ.version
    assert occ.add_points(empty) == 0
    assert occ.count() == 1 and occ.version == version


def test_bad_clouds_are_clear_errors(tmp_path):
    occ = OccupancyOctree(GRID)
    with pytest.raises(PointCloudError, match="shape"):
        occ.add_points(np.zeros((5, 2)))
    with pytest.raises(PointCloudError, match="does not exist"):
        occ.add_points(tmp_path / "missing.pcd")
    junk = tmp_path / "junk.pcd"
    junk.write_text("not a point cloud")
    with pytest.raises(PointCloudError, match="read no points"):
        occ.add_points(junk)
    assert occ.count() == 0 and occ.version == 0


def test_open3d_point_cloud_and_files_round_trip(tmp_path):
    import open3d as o3d

    pts = interior_points(GRID, 300, 4, spread=1.3)
    expected = brute_voxelise(GRID, pts)
    pcd = o3d.geometry.PointCloud()
    pcd.points = o3d.utility.Vector3dVector(pts)
    occ = OccupancyOctree(GRID)
    occ.add_points(pcd)
    assert np.array_equal(occ.dense(0), expected)
    for name in ("cloud.pcd", "cloud.ply", "cloud_ascii.pcd"):
        path = tmp_path / name
        assert o3d.io.write_point_cloud(str(path), pcd, write_ascii="ascii" in name)
        from_file = OccupancyOctree(GRID)
        from_file.add_points(path)  # a Path
        assert np.array_equal(from_file.dense(0), expected), name
        from_str = OccupancyOctree(GRID)
        from_str.add_points(str(path))  # and a str
        assert np.array_equal(from_str.dense(0), expected), name
    np.save(tmp_path / "cloud.npy", pts)
    from_npy = OccupancyOctree(GRID)
    from_npy.add_points(tmp_path / "cloud.npy")
    assert np.array_equal(from_npy.dense(0), expected)


def test_incremental_adds_equal_one_big_add():
    a, b = interior_points(GRID, 200, 5), interior_points(GRID, 200, 6)
    inc = OccupancyOctree(GRID)
    n_a = inc.add_points(a)
    v = inc.version
    dense_a = inc.dense(0).copy()
    n_b = inc.add_points(b)
    assert inc.version > v
    both = brute_voxelise(GRID, np.concatenate([a, b]))
    assert np.array_equal(inc.dense(0), both)  # the cached dense grids were refreshed
    assert n_a == dense_a.sum() and n_b == (both & ~dense_a).sum()
    assert np.array_equal(inc.dense(2), blocks_any(both, 2))
    v = inc.version
    assert inc.add_points(a) == 0 and inc.version == v  # nothing new: no change, no bump


def test_add_voxels_at_a_coarse_level_and_occupied_points():
    occ = OccupancyOctree(GRID)
    occ.add_voxels(np.array([[1, 0, 3]]), level=2)
    expected = np.zeros((16,) * 3, bool)
    expected[4:8, 0:4, 12:16] = True
    assert np.array_equal(occ.dense(0), expected)
    assert occ.tree.num_leaves < 64  # stored as one node, not 64 voxels
    pts = GRID.center(np.array([[5, 1, 13], [0, 0, 0]]))
    pts = np.vstack([pts, [[100.0, 0, 0]]])
    assert occ.occupied_points(pts).tolist() == [True, False, False]


def test_project_2d_of_a_height_band():
    occ = OccupancyOctree(GRID)
    rng = np.random.default_rng(7)
    occ.add_voxels(rng.integers(0, 16, size=(120, 3)))
    dense = occ.dense(0)
    for z_min, z_max, level in [(0.05, 0.32, 0), (0.42, 1.23, 0), (-1.0, 0.01, 0), (0.15, 0.55, 1)]:
        vs = GRID.voxel_size(level)
        fine = occ.dense(level)
        k = np.arange(fine.shape[2])
        # voxel k spans [k, k+1) * vs above the origin; it counts if it overlaps the band
        overlaps = ((k + 1) * vs > z_min - GRID.origin[2]) & (k * vs < z_max - GRID.origin[2])
        expected = fine[:, :, overlaps].any(axis=2)
        got = occ.project_2d(z_min, z_max, level)
        assert got.shape == fine.shape[:2]
        assert np.array_equal(got, expected), (z_min, z_max, level)
    assert not occ.project_2d(5.0, 6.0).any()  # a band above the grid
    assert np.array_equal(occ.project_2d(-10.0, 10.0), dense.any(axis=2))
    with pytest.raises(ValueError, match="z_min"):
        occ.project_2d(1.0, 0.5)


@pytest.mark.parametrize("bad", [0, -1, 1.5])
def test_bad_min_points_is_a_clear_error(bad):
    occ = OccupancyOctree(GRID)
    with pytest.raises(ValueError, match="min_points"):
        occ.add_points(interior_points(GRID, 10, 0), min_points=bad)
    assert occ.count() == 0


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    r=st.integers(0, 5),
    shape=st.tuples(st.integers(1, 12), st.integers(1, 12), st.integers(1, 12)),
)
def test_dilate_ball_matches_brute_force(seed, r, shape):
    rng = np.random.default_rng(seed)
    occ = rng.random(shape) < 0.03
    got = dilate_ball(occ, r)
    cells = np.argwhere(np.ones(shape, bool))
    occupied = np.argwhere(occ)
    if len(occupied):
        d = np.linalg.norm(cells[:, None, :] - occupied[None, :, :], axis=2).min(axis=1)
        want = (d <= r + 1e-9).reshape(shape)
    else:
        want = np.zeros(shape, bool)
    assert np.array_equal(got, want)


def test_inflated_is_cached_until_the_map_changes():
    occ = OccupancyOctree(GRID)
    occ.add_voxels(np.array([[8, 8, 8]]))
    first = occ.inflated(0.3)
    assert occ.inflated(0.3) is first  # same map: no recomputation
    assert int(first.sum()) == int(dilate_ball(occ.dense(0), 3).sum())
    occ.add_voxels(np.array([[1, 1, 1]]))
    second = occ.inflated(0.3)
    assert second is not first and second[1, 1, 1] and second[1, 1, 4]
    assert not second[1, 1, 5]
    with pytest.raises(ValueError, match="inflation radius"):
        occ.inflated(float("nan"))
