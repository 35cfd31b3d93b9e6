"""update_beliefs against a brute-force dense update: alpha on labelled voxels (a box's voxels in
the visible volume, the paper's rule), beta on the other visible ones, occluded voxels untouched,
bad detections reported and without effect."""

from __future__ import annotations

import numpy as np
import pytest

from genmos.geometry import Box3D, look_at
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.observation import Detection, DetectorModel, update_beliefs
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.octree_belief import OctreeBelief
from genmos.local3d.prior import region_belief

GRID = VoxelGrid((0.0, 0.0, 0.0), 0.1, 16)
CAMERA = FrustumCamera(fov=70, aspect=1.2, near=0.1, far=2.0)
MODEL = DetectorModel(alpha=1e8, beta=0.1)
POSE = look_at([0.05, 0.83, 0.62], [1.5, 0.8, 0.4])


def scene() -> OccupancyOctree:
    occ = OccupancyOctree(GRID)
    wall = np.stack(np.meshgrid([9], np.arange(3, 13), np.arange(0, 9), indexing="ij"), -1)
    occ.add_voxels(wall.reshape(-1, 3))  # hides part of the frustum
    return occ


def brute_box_mask(box: Box3D, grid: VoxelGrid = GRID, level: int = 0) -> np.ndarray:
    """Voxels whose cube [i, i+1) * size overlaps the box (sharing only a face does not count)."""
    side, vs = grid.side(level), grid.voxel_size(level)
    per_axis = []
    for a in range(3):
        lo_v = grid.origin[a] + np.arange(side) * vs
        per_axis.append((lo_v + vs > box.min[a]) & (lo_v < box.max[a]))
    return per_axis[0][:, None, None] & per_axis[1][None, :, None] & per_axis[2][None, None, :]


def visible_dense(volume, side: int) -> np.ndarray:
    mask = np.zeros((side,) * 3, bool)
    mask[tuple(volume.coords.T)] = True
    return mask


def log_values(belief: OctreeBelief, level: int = 0) -> np.ndarray:
    side = belief.size >> level
    coords = np.argwhere(np.ones((side,) * 3, bool))
    return belief.log_value(level, coords).reshape((side,) * 3)


def fresh_beliefs() -> dict[str, OctreeBelief]:
    rng = np.random.default_rng(0)
    mask = rng.random((16,) * 3) < 0.9  # a region prior with a few holes
    return {"book": region_belief(mask), "cup": OctreeBelief(16)}


def expected_after(before: np.ndarray, alpha_mask: np.ndarray, beta_mask: np.ndarray) -> np.ndarray:
    out = before.copy()
    out[alpha_mask] += np.log(MODEL.alpha)
    out[beta_mask & ~alpha_mask] += np.log(MODEL.beta)
    return out


def assert_log_equal(got: np.ndarray, expected: np.ndarray) -> None:
    assert np.array_equal(got == -np.inf, expected == -np.inf)
    fin = np.isfinite(expected)
    np.testing.assert_allclose(got[fin], expected[fin], rtol=0, atol=1e-8)


@pytest.fixture(scope="module")
def volume():
    vol = CAMERA.visible_volume(POSE, GRID, scene())
    frustum = CAMERA.in_frustum(POSE, GRID.center(np.argwhere(np.ones((16,) * 3, bool))))
    assert 0 < len(vol) < frustum.sum(), "the scene must both show and hide voxels"
    return vol


