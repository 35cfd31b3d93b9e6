"""FrustumCamera.visible_volume: hand-made scenes with known answers, completeness against the
frustum test on every voxel centre, and occlusion against a brute-force line-of-sight reference.
"""

from __future__ import annotations

import numpy as np
import pytest

from genmos.geometry import look_at
from genmos.local3d import morton
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree

GRID = VoxelGrid((0.0, 0.0, 0.0), 0.1, 16)  # a 1.6 m cube of 0.1 m voxels
WIDE = FrustumCamera(fov=70, aspect=1.3, near=0.05, far=3.0)


def all_voxels(side: int) -> np.ndarray:
    return np.argwhere(np.ones((side,) * 3, dtype=bool))


def as_mask(coords: np.ndarray, side: int) -> np.ndarray:
    mask = np.zeros((side,) * 3, dtype=bool)
    mask[tuple(np.asarray(coords).T)] = True
    assert mask.sum() == len(coords), "visible voxels must be unique"
    return mask


def frustum_truth(camera: FrustumCamera, pose, grid: VoxelGrid, level: int = 0) -> np.ndarray:
    """Brute force: FrustumCamera.in_frustum on the centre of every voxel of the level."""
    side = grid.side(level)
    coords = all_voxels(side)
    return camera.in_frustum(pose, grid.center(coords, level)).reshape((side,) * 3)


def visible_mask(camera, pose, grid, occupancy=None, level=0, **kw) -> np.ndarray:
    volume = camera.visible_volume(pose, grid, occupancy, level=level, **kw)
    assert volume.level == level and volume.coords.shape[1:] == (3,)
    return as_mask(volume.coords, grid.side(level))


def occupancy_of(voxels: np.ndarray, grid: VoxelGrid = GRID) -> OccupancyOctree:
    occ = OccupancyOctree(grid)
    occ.add_voxels(np.asarray(voxels).reshape(-1, 3))
    return occ


def box_voxels(lo, hi) -> np.ndarray:
    """Integer voxel box [lo, hi) (voxel indices)."""
    return np.stack(
        np.meshgrid(*[np.arange(a, b) for a, b in zip(lo, hi)], indexing="ij"), -1
    ).reshape(-1, 3)


# --------------------------------------------------------------------------- completeness
POSES = [
    look_at([0.05, 0.11, 0.93], [1.2, 1.0, 0.4]),  # inside the grid, looking across it
    look_at([-0.7, 0.83, 1.9], [0.9, 0.7, 0.3]),  # outside, above a corner
    look_at([0.81, 0.77, 0.79], [0.1, 1.5, 0.2]),  # in the middle of the grid
    look_at([2.3, -0.4, 0.6], [0.5, 0.9, 0.75]),  # outside, the near part of the frustum empty
    look_at([0.8, 0.8, 1.45], [0.83, 0.79, 0.0]),  # straight down (look_at's fallback axes)
]


@pytest.mark.parametrize("level", [0, 1])
@pytest.mark.parametrize("pose_index", range(len(POSES)))
def test_without_obstacles_the_visible_set_is_exactly_the_frustum(pose_index, level):
    pose = POSES[pose_index]
    truth = frustum_truth(WIDE, pose, GRID, level)
    assert truth.any() and (level > 0 or not truth.all())
    empty = OccupancyOctree(GRID)
    for occupancy in (None, empty):  # nothing to occlude, with and without an occupancy map
        got = visible_mask(WIDE, pose, GRID, occupancy, level)
        assert np.array_equal(got, truth), f"{(got ^ truth).sum()} voxels differ (holes or extras)"


@pytest.mark.parametrize("seed", range(4))
def test_completeness_on_random_poses_and_cameras(seed):
    rng = np.random.default_rng(seed)
    camera = FrustumCamera(
        fov=float(rng.uniform(20, 120)),
        aspect=float(rng.uniform(0.5, 2)),
        near=float(rng.uniform(0, 0.3)),
        far=float(rng.uniform(0.5, 2.5)),
    )
    pose = look_at(rng.uniform(-0.5, 2.1, 3), rng.uniform(0.2, 1.4, 3))
    for level in (0, 1, 2):
        assert np.array_equal(
            visible_mask(camera, pose, GRID, level=level), frustum_truth(camera, pose, GRID, level)
        )


