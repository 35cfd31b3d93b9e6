"""FrustumCamera.visible_volume on any box of voxels (local3d.grid.BoxGrid: origin,
resolution, shape), not only an octree's cube: exactly the frustum and the lines of sight on a
box at every level its sides halve to (brute force), an occupancy taller than the box occluding
from above, clear errors for a wrong occupancy or level; and the camera on a cube and the area
map's box give exactly the voxels of the computation each made before they shared it."""

from __future__ import annotations

import numpy as np
import pytest

from genmos.geometry import look_at, yaw_pitch_pose
from genmos.global2d.areamap import AreaMap, MapGrid, map_grid
from genmos.local3d.camera import FrustumCamera, VisibleVolume
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.visibility import frustum_boxes, frustum_mask, lines_clear
from genmos.scene import boxes_points

CAMERA = FrustumCamera(fov=70.0, aspect=1.3, near=0.1, far=2.5)
BOX = MapGrid((-0.35, 0.2, -0.1), 0.1, (24, 16, 8))  # 2.4 x 1.6 x 0.8 m, not a cube


def all_voxels(shape) -> np.ndarray:
    return np.argwhere(np.ones(shape, dtype=bool))


def random_pose(rng, grid) -> object:
    lo, hi = grid.lo, grid.hi
    return yaw_pitch_pose(
        rng.uniform(lo - 0.3, hi + [0.3, 0.3, 0.8]),
        rng.uniform(0, 2 * np.pi),
        rng.uniform(-0.3, 1.3),
    )


def as_set(coords) -> set:
    return set(map(tuple, np.asarray(coords).tolist()))


@pytest.mark.parametrize("seed", range(3))
def test_a_box_without_obstacles_sees_exactly_its_frustum_at_every_level(seed):
    rng = np.random.default_rng(seed)
    seen = 0
    for _ in range(6):
        pose = random_pose(rng, BOX)
        for level in range(4):  # 8 voxels high: levels 0..3
            shape = np.asarray(BOX.shape) >> level
            coords = all_voxels(shape)
            truth = coords[CAMERA.in_frustum(pose, BOX.center(coords, level))]
            got = CAMERA.visible_volume(pose, BOX, None, level=level)
            assert got.level == level and got.grid is BOX
            assert as_set(got.coords) == as_set(truth) and len(got) == len(truth)
            seen += len(truth) > 0
    assert seen >= 6


def obstacles(rng, shape, n: int = 40) -> np.ndarray:
    occ = np.zeros(shape, dtype=bool)
    for _ in range(n):
        a = rng.integers(0, shape)
        b = np.minimum(a + rng.integers(1, 4, size=3), shape)
        occ[a[0] : b[0], a[1] : b[1], a[2] : b[2]] = True
    return occ


@pytest.mark.parametrize("seed", range(3))
def test_a_box_with_obstacles_sees_the_frustum_voxels_with_a_clear_line(seed):
    rng = np.random.default_rng(10 + seed)
    occ = obstacles(rng, BOX.shape)
    coords = all_voxels(BOX.shape)
    centres = BOX.center(coords)
    hidden = 0
    for _ in range(6):
        pose = random_pose(rng, BOX)
        for surface in (False, True):
            inside = coords[CAMERA.in_frustum(pose, centres)]
            clear = lines_clear(occ, BOX.lo, BOX.resolution, pose.position, inside, surface)
            got = CAMERA.visible_volume(pose, BOX, occ, surface=surface)
            assert as_set(got.coords) == as_set(inside[clear])
            hidden += int((~clear).sum())
    assert hidden > 0  # the obstacles hid something


def test_an_occupancy_taller_than_the_box_occludes_from_above():
    # a slab over the box (z 0.8-0.9 m above its floor) hides the box from a camera over it
    tall = np.zeros((24, 16, 16), dtype=bool)
    tall[:, :, 10] = True
    pose = look_at([0.85, 1.0, 1.6], [0.85, 1.0, 0.0])
    under = CAMERA.visible_volume(pose, BOX, tall)
    cut = CAMERA.visible_volume(pose, BOX, tall[:, :, :8])  # the slab left out
    assert len(under) == 0 and len(cut) > 100
    assert np.all(cut.coords[:, 2] < BOX.shape[2])  # the voxels tested are the box's only