def test_box_detection_multiplies_box_voxels_by_alpha_and_other_visible_by_beta(volume):
    beliefs = fresh_beliefs()
    before = {k: log_values(b) for k, b in beliefs.items()}
    box = Box3D([0.52, 0.77, 0.33], [0.14, 0.08, 0.10])
    report = update_beliefs(beliefs, volume, [Detection("book", box)], MODEL)
    seen, in_box = visible_dense(volume, 16), brute_box_mask(box)
    assert in_box.sum() == 8  # x in [0.45, 0.59], y in [0.73, 0.81], z in [0.28, 0.38]: 2 x 2 x 2
    assert np.all(seen[in_box]), "the box must be in view for this test"
    assert_log_equal(log_values(beliefs["book"]), expected_after(before["book"], in_box, seen))
    assert_log_equal(
        log_values(beliefs["cup"]), expected_after(before["cup"], np.zeros_like(seen), seen)
    )
    assert report.visible == len(volume)
    assert report.labelled == {"book": int(in_box.sum()), "cup": 0}
    assert report.ignored == []
    # probabilities: the book is almost surely in the box now
    assert beliefs["book"].dense(0)[in_box].sum() > 1 - 1e-5  # 8e8 against < 4096 others


def test_a_box_labels_only_its_voxels_in_the_visible_volume(volume):
    # A box straddling the wall: its voxels behind the wall are not in V and keep their value
    # (the paper labels only voxels in V).
    beliefs = fresh_beliefs()
    before = log_values(beliefs["book"])
    box = Box3D([0.95, 0.8, 0.3], [0.25, 0.2, 0.2])
    seen, in_box = visible_dense(volume, 16), brute_box_mask(box)
    assert (in_box & ~seen).any() and (in_box & seen).any()
    report = update_beliefs(beliefs, volume, [Detection("book", box)], MODEL)
    assert_log_equal(log_values(beliefs["book"]), expected_after(before, in_box & seen, seen))
    assert report.labelled["book"] == (in_box & seen).sum()


def test_the_whole_box_option_labels_voxels_hidden_by_the_objects_own_surface(volume):
    beliefs = fresh_beliefs()
    before = log_values(beliefs["book"])
    box = Box3D([0.95, 0.8, 0.3], [0.25, 0.2, 0.2])
    seen, in_box = visible_dense(volume, 16), brute_box_mask(box)
    model = DetectorModel(alpha=MODEL.alpha, beta=MODEL.beta, box_labels="whole-box")
    update_beliefs(beliefs, volume, [Detection("book", box)], model)
    assert_log_equal(log_values(beliefs["book"]), expected_after(before, in_box, seen))


def test_a_box_out_of_view_labels_nothing_and_is_reported(volume):
    """A box above the frustum (inside the octree) raises no unseen voxel: it is ignored, and
    its reason does not say "outside" (the octree holds it)."""
    reference = fresh_beliefs()
    update_beliefs(reference, volume, [], MODEL)
    beliefs = fresh_beliefs()
    box = Box3D([0.05, 0.1, 1.45], [0.08, 0.15, 0.15])  # beside the camera, out of view
    assert not (brute_box_mask(box) & visible_dense(volume, 16)).any()
    det = Detection("book", box)
    report = update_beliefs(beliefs, volume, [det], MODEL)
    assert [d for d, _ in report.ignored] == [det]
    assert "not in view" in report.ignored[0][1] and "outside" not in report.ignored[0][1]
    for oid in beliefs:
        assert np.array_equal(log_values(beliefs[oid]), log_values(reference[oid]))


def test_box_labels_must_be_a_known_rule():
    with pytest.raises(ValueError, match="box_labels"):
        DetectorModel(box_labels="everything")


def test_label_only_detection_multiplies_every_visible_voxel_by_alpha(volume):
    beliefs = fresh_beliefs()
    before = {k: log_values(b) for k, b in beliefs.items()}
    report = update_beliefs(beliefs, volume, [Detection("cup")], MODEL)
    seen = visible_dense(volume, 16)
    assert_log_equal(log_values(beliefs["cup"]), expected_after(before["cup"], seen, seen))
    assert_log_equal(
        log_values(beliefs["book"]), expected_after(before["book"], np.zeros_like(seen), seen)
    )
    assert report.labelled == {"book": 0, "cup": len(volume)}