def test_nothing_outside_the_frustum_is_visible_even_with_obstacles():
    rng = np.random.default_rng(3)
    occ = occupancy_of(rng.integers(0, 16, size=(300, 3)))
    for pose in POSES:
        got = visible_mask(WIDE, pose, GRID, occ)
        assert not (got & ~frustum_truth(WIDE, pose, GRID)).any()
        # and ignoring occlusion gives the whole frustum back
        assert np.array_equal(
            visible_mask(WIDE, pose, GRID, occ, occlusion=False), frustum_truth(WIDE, pose, GRID)
        )


def test_near_and_far_planes_are_respected():
    camera = FrustumCamera(fov=90, aspect=1.0, near=0.45, far=0.95)
    eye = np.array([0.03, 0.81, 0.77])
    pose = look_at(eye, [1.6, 0.8, 0.8])
    coords = all_voxels(16)
    centres = GRID.center(coords)
    forward = pose.rotation[:, 2]
    depth = (centres - eye) @ forward
    got = visible_mask(camera, pose, GRID)[tuple(coords.T)]
    assert got.any()
    assert np.all(depth[got] >= 0.45) and np.all(depth[got] <= 0.95)
    in_cone = camera.in_frustum(pose, centres) | (depth < 0.45) | (depth > 0.95)
    # every voxel nearer than near / farther than far but inside the cone is left out
    local = pose.inverse_transform(centres)
    cone = (
        (np.abs(local[:, 0]) <= local[:, 2])
        & (np.abs(local[:, 1]) <= local[:, 2])
        & (local[:, 2] > 0)
    )
    assert (cone & (depth < 0.45)).sum() > 5 and (cone & (depth > 0.95)).sum() > 5
    assert not got[cone & ((depth < 0.45) | (depth > 0.95))].any()
    assert np.array_equal(got, cone & (depth >= 0.45) & (depth <= 0.95))
    assert in_cone.any()


def test_frustum_entirely_outside_the_grid_sees_nothing():
    pose = look_at([5.0, 5.0, 5.0], [9.0, 9.0, 9.0])
    assert len(WIDE.visible_volume(pose, GRID)) == 0


# --------------------------------------------------------------------------- known scenes
def test_a_wall_hides_what_is_behind_it():
    wall = box_voxels((8, 0, 0), (9, 16, 16))  # the plane x in [0.8, 0.9) m, the full grid
    occ = occupancy_of(wall)
    pose = look_at([0.15, 0.83, 0.77], [1.5, 0.8, 0.8])
    got = visible_mask(WIDE, pose, GRID, occ)
    truth = frustum_truth(WIDE, pose, GRID)
    assert truth[9:].any(), "the frustum reaches behind the wall"
    assert not got[9:].any(), "a voxel behind the wall is visible"
    assert np.array_equal(got[:8], truth[:8]), "the free space in front of the wall is all visible"
    assert got[8].any(), "the wall's own surface is visible"
    # the wall voxel straight ahead is the first hit on its line: visible
    assert got[8, 8, 7]


def test_a_table_top_hides_what_is_under_it_from_above_but_not_from_the_side():
    top = box_voxels((4, 4, 8), (12, 12, 9))  # an 0.8 x 0.8 m top at z in [0.8, 0.9) m
    occ = occupancy_of(top)
    under = np.zeros((16,) * 3, dtype=bool)
    under[4:12, 4:12, :8] = True

    above = look_at([0.79, 0.81, 1.55], [0.8, 0.8, 0.0])
    got = visible_mask(WIDE, above, GRID, occ)
    assert frustum_truth(WIDE, above, GRID)[under].sum() > 100, "the space under the top is in view"
    assert not got[under].any(), "seen through the table top"
    assert got[7, 7, 8] and got[8, 8, 8], "the top itself is seen"
    assert got[:, :, 9:].sum() == frustum_truth(WIDE, above, GRID)[:, :, 9:].sum()

    side = look_at([0.03, 0.79, 0.33], [1.5, 0.8, 0.33])  # under the top's height, beside it
    got = visible_mask(WIDE, side, GRID, occ)
    truth = frustum_truth(WIDE, side, GRID)
    assert truth[under].sum() > 100
    # both ends of every line to an under-table voxel are below the top: none is hidden
    assert np.array_equal(got[under], truth[under])