def test_a_wrong_occupancy_or_level_is_a_clear_error():
    pose = look_at([0.85, 1.0, 1.6], [0.85, 1.0, 0.0])
    for shape in [(24, 16, 7), (16, 24, 8), (24, 16)]:
        with pytest.raises(ValueError, match=r"occupancy: expected a 24 x 16 x 8 grid at level 0"):
            CAMERA.visible_volume(pose, BOX, np.zeros(shape, dtype=bool))
    with pytest.raises(ValueError, match=r"occupancy: expected a 12 x 8 x 4 grid at level 1"):
        CAMERA.visible_volume(pose, BOX, np.zeros((24, 16, 8), dtype=bool), level=1)
    with pytest.raises(
        ValueError, match=r"level: expected 0\.\.3 for a grid of 24 x 16 x 8, got 4"
    ):
        CAMERA.visible_volume(pose, BOX, None, level=4)
    cube = VoxelGrid((0.0, 0.0, 0.0), 0.1, 16)
    assert cube.shape == (16, 16, 16)
    with pytest.raises(ValueError, match=r"level: expected 0\.\.4 for a grid of 16, got 5"):
        CAMERA.visible_volume(pose, cube, None, level=5)
    with pytest.raises(ValueError, match=r"occupancy: expected a 16\^3 grid at level 0"):
        CAMERA.visible_volume(pose, cube, np.zeros((8, 8, 8), dtype=bool))


# -- the same voxels as before the camera took boxes ----------------------------------------


def before(camera, pose, occ, lo, vs, shape, surface, grid, level=0) -> VisibleVolume:
    """The frustum_boxes + frustum_mask call the camera made for a cube and AreaMap made for
    its box, each on its own, before they shared one (the reference of the refactor)."""
    (blo,), (bhi,) = frustum_boxes(camera.corners(pose)[None], lo, vs, shape)
    if np.any(bhi <= blo):
        return VisibleVolume(level, np.zeros((0, 3), dtype=np.int64), grid)
    c, rot = camera, np.ascontiguousarray(pose.rotation.T)
    frustum = (pose.position, rot, c.tan_h, c.tan_v, c.near, c.far)
    occ = np.ascontiguousarray(occ, dtype=np.bool_)
    mask = frustum_mask(occ, lo, vs, *frustum, blo, bhi, True, bool(surface))
    coords = np.argwhere(mask)
    grazing = mask[tuple(coords.T)] == 2 if surface else None
    return VisibleVolume(level, coords + blo, grid, grazing)


def same(got: VisibleVolume, want: VisibleVolume) -> None:
    assert got.level == want.level and got.grid is want.grid
    np.testing.assert_array_equal(got.coords, want.coords)  # the same voxels, the same order
    if want.grazing is None:
        assert got.grazing is None
    else:
        np.testing.assert_array_equal(got.grazing, want.grazing)


@pytest.mark.parametrize("seed", range(2))
def test_the_camera_on_a_cube_and_the_area_map_give_the_voxels_of_before(seed):
    rng = np.random.default_rng(20 + seed)
    lo, hi = np.array([-1.0, -0.5, -0.1]), np.array([2.0, 2.5, 1.4])
    walls = [((0.2, 1.0, -0.1), (1.5, 1.15, 2.4)), ((-0.8, -0.4, 0.0), (-0.2, 0.3, 0.7))]
    pts = boxes_points(walls, 0.04)
    pts = np.concatenate([pts, rng.uniform(lo, hi + [0, 0, 1.0], size=(300, 3))])
    grid = map_grid(lo, hi, 0.1, 0.1)
    area = AreaMap(grid)
    area.add_points(pts[np.all((pts >= grid.lo) & (pts < grid.hi + [0, 0, 1.6]), axis=1)])
    assert area.occlusion().shape[2] > grid.shape[2]  # the chunks over the box, kept
    cube = OccupancyOctree(VoxelGrid(tuple(lo), 0.1, 32))
    cube.add_points(pts)
    checked = 0
    for _ in range(10):
        pose = random_pose(rng, grid)
        for surface in (False, True):
            want = before(
                CAMERA, pose, area.occlusion(), grid.lo, grid.resolution,
                np.asarray(grid.shape), surface, grid,
            )  # fmt: skip
            same(area.visible_volume(CAMERA, pose, surface=surface), want)
            for level in (0, 1):
                g = cube.grid
                want = before(
                    CAMERA, pose, cube.dense(level), g.lo, g.voxel_size(level),
                    g.side(level), surface, g, level,
                )  # fmt: skip
                same(CAMERA.visible_volume(pose, g, cube, level=level, surface=surface), want)
                checked += len(want) > 0
    assert checked >= 10