def test_no_detection_multiplies_visible_by_beta_and_leaves_occluded_unchanged(volume):
    beliefs = fresh_beliefs()
    before = {k: log_values(b) for k, b in beliefs.items()}
    update_beliefs(beliefs, volume, [], MODEL)
    seen = visible_dense(volume, 16)
    frustum = CAMERA.in_frustum(POSE, GRID.center(np.argwhere(np.ones((16,) * 3, bool)))).reshape(
        (16,) * 3
    )
    occluded = frustum & ~seen
    assert occluded.sum() > 20
    for oid, belief in beliefs.items():
        after = log_values(belief)
        assert_log_equal(after, expected_after(before[oid], np.zeros_like(seen), seen))
        # the paper's Val of UNKNOWN (occluded) voxels and of voxels out of view: unchanged
        assert np.array_equal(after[~seen], before[oid][~seen])
        # their probability rose because the visible ones fell
        p = belief.dense(0)
        assert p[occluded & (p > 0)].min() > 1.0 / (16**3)


def test_ignored_detections_are_reported_and_change_nothing(volume):
    reference = fresh_beliefs()
    update_beliefs(reference, volume, [], MODEL)
    beliefs = fresh_beliefs()
    unknown = Detection("teapot", Box3D([0.5, 0.8, 0.3], [0.1, 0.1, 0.1]))
    outside = Detection("book", Box3D([5.0, 5.0, 5.0], [0.2, 0.2, 0.2]))
    below = Detection("cup", Box3D([0.5, 0.8, -0.5], [0.2, 0.2, 0.2]))
    report = update_beliefs(beliefs, volume, [unknown, outside, below], MODEL)
    assert [d for d, _ in report.ignored] == [unknown, outside, below]
    reasons = [r for _, r in report.ignored]
    assert "teapot" in reasons[0] and "not a target" in reasons[0]
    assert "outside" in reasons[1] and "outside" in reasons[2]
    assert report.labelled == {"book": 0, "cup": 0}
    for oid in beliefs:  # exactly as if the frame had no detection at all
        assert np.array_equal(log_values(beliefs[oid]), log_values(reference[oid]))


def test_two_boxes_and_a_partly_outside_box_label_their_union_once(volume):
    beliefs = fresh_beliefs()
    before = log_values(beliefs["book"])
    a = Box3D([0.5, 0.8, 0.3], [0.25, 0.25, 0.25])
    b = Box3D([0.6, 0.9, 0.35], [0.25, 0.25, 0.25])  # overlaps a
    c = Box3D([0.02, 1.55, 1.55], [0.2, 0.2, 0.2])  # sticks out of the grid on two sides
    report = update_beliefs(
        beliefs, volume, [Detection("book", a), Detection("book", b), Detection("book", c)], MODEL
    )
    union = brute_box_mask(a) | brute_box_mask(b) | brute_box_mask(c)
    assert (brute_box_mask(a) & brute_box_mask(b)).any()
    seen = visible_dense(volume, 16)
    assert_log_equal(log_values(beliefs["book"]), expected_after(before, union & seen, seen))
    assert report.labelled["book"] == (union & seen).sum()


def test_label_only_and_box_together_label_the_union(volume):
    beliefs = fresh_beliefs()
    before = log_values(beliefs["cup"])
    box = Box3D([0.05, 0.1, 1.45], [0.08, 0.15, 0.15])  # beside the camera, out of view
    update_beliefs(beliefs, volume, [Detection("cup"), Detection("cup", box)], MODEL)
    seen = visible_dense(volume, 16)
    in_box = brute_box_mask(box)
    assert not (in_box & seen).any()
    assert_log_equal(log_values(beliefs["cup"]), expected_after(before, seen, seen))