def test_a_box_on_the_floor_casts_a_shadow_and_its_surface_is_visible():
    block = box_voxels((7, 7, 0), (9, 9, 3))
    occ = occupancy_of(block)
    eye = np.array([0.05, 0.81, 0.25])
    pose = look_at(eye, [1.6, 0.8, 0.15])
    got = visible_mask(WIDE, pose, GRID, occ)
    assert got[7, 7:9, 0:3].any()  # the face towards the camera
    assert not got[9:, 7:9, 0:3].any()  # straight behind it, low: hidden
    assert not got[8, 7:9, 0:3].all()  # the back half of the block is not all seen


def test_the_cameras_own_voxel_never_occludes():
    occ = occupancy_of(np.array([[1, 8, 7]]))
    pose = look_at([0.15, 0.85, 0.75], [1.5, 0.85, 0.75])  # inside the occupied voxel
    assert np.array_equal(visible_mask(WIDE, pose, GRID, occ), frustum_truth(WIDE, pose, GRID))


def test_dense_array_occupancy_equals_the_octree_and_results_are_deterministic():
    rng = np.random.default_rng(4)
    occ = occupancy_of(rng.integers(0, 16, size=(200, 3)))
    pose = POSES[0]
    for level in (0, 1):
        a = WIDE.visible_volume(pose, GRID, occ, level=level)
        b = WIDE.visible_volume(pose, GRID, occ, level=level)
        c = WIDE.visible_volume(pose, GRID, np.array(occ.dense(level)), level=level)
        assert np.array_equal(a.coords, b.coords) and np.array_equal(a.coords, c.coords)
        assert len(a) > 0


# --------------------------------------------------------------------------- brute-force line of sight
STEP = 0.01  # voxels between samples along a line of sight
GRAZE = 2 * STEP  # a line inside a voxel for less than this may slip between two samples


