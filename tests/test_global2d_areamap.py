"""The hierarchy's map of a whole area (global2d/areamap.py): a box of voxels at the local
resolution whatever the area, which sees, holds and places voxels exactly as a cube on the same
corner does; in a 400 m^2 floor the belief of record keeps 0.1 m voxels, its 2D belief is its
column marginal after a frame, and a local octree far from the anchor holds the map's voxels."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_global2d_chunkmap import scene_points

from genmos.agent import Observation
from genmos.bench.globalplan import tiled_lobby
from genmos.bench.hier import CAMERA, config
from genmos.geometry import Box3D, yaw_pitch_pose
from genmos.global2d.areamap import AreaMap, MapGrid, map_grid
from genmos.global2d.hierarchy import HierarchicalSearch
from genmos.local3d.config import TargetSpec
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.observation import Detection
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.prior import support_mask
from genmos.scene import boxes_points

LO, HI = np.array([-2.0, -1.0, -0.1]), np.array([4.0, 5.0, 1.4])


def box_and_cube(seed: int):
    """The area map of a scene and a 64^3 OccupancyOctree on the same corner, from the points
    the box holds."""
    grid = map_grid(LO, HI, 0.1, 0.1)
    wall = boxes_points([((0.5, 2.0, -0.1), (2.5, 2.2, 2.6))], 0.04)  # above the box too
    pts = np.concatenate([scene_points(seed), wall])
    pts = pts[np.all((pts >= grid.lo) & (pts < grid.hi + [0, 0, 1.6]), axis=1)]
    assert pts[:, 2].max() > grid.hi[2] + 0.5
    area = AreaMap(grid)
    area.add_points(pts)
    cube = OccupancyOctree(VoxelGrid(tuple(LO), 0.1, 64))
    cube.add_points(pts)
    return area, cube


def test_the_map_box_is_whole_chunks_covering_the_area():
    grid = map_grid(LO, HI, 0.1, 0.1)
    assert grid.shape == (64, 64, 16) and grid.resolution == 0.1
    assert np.all(grid.hi >= HI)
    # 1.6 m high: 16 voxels, and the upper face needs a 17th, so a second chunk
    assert map_grid(LO, [4.0, 5.0, 1.5], 0.1, 0.1).shape == (64, 64, 32)
    coords, inside = grid.to_voxel(np.array([HI, LO, HI + 0.1 * 16]))
    assert inside.tolist() == [True, True, False]  # the upper faces are inside
    with pytest.raises(ValueError, match="area"):
        map_grid(HI, LO, 0.1, 0.1)
    with pytest.raises(ValueError, match="map_resolution"):  # 500 x 500 m at 0.1 m: too many
        map_grid([0, 0, 0], [500.0, 500.0, 1.5], 0.1, 0.1)
    assert map_grid([0, 0, 0], [500.0, 500.0, 1.5], 0.4, 0.1).resolution == 0.4
    with pytest.raises(ValueError, match="shape"):
        MapGrid((0.0, 0.0, 0.0), 0.1, (4, 0, 4))


@pytest.mark.parametrize("seed", range(2))
def test_the_box_holds_the_occupancy_of_a_cube_on_its_corner(seed):
    area, cube = box_and_cube(seed)
    assert area.count() > 1000
    for level in (0, 1, 2, 4):
        n = np.asarray(area.grid.shape) >> level
        want = cube.dense(level)[: n[0], : n[1], : n[2]]
        assert np.array_equal(area.dense(level), want)
    # the chunk over the box is kept for the lines of sight
    assert (
        np.array_equal(area.occlusion(), cube.dense(0)[:, :, :32])
        and area.occlusion()[:, :, 16:].any()
    )
    with pytest.raises(ValueError, match="level"):
        area.dense(5)


@pytest.mark.parametrize("seed", range(2))
def test_a_camera_sees_the_same_voxels_in_the_box_as_in_the_cube(seed):
    area, cube = box_and_cube(seed)
    rng = np.random.default_rng(seed)
    nonempty = 0
    for _ in range(12):
        pose = yaw_pitch_pose(
            rng.uniform(LO + [0.3, 0.3, 0.3], HI + [-0.3, -0.3, 0.6]),  # some above the box
            rng.uniform(0, 2 * np.pi),
            rng.uniform(-0.2, 1.2),
        )
        for surface in (False, True):
            got = area.visible_volume(CAMERA, pose, surface=surface)
            want = CAMERA.visible_volume(pose, cube.grid, cube, surface=surface)
            keep = want.coords[:, 2] < area.grid.shape[2]
            order = np.lexsort(want.coords[keep].T[::-1])
            assert np.array_equal(
                got.coords[np.lexsort(got.coords.T[::-1])], want.coords[keep][order]
            )
            if surface:
                g = got.grazing[np.lexsort(got.coords.T[::-1])]
                assert np.array_equal(g, want.grazing[keep][order])
            nonempty += len(got) > 0
    assert nonempty >= 12


def test_a_point_falls_in_the_same_voxel_of_the_map_and_of_a_local_grid_on_it():
    grid = map_grid(LO, HI, 0.1, 0.1)
    local = VoxelGrid.on(grid, (2.5 - 1.6, 0.9, -0.1), 32)
    assert local.offset == (29, 19, 0)
    faces = np.arange(9, 41) * 0.1
    pts = np.stack(np.meshgrid(faces, faces, faces[:15] - 1.0, indexing="ij"), -1).reshape(-1, 3)
    mv, min_ = grid.to_voxel(pts)
    lv, lin = local.to_voxel(pts)
    both = min_ & lin
    assert both.sum() > 0.5 * len(pts)
    assert np.array_equal(mv[both], lv[both] + np.asarray(local.offset))
    c = np.array([[0, 0, 0], [5, 7, 3]])
    assert np.array_equal(local.center(c), grid.center(c + np.asarray(local.offset)))


def test_the_map_grows_with_the_area_not_faster():
    sizes = [map_grid([0, 0, 0], [5.0 * n, 5.0 * n, 1.5], 0.1, 0.1) for n in (1, 2, 4, 8)]
    assert all(g.resolution == 0.1 for g in sizes)
    per_m2 = [g.n_voxels / (5.0 * n) ** 2 for g, n in zip(sizes, (1, 2, 4, 8), strict=True)]
    assert per_m2[-1] <= per_m2[0]  # the chunk padding only shrinks in share


@pytest.fixture(scope="module")
def floor400():
    points, area = tiled_lobby(4, 0.05)
    target = TargetSpec("cat", (0.1,) * 3, "support")
    cfg = replace(config(1), area_box=area, targets=(target,))
    start = yaw_pitch_pose([12.8, 10.45, 1.0], np.radians(90), np.radians(20))
    return HierarchicalSearch(cfg, points, start), points


def test_a_400_m2_floor_keeps_the_local_voxels_in_its_belief_of_record(floor400):
    hs, _ = floor400
    assert hs.map_grid.resolution == hs.config.local.resolution == 0.1
    assert hs.area_belief.log3d["cat"].shape == hs.map_grid.shape == (208, 208, 16)
    p = hs.area_belief.normalised("cat")
    assert p.sum() == pytest.approx(1.0) and np.all(p[~hs.columns.mask] == 0)
    # the support prior weighs the surfaces 100 x the air, on the floor and on the furniture
    # tops in their own 0.1 m layers (0.4 m voxels merged a table top with the air above)
    support = support_mask(hs.map_occ.dense(0)) & hs.columns.mask
    values = p[hs.columns.mask & (p > 0)]
    assert values.max() / values.min() == pytest.approx(100.0)
    assert np.allclose(p[support & (p > 0)], values.max())
    assert len(np.unique(np.argwhere(support)[:, 2])) >= 6


def test_a_frame_in_a_400_m2_floor_lowers_the_2d_belief_by_its_seen_voxels(floor400):
    hs, _ = floor400
    pose = yaw_pitch_pose([12.5, 12.5, 0.6], np.radians(30), np.radians(25))
    log3d = hs.area_belief.log3d["cat"].copy()
    box = Box3D([13.05, 12.85, 0.3], [0.3] * 3)
    volume = hs.map_occ.visible_volume(CAMERA, pose, surface=True)
    seen = np.zeros(hs.map_grid.shape, bool)
    seen[tuple(volume.coords.T)] = True
    inside = np.zeros(hs.map_grid.shape, bool)
    inside[tuple(hs.map_grid.box_voxels(box.min, box.max).T)] = True
    assert (seen & inside).any() and seen.sum() > 200
    hs.update(Observation(pose, [Detection("cat", box)]))
    det = hs.detector
    factor = np.where(seen & inside, det.alpha, np.where(seen, det.beta, 1.0))
    finite = np.isfinite(log3d)
    mass = np.where(finite, np.exp(log3d - log3d[finite].max()), 0.0) * factor
    # brute force, voxel by voxel: each voxel's cell from its centre
    vox = np.argwhere(hs.columns.mask & finite)
    cells, ok = hs.region.cell_of(hs.map_grid.center(vox)[:, :2])
    flat = np.ravel_multi_index(tuple(cells[ok].T), hs.region.shape)
    want = np.bincount(flat, weights=mass[tuple(vox[ok].T)], minlength=hs.columns.n_cells)
    want = (want / want.sum()).reshape(hs.region.shape)
    assert np.allclose(hs.beliefs2d["cat"].prob, want, rtol=1e-9, atol=1e-15)
    # only the seen voxels changed
    after = hs.area_belief.log3d["cat"]
    assert np.array_equal(after[~seen], log3d[~seen])


def test_a_local_octree_far_from_the_anchor_holds_the_maps_voxels(floor400):
    hs, points = floor400
    box = Box3D([17.5, 17.5, 0.75], [3.2, 3.2, 1.5])
    inside = np.all((points >= box.min) & (points <= box.max), axis=1)
    agent = hs._create_local(box, points[inside])
    off = np.asarray(agent.grid.offset)
    assert np.all(off[:2] > 150)
    m, n = agent.grid.size, hs.map_grid.shape
    mapped = hs.map_occ.dense(0)[tuple(slice(off[i], min(off[i] + m, n[i])) for i in range(3))]
    local = agent.occupancy.dense(0)[tuple(slice(0, s) for s in mapped.shape)]
    k = agent.grid.to_voxel(points[inside])[0]
    cloud = np.zeros_like(local)
    cloud[tuple(k[np.all(k < np.array(local.shape), axis=1)].T)] = True
    assert local.sum() > 100 and np.array_equal(local, mapped & cloud)
    # its belief is the record's slice: the same mass per map voxel
    want = hs.area_belief.slice("cat", agent.grid, agent.region).dense(0)
    assert np.allclose(agent.octree_beliefs["cat"].dense(0), want, rtol=1e-9, atol=1e-15)