def test_update_at_level_1_multiplies_whole_nodes():
    occ = scene()
    volume = CAMERA.visible_volume(POSE, GRID, occ, level=1)
    beliefs = {"book": OctreeBelief(16)}
    before = log_values(beliefs["book"], 1)
    box = Box3D([0.52, 0.77, 0.33], [0.14, 0.08, 0.10])
    update_beliefs(beliefs, volume, [Detection("book", box)], MODEL)
    seen = visible_dense(volume, 8)
    in_box = brute_box_mask(box, level=1)
    assert_log_equal(log_values(beliefs["book"], 1), expected_after(before, in_box & seen, seen))
    # every ground voxel of a node got the node's factor: ground values stay uniform per node
    ground = log_values(beliefs["book"], 0).reshape(8, 2, 8, 2, 8, 2)
    assert np.all(ground.max(axis=(1, 3, 5)) == ground.min(axis=(1, 3, 5)))


def test_empty_volume_and_no_detection_change_nothing():
    volume = CAMERA.visible_volume(look_at([5.0, 5.0, 5.0], [9.0, 9.0, 9.0]), GRID, scene())
    assert len(volume) == 0
    beliefs = fresh_beliefs()
    before = log_values(beliefs["book"])
    report = update_beliefs(beliefs, volume, [Detection("book")], MODEL)
    assert np.array_equal(log_values(beliefs["book"]), before)
    assert report.visible == 0 and report.labelled["book"] == 0


def test_box_voxels_match_brute_force_overlap():
    rng = np.random.default_rng(1)
    for _ in range(50):
        box = Box3D(rng.uniform(-0.2, 1.8, 3), rng.uniform(0.01, 0.6, 3))
        coords = GRID.box_voxels(box.min, box.max)
        got = np.zeros((16,) * 3, bool)
        got[tuple(coords.T)] = True
        assert len(coords) == got.sum()
        assert np.array_equal(got, brute_box_mask(box))


@pytest.mark.parametrize("alpha,beta", [(0.0, 0.1), (1e8, -0.1), (np.inf, 0.1), (1e8, np.nan)])
def test_detector_model_is_validated(alpha, beta):
    with pytest.raises(ValueError, match="alpha|beta"):
        DetectorModel(alpha=alpha, beta=beta)


def test_grazing_voxels_are_labelled_free_with_beta_to_the_grazing_power():
    """A voxel seen only at a grazing angle gets beta ** grazing, the others beta, a detection's
    box alpha (brute force over the dense grid)."""
    occ = OccupancyOctree(GRID)
    occ.add_voxels(np.argwhere(np.ones((16, 16, 1), bool)))  # a floor layer
    pose = look_at([0.25, 0.85, 0.28], [1.05, 0.85, 0.05])
    vol = CAMERA.visible_volume(pose, GRID, occ, surface=True)
    grazing = np.zeros((16,) * 3, bool)
    grazing[tuple(vol.coords[vol.grazing].T)] = True
    seen = visible_dense(vol, 16)
    assert grazing.sum() > 10 and (seen & ~grazing).sum() > 10
    box = Box3D([0.45, 0.85, 0.05], [0.1, 0.1, 0.1])
    labelled = brute_box_mask(box) & seen
    assert labelled.any()
    model = DetectorModel(alpha=1e8, beta=0.1, grazing=0.5)
    beliefs = fresh_beliefs()
    before = {k: log_values(b) for k, b in beliefs.items()}
    update_beliefs(beliefs, vol, [Detection("book", box)], model)
    for oid, belief in beliefs.items():
        expected = before[oid].copy()
        alpha = labelled if oid == "book" else np.zeros_like(seen)
        expected[seen & ~grazing & ~alpha] += np.log(0.1)
        expected[grazing & ~alpha] += 0.5 * np.log(0.1)
        expected[alpha] += np.log(1e8)
        assert_log_equal(log_values(belief), expected)


@pytest.mark.parametrize("grazing", [-0.1, 1.5, float("nan")])
def test_grazing_outside_0_1_is_a_clear_error(grazing):
    with pytest.raises(ValueError, match="grazing"):
        DetectorModel(grazing=grazing)