def brute_line_of_sight(occ: np.ndarray, cam: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """For each target voxel: False if a point sampled every STEP voxels along the segment from
    the camera to its centre lies in an occupied voxel other than the target and the camera's
    own voxel. ``cam`` is in voxel units."""
    side = occ.shape[0]
    own = np.floor(cam).astype(int)
    clear = np.ones(len(targets), dtype=bool)
    for chunk in np.array_split(np.arange(len(targets)), max(1, len(targets) // 64)):
        ends = targets[chunk] + 0.5
        n = int(np.ceil(np.linalg.norm(ends - cam, axis=1).max() / STEP)) + 1
        t = np.linspace(0.0, 1.0, n)
        pts = cam + (ends - cam)[:, None, :] * t[None, :, None]  # (chunk, n, 3)
        idx = np.floor(pts).astype(int)
        inside = np.all((idx >= 0) & (idx < side), axis=2)
        not_target = np.any(idx != targets[chunk][:, None, :], axis=2)
        not_own = np.any(idx != own, axis=2)
        ci = np.clip(idx, 0, side - 1)
        hit = inside & not_target & not_own & occ[ci[..., 0], ci[..., 1], ci[..., 2]]
        clear[chunk] = ~hit.any(axis=1)
    return clear


def deepest_crossing(occ: np.ndarray, cam: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """For each target: the longest stretch (voxels) of its line of sight inside one occupied
    voxel (not the target, not the camera's), by exact slab clipping. Negative: the line misses
    every obstacle by that much (in line parameter times length); 0: it only touches one."""
    own = np.floor(cam).astype(int)
    boxes = np.argwhere(occ).astype(float)  # (B, 3) min corners
    out = np.full(len(targets), -np.inf)
    for i, target in enumerate(targets):
        keep = np.any(boxes != target, axis=1) & np.any(boxes != own, axis=1)
        b = boxes[keep]
        d = target + 0.5 - cam
        with np.errstate(divide="ignore", invalid="ignore"):
            ta, tb = (b - cam) / d, (b + 1 - cam) / d
        on = (cam >= b) & (cam <= b + 1)  # for axes the line does not move along
        lo = np.where(d == 0, np.where(on, -np.inf, np.inf), np.minimum(ta, tb)).max(axis=1)
        hi = np.where(d == 0, np.where(on, np.inf, -np.inf), np.maximum(ta, tb)).min(axis=1)
        overlap = (np.minimum(hi, 1.0) - np.maximum(lo, 0.0)) * np.linalg.norm(d)
        out[i] = overlap.max() if overlap.size else -np.inf
    return out


def _scene(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    occ = rng.random((16, 16, 16)) < 0.012  # scattered clutter
    occ[10, 2:14, 0:9] = True  # a wall
    occ[3:9, 9:14, 6] = True  # a table top
    return occ


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("level", [0, 1])
def test_occlusion_equals_brute_force_line_of_sight(seed, level):
    rng = np.random.default_rng(100 + seed)
    occupancy = occupancy_of(np.argwhere(_scene(seed)))
    occ = np.asarray(occupancy.dense(level))
    vs = GRID.voxel_size(level)
    totals = np.zeros(3, dtype=int)  # visible, hidden, disagreements with the sampler
    for _ in range(3):
        eye = rng.uniform([0.05, 0.05, 0.1], [0.9, 1.55, 1.5])
        pose = look_at(eye, rng.uniform([0.9, 0.2, 0.1], [1.5, 1.4, 1.0]))
        got = visible_mask(WIDE, pose, GRID, occupancy, level)
        frustum = frustum_truth(WIDE, pose, GRID, level)
        assert not (got & ~frustum).any()
        in_view = np.argwhere(frustum)
        cam = (eye - GRID.lo) / vs
        sampled = brute_line_of_sight(occ, cam, in_view)
        depth = deepest_crossing(occ, cam, in_view)
        dda = got[tuple(in_view.T)]
        # Exact: a visible voxel's line never passes through an obstacle's interior, and a
        # hidden voxel's line at least touches one (1e-9: float rounding of the slab test).
        assert np.all(depth[dda] <= 1e-9), "a line of sight through an obstacle was called clear"
        assert np.all(depth[~dda] >= -1e-9), "a line of sight missing every obstacle was blocked"
        # Against the sampler: where they disagree the line only grazes an occupied voxel. The DDA
        # visits every voxel the line enters (at an exact edge or corner it steps one axis first,
        # so it also visits a voxel the line only touches); the sampler can miss a voxel crossed
        # for less than about one STEP.
        differ = dda != sampled
        assert np.all(depth[differ] < GRAZE), f"disagreement beyond grazing: {depth[differ].max()}"
        totals += [dda.sum(), (~dda).sum(), differ.sum()]
    least = 50 if level == 0 else 15  # level 1 has only 8**3 voxels
    assert totals[0] > least and totals[1] > least, "the scene should both show and hide"
    assert totals[2] <= max(3, (totals[0] + totals[1]) // 200)


def test_line_of_sight_through_an_exact_corner_is_blocked_conservatively():
    # The line from voxel (0, 0, 0)'s centre to voxel (2, 2, 2)'s centre passes exactly through
    # the corner point (1, 1, 1): there the DDA steps x, then y, then z, so it visits (1, 0, 0)
    # and (1, 1, 0), which the line only touches at that point. The kernel's deterministic answer
    # is "blocked" (a diagonal wall of voxels never leaks through its corners); a sampled
    # reference says "clear" for those: this is the grazing case the tolerance above allows.
    camera = FrustumCamera(fov=10, near=0.0, far=1.0)
    pose = look_at(GRID.center(np.array([[0, 0, 0]]))[0], GRID.center(np.array([[2, 2, 2]]))[0])
    target = np.array([[2, 2, 2]])
    assert camera.visible_volume(pose, GRID, np.zeros((16,) * 3, bool)).contains(target)[0]
    for blocker in ([1, 0, 0], [1, 1, 0], [1, 1, 1]):
        occ = np.zeros((16,) * 3, dtype=bool)
        occ[tuple(blocker)] = True
        assert not camera.visible_volume(pose, GRID, occ).contains(target)[0], blocker
        cam = np.full(3, 0.5)
        sampled = brute_line_of_sight(occ, cam, target)[0]
        assert sampled == (blocker != [1, 1, 1])  # the sampler only sees the diagonal voxel


# --------------------------------------------------------------------------- VisibleVolume
def test_visible_volume_contains_and_codes():
    pose = POSES[0]
    fine = WIDE.visible_volume(pose, GRID, level=0)
    coarse = WIDE.visible_volume(pose, GRID, level=1)
    assert np.all(np.diff(fine.codes) > 0)
    assert fine.contains(fine.coords).all()
    outside = np.argwhere(~as_mask(fine.coords, 16))
    assert not fine.contains(outside).any()
    # ground voxels count as seen in the coarse volume when their level-1 parent was seen
    all0 = all_voxels(16)
    expected = as_mask(coarse.coords, 8)[tuple((all0 >> 1).T)]
    assert np.array_equal(coarse.contains(all0, level=0), expected)
    with pytest.raises(ValueError, match="finer"):
        fine.contains(coarse.coords, level=1)
    np.testing.assert_allclose(fine.centers(), GRID.center(fine.coords))
    empty = WIDE.visible_volume(look_at([5.0, 5.0, 5.0], [9.0, 9.0, 9.0]), GRID)
    assert not empty.contains(all0[:5]).any()


def test_camera_parameters_are_validated():
    for kwargs in (
        {"fov": 0},
        {"fov": 180},
        {"aspect": 0},
        {"near": -0.1},
        {"near": 2.0, "far": 1.0},
    ):
        with pytest.raises(ValueError):
            FrustumCamera(**kwargs)


def test_bad_level_or_mismatched_occupancy_is_a_clear_error():
    pose = POSES[0]
    with pytest.raises(ValueError, match="level"):
        WIDE.visible_volume(pose, GRID, level=5)
    with pytest.raises(ValueError, match="occupancy"):
        WIDE.visible_volume(pose, GRID, np.zeros((8, 8, 8), bool))  # a level-1 map at level 0
    with pytest.raises(ValueError, match="occupancy"):
        WIDE.visible_volume(pose, GRID, OccupancyOctree(VoxelGrid((0, 0, 0), 0.1, 32)))


# --------------------------------------------------------------------------- grazing floors
def floor_scene(extra: np.ndarray | None = None) -> OccupancyOctree:
    """A floor layer (z = 0 occupied everywhere) and a couch seat at z = 2 over x 8..11."""
    floor = box_voxels((0, 0, 0), (16, 16, 1))
    seat = box_voxels((8, 4, 2), (12, 12, 3))
    parts = [floor, seat] + ([extra] if extra is not None else [])
    return occupancy_of(np.concatenate(parts))


def test_a_target_on_the_floor_under_a_couch_is_seen_at_a_grazing_angle():
    occ = floor_scene()
    target = (10, 8, 0)  # on the floor, under the seat
    pose = look_at([0.25, 0.85, 0.28], GRID.center(np.array([target]))[0])
    strict = visible_mask(WIDE, pose, GRID, occ, surface=False)
    grazing = visible_mask(WIDE, pose, GRID, occ, surface=True)
    assert not strict[target], "strictly, the floor voxels on the way hide it"
    assert grazing[target], "the floor layer's top-surface voxels must not hide what rests on it"
    # the rule only adds occupied voxels: the free ones are exactly the strict answer
    free = ~occ.dense(0)
    assert np.array_equal(grazing & free, strict & free)


def test_a_low_obstacle_on_the_floor_still_hides_what_is_behind_it():
    step = box_voxels((5, 0, 0), (6, 16, 2))  # a 0.2 m high kerb across the floor, before the seat
    occ = floor_scene(step)
    target = (10, 8, 0)
    pose = look_at([0.25, 0.85, 0.28], GRID.center(np.array([target]))[0])
    assert not visible_mask(WIDE, pose, GRID, occ, surface=True)[target]


def test_a_board_still_hides_what_rests_on_it_from_below():
    board = box_voxels((4, 4, 10), (12, 12, 11))  # a shelf board at z = 10, nothing above it
    occ = occupancy_of(board)
    target = (8, 8, 10)  # resting on the board, sharing its voxel
    below = look_at([0.35, 0.85, 0.55], GRID.center(np.array([target]))[0])
    level = look_at([0.15, 0.85, 1.08], GRID.center(np.array([target]))[0])  # in the board's layer
    assert not visible_mask(WIDE, below, GRID, occ, surface=True)[target]
    assert visible_mask(WIDE, level, GRID, occ, surface=True)[target]


# --------------------------------------------------------------------------- visible mass
def test_visible_mass_sums_the_mass_in_line_of_sight_and_range():
    from genmos.local3d.visibility import lines_clear, visible_mass

    rng = np.random.default_rng(9)
    occ = occupancy_of(np.concatenate([box_voxels((7, 0, 0), (8, 12, 16)), floor_voxels()]))
    dense = np.ascontiguousarray(occ.dense(0))
    mass = rng.random(16**3) * (rng.random(16**3) < 0.3)
    points = np.array([[0.25, 0.45, 0.55], [1.35, 1.45, 0.35], [0.75, 1.5, 1.2]])
    got = visible_mass(dense, GRID.lo, GRID.resolution, points, mass, 0.1, 0.9, True)
    coords = all_voxels(16)
    centers = GRID.center(coords)
    for p, g in zip(points, got):
        d = np.linalg.norm(centers - p, axis=1)
        in_range = (d >= 0.1) & (d <= 0.9)
        clear = lines_clear(dense, GRID.lo, GRID.resolution, p, coords, True)
        want = mass[in_range & clear].sum()
        assert g == pytest.approx(want, rel=1e-12)
    assert got[0] != got[1]  # the wall splits what the two sides see


def floor_voxels() -> np.ndarray:
    return box_voxels((0, 0, 0), (16, 16, 1))


def test_voxels_seen_only_through_the_surface_rule_are_marked_grazing():
    occ = floor_scene()
    target = (10, 8, 0)
    pose = look_at([0.25, 0.85, 0.28], GRID.center(np.array([target]))[0])
    strict = visible_mask(WIDE, pose, GRID, occ, surface=False)
    vol = WIDE.visible_volume(pose, GRID, occ, surface=True)
    marked = np.zeros((16,) * 3, bool)
    marked[tuple(vol.coords[vol.grazing].T)] = True
    seen = np.zeros((16,) * 3, bool)
    seen[tuple(vol.coords.T)] = True
    # grazing is exactly what the surface rule adds to the strict answer
    assert marked[target] and np.array_equal(marked, seen & ~strict)
    codes = np.sort(morton.encode_xyz(np.argwhere(marked)))
    assert np.array_equal(vol.grazing_codes, codes)
    assert WIDE.visible_volume(pose, GRID, occ).grazing is None  # no rule, no grazing voxels


@pytest.mark.parametrize("seed", range(4))
def test_serial_and_parallel_masks_are_identical(seed):
    from genmos.local3d import visibility

    rng = np.random.default_rng(300 + seed)
    occ = _scene(seed)
    for surface in (False, True):
        eye = rng.uniform([0.05, 0.05, 0.1], [0.9, 1.55, 1.5])
        pose = look_at(eye, rng.uniform([0.9, 0.2, 0.1], [1.5, 1.4, 1.0]))
        args = (
            occ,
            GRID.lo,
            GRID.voxel_size(0),
            pose.position,
            np.ascontiguousarray(pose.rotation.T),
            WIDE.tan_h,
            WIDE.tan_v,
            WIDE.near,
            WIDE.far,
            np.array([0, 0, 0]),
            np.array([16, 16, 16]),
            True,
            surface,
        )
        serial = visibility._frustum_mask_serial(*args)
        parallel = visibility._frustum_mask_parallel(*args)
        assert serial.any() and np.array_equal(serial, parallel)
        assert np.array_equal(visibility.frustum_mask(*args), serial)
