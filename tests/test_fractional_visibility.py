"""The fractional line of sight (#18): a voxel's share of clear sub-rays against an exact
brute force (slab clipping of every sub-ray against every obstacle), a half-hidden voxel seen
half, and the no-detection update ``1 - f (1 - beta)`` it drives (exactly beta where f is 1)."""

from __future__ import annotations

import numpy as np
import pytest

from genmos.geometry import Box3D, look_at
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import LocalSearchConfig, TargetSpec
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.observation import Detection, DetectorModel, update_beliefs
from genmos.local3d.octree_belief import OctreeBelief
from genmos.local3d.visibility import (
    SERIAL_BELOW,
    SUB_RAY_ENDS,
    _frustum_share_parallel,
    _frustum_share_serial,
    frustum_boxes,
    frustum_mask,
)

GRID = VoxelGrid((0.0, 0.0, 0.0), 0.1, 16)
WIDE = FrustumCamera(fov=70, aspect=1.3, near=0.05, far=3.0)
MODEL = DetectorModel(alpha=1e8, beta=0.1)
TOUCH = 1e-9  # overlaps below this (voxel units) are a line only touching a box


def _clip(cam, ends, boxes):
    """Line parameters (lo, hi), each (E, B), where the segments cam -> ends (E, 3) are inside
    each unit box (B, 3 min corners): empty where lo >= hi."""
    d = (ends - cam)[:, None, :]
    b = boxes[None].astype(float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ta, tb = (b - cam) / d, (b + 1 - cam) / d
    on = (cam >= b) & (cam <= b + 1)
    lo = np.where(d == 0, np.where(on, -np.inf, np.inf), np.minimum(ta, tb)).max(axis=2)
    hi = np.where(d == 0, np.where(on, np.inf, -np.inf), np.maximum(ta, tb)).min(axis=2)
    return lo, hi


def brute_share(occ, cam, target, surface):
    """(share, grazing, ambiguous) for one target voxel, straight from the definition: a sub-ray
    is clear when no occupied voxel (not the target, not the camera's own) holds a stretch of it
    before it enters the target voxel; with the surface exemption (camera at or above the
    target's layer, the target occupied) the voxels touching the target and the top-surface
    voxels of its layer are passed (grazing: no sub-ray is clear without that)."""
    own = np.floor(cam).astype(int)
    boxes = np.argwhere(occ)
    boxes = boxes[np.any(boxes != target, axis=1) & np.any(boxes != own, axis=1)]
    side = occ.shape[2]
    exempt = np.zeros(len(boxes), bool)
    applies = bool(surface and cam[2] >= target[2] and occ[tuple(target)])
    if applies:
        near = np.all(np.abs(boxes - target) <= 1, axis=1)
        above = np.minimum(boxes[:, 2] + 1, side - 1)
        top = (boxes[:, 2] == target[2]) & (
            (boxes[:, 2] + 1 >= side) | ~occ[boxes[:, 0], boxes[:, 1], above]
        )
        exempt = near | top
    ends = target + SUB_RAY_ENDS
    t_in = np.maximum(_clip(cam, ends, target[None])[0], 0.0)  # where each enters the target
    lo, hi = _clip(cam, ends, boxes)
    ov = np.minimum(hi, t_in) - np.maximum(lo, 0.0)  # (8, B): > 0 a stretch inside an obstacle
    ambiguous = bool(np.any(np.abs(ov) < TOUCH))
    plain = int((~np.any(ov > 0, axis=1)).sum())
    relaxed = int((~np.any(ov[:, ~exempt] > 0, axis=1)).sum())
    if applies:
        return relaxed / 8, plain == 0 and relaxed > 0, ambiguous
    return plain / 8, False, ambiguous


def shares(camera, pose, occ, level=0, surface=False):
    volume = camera.visible_volume(pose, GRID, occ, level=level, surface=surface, fractional=True)
    return volume, {tuple(c): f for c, f in zip(volume.coords.tolist(), volume.fraction)}


def _scene(seed: int, side: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    occ = rng.random((side,) * 3) < 0.02
    occ[side * 5 // 8, side // 8 : side * 7 // 8, : side // 2] = True  # a wall
    occ[side // 5 : side // 2, side // 2 : side * 7 // 8, side * 3 // 8] = True  # a table top
    occ[:, :, 0] = True  # a floor
    return occ


@pytest.mark.parametrize("seed", range(2))
@pytest.mark.parametrize("level", [0, 1])
@pytest.mark.parametrize("surface", [False, True])
def test_shares_equal_the_brute_force_on_random_scenes(seed, level, surface):
    rng = np.random.default_rng(300 + seed)
    side = GRID.side(level)
    occ = _scene(seed, side)
    vs = GRID.voxel_size(level)
    fractional, compared, ambiguous = 0, 0, 0
    for _ in range(2):
        eye = rng.uniform([0.05, 0.05, 0.3], [0.9, 1.55, 1.5])
        pose = look_at(eye, rng.uniform([0.9, 0.2, 0.1], [1.5, 1.4, 1.0]))
        volume, got = shares(WIDE, pose, occ, level, surface)
        grazing = {tuple(c) for c in volume.coords[volume.grazing].tolist()} if surface else set()
        frustum = WIDE.visible_volume(pose, GRID, None, level=level)
        cam = (eye - GRID.lo) / vs
        assert set(got) <= {tuple(c) for c in frustum.coords.tolist()}
        # every voxel seen in part, and as many others at random (the brute force is slow)
        part = np.array([0 < got.get(tuple(c), 0.0) < 1 for c in frustum.coords.tolist()])
        others = np.flatnonzero(~part)
        picked = np.concatenate(
            [np.flatnonzero(part)[:150], rng.choice(others, min(150, len(others)), replace=False)]
        )
        for target in frustum.coords[picked]:
            want, want_graze, ambig = brute_share(occ, cam, target, surface)
            if ambig:  # a sub-ray only touching an obstacle: the DDA's tie rule decides
                ambiguous += 1
                continue
            key = tuple(target.tolist())
            assert got.get(key, 0.0) == pytest.approx(want), key
            assert (key in grazing) == want_graze, key
            compared += 1
            fractional += 0 < want < 1
    assert compared > 100 and ambiguous <= compared // 10
    assert fractional > 5, "the scenes should hold voxels seen in part"


def test_a_half_hidden_voxel_is_seen_half():
    # The camera sits just below the layer of voxel (10, 5, 5): the lines to that voxel's upper
    # octants rise into its layer before x = 2, those to its lower octants only after x = 3, so
    # one obstacle at (2, 5, 4) hides exactly the lower half. One line to the centre (the
    # default) calls the whole voxel hidden.
    occ = np.zeros((16,) * 3, bool)
    occ[2, 5, 4] = True
    pose = look_at(np.array([0.5, 5.5, 4.9]) * 0.1, np.array([10.5, 5.5, 5.5]) * 0.1)
    _, got = shares(WIDE, pose, occ)
    assert got[(10, 5, 5)] == 0.5
    assert not WIDE.visible_volume(pose, GRID, occ).contains(np.array([[10, 5, 5]]))[0]
    occ[2, 5, 5] = True  # the upper half hidden too
    _, got = shares(WIDE, pose, occ)
    assert (10, 5, 5) not in got


def test_without_obstacles_every_frustum_voxel_is_fully_seen():
    pose = look_at([0.05, 0.11, 0.93], [1.2, 1.0, 0.4])
    empty = np.zeros((16,) * 3, bool)
    volume, got = shares(WIDE, pose, empty)
    centre = WIDE.visible_volume(pose, GRID, empty)
    assert np.array_equal(volume.coords, centre.coords)
    assert np.all(volume.fraction == 1.0)


def test_serial_and_parallel_shares_are_identical():
    occ = _scene(1, 16)
    pose = look_at([0.1, 0.2, 1.2], [1.4, 1.3, 0.3])
    (blo,), (bhi,) = frustum_boxes(WIDE.corners(pose)[None], GRID.lo, 0.1, 16)
    args = (occ, GRID.lo, 0.1, pose.position, np.ascontiguousarray(pose.rotation.T))
    rest = (WIDE.tan_h, WIDE.tan_v, WIDE.near, WIDE.far, blo, bhi, True, SUB_RAY_ENDS)
    a, ga = _frustum_share_serial(*args, *rest)
    b, gb = _frustum_share_parallel(*args, *rest)
    assert np.prod(bhi - blo) < SERIAL_BELOW  # the dispatcher would take the serial one
    assert np.array_equal(a, b) and np.array_equal(ga, gb)
    # the same frustum as the one line to each centre (a voxel whose centre line is clear may
    # still have every octant's line blocked, and the reverse)
    mask = frustum_mask(*args, *rest[:6], False, False)
    assert not np.any((a > 0) & (mask == 0))


def test_no_detection_multiplies_by_one_minus_share_times_one_minus_beta():
    occ = _scene(0, 16)
    pose = look_at([0.1, 0.2, 1.2], [1.4, 1.3, 0.3])
    volume, _ = shares(WIDE, pose, occ)
    assert np.any(volume.fraction < 1) and np.any(volume.fraction == 1)
    belief = OctreeBelief(16)
    before = belief.dense_log_value(0)
    update_beliefs({"cup": belief}, volume, [], MODEL)
    after = belief.dense_log_value(0)
    want = before.copy()
    at = tuple(volume.coords.T)
    f = volume.fraction
    want[at] += np.log(np.where(f == 1, 0.1, 1 - f * 0.9))
    np.testing.assert_allclose(after, want, rtol=0, atol=1e-12)
    # fully seen voxels get beta itself, not 1 - (1 - beta) (which rounds differently)
    full = volume.coords[f == 1][0]
    assert after[tuple(full)] - before[tuple(full)] == np.log(0.1)


def test_a_detection_still_labels_its_seen_voxels_with_alpha():
    occ = _scene(0, 16)
    pose = look_at([0.1, 0.2, 1.2], [1.4, 1.3, 0.3])
    volume, got = shares(WIDE, pose, occ)
    part = next(c for c, f in got.items() if f < 1)
    centre = GRID.center(np.array([part]))[0]
    det = Detection("cup", Box3D(centre, [0.05] * 3))
    belief = OctreeBelief(16)
    before = belief.dense_log_value(0)
    update_beliefs({"cup": belief}, volume, [det], MODEL)
    assert belief.dense_log_value(0)[part] - before[part] == pytest.approx(np.log(1e8))


def test_without_obstacles_fractional_and_centre_updates_are_bit_identical():
    pose = look_at([0.05, 0.11, 0.93], [1.2, 1.0, 0.4])
    empty = np.zeros((16,) * 3, bool)
    a, b = OctreeBelief(16), OctreeBelief(16)
    update_beliefs({"x": a}, WIDE.visible_volume(pose, GRID, empty, surface=True), [], MODEL)
    volume = WIDE.visible_volume(pose, GRID, empty, surface=True, fractional=True)
    update_beliefs({"x": b}, volume, [], MODEL)
    assert np.array_equal(a.dense_log_value(0), b.dense_log_value(0))


def test_line_of_sight_is_validated():
    with pytest.raises(ValueError, match="line_of_sight"):
        LocalSearchConfig(targets=(TargetSpec("cup"),), line_of_sight="rays")


def test_grazing_voxels_take_their_fractional_factor_to_the_grazing_power():
    occ = np.zeros((16,) * 3, bool)
    occ[:, :, 0] = True  # a floor seen at a low angle: its far voxels only through the exemption
    pose = look_at([0.05, 0.8, 0.12], [1.5, 0.8, 0.05])
    volume, _ = shares(WIDE, pose, occ, surface=True)
    assert volume.grazing.any() and not volume.grazing.all()
    model = DetectorModel(alpha=1e8, beta=0.1, grazing=0.5)
    belief = OctreeBelief(16)
    before = belief.dense_log_value(0)
    update_beliefs({"cup": belief}, volume, [], model)
    got = (belief.dense_log_value(0) - before)[tuple(volume.coords.T)]
    f = volume.fraction
    free = np.where(f == 1, 0.1, 1 - f * 0.9)
    want = np.log(np.where(volume.grazing, free**0.5, free))
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
