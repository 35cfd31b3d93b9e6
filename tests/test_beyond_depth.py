"""A detection beyond the depth camera's range (``Detection.beyond_depth``, #18): its box's
voxels are labelled whether the camera's visible volume holds them or not (nothing is seen
there), on both levels of a search, and it never gives a place to Find."""

from __future__ import annotations

import numpy as np
from test_area_belief import box_mask, expected_2d, seen_mask
from test_detector_evidence import agent
from test_hierarchy import make_search, world  # noqa: F401

from genmos.agent import FindAction, Observation
from genmos.bench.hier import config
from genmos.geometry import Box3D, look_at, yaw_pitch_pose
from genmos.local3d.observation import DetectorModel, box_codes, update_beliefs
from genmos.types import Detection

POSE = yaw_pitch_pose([2.5, 2.5, 0.6], np.radians(30), np.radians(5))  # near level: 2 m ahead


def far_box(pose, distance: float, side: float = 0.3) -> Box3D:
    """A box on the camera's axis ``distance`` ahead (beyond a 1.5 m range for 2 m)."""
    return Box3D(pose.position + distance * pose.rotation[:, 2], [side] * 3)


def test_the_area_record_labels_a_beyond_depth_box_seen_or_not(world):  # noqa: F811
    hs = make_search(world)
    log3d = hs.area_belief.log3d["cat"].copy()
    det = config(0).local.detector
    box = far_box(POSE, 2.2)
    seen, inside = seen_mask(hs, POSE), box_mask(hs, box)
    assert inside.any() and not (seen & inside).any()  # beyond what the camera sees
    plain = make_search(world)
    plain.update(Observation(POSE, [Detection("cat", box)]))  # as if it came from depth
    hs.update(Observation(POSE, [Detection("cat", box, beyond_depth=True)]))
    alpha = det.alpha_for(int(inside.sum()), int(seen.sum()))
    want = expected_2d(hs, log3d, np.where(inside, alpha, np.where(seen, det.beta, 1.0)))
    assert np.allclose(hs.beliefs2d["cat"].prob, want, rtol=1e-9, atol=1e-15)
    cell = tuple(hs.region.cell_of(box.center[None])[0][0])
    assert hs.beliefs2d["cat"].prob[cell] > 5 * plain.beliefs2d["cat"].prob[cell]
    assert hs._detected == {}, "a beyond-depth box gives no place for a global Find"


def test_the_local_belief_labels_a_beyond_depth_box_and_never_finds_it():
    room, a, pose = agent(DetectorModel(precision=0.94, recall=0.82))
    target = room.targets["target1"]
    pose = look_at(target - np.array([2.2, 0.0, -0.6]), target)  # 2.3 m away
    box = Box3D(target, [0.3] * 3)
    volume = a.camera.visible_volume(pose, a.grid, a.occupancy, level=0, surface=True)
    codes = box_codes(volume, box)
    assert codes.size and not np.isin(codes, volume.codes).any()  # out of the camera's range
    belief = a.octree_beliefs["target1"]
    coords = a.grid.box_voxels(box.min, box.max, 0)
    before = float(belief.prob(0, coords).sum())
    plain = update_beliefs({}, volume, [Detection("target1", box)], a.config.detector)
    assert plain.ignored  # (no target here: every detection is reported ignored)
    for _ in range(3):  # three views from about the same place
        pose = look_at(pose.position + [0.0, 0.05, 0.0], target)
        a.update(Observation(pose, [Detection("target1", box, beyond_depth=True)]))
    after = float(a.octree_beliefs["target1"].prob(0, coords).sum())
    assert after > 0.5 > 5 * before  # the belief went there...
    assert a._detected == {} and not a._confirmed  # ...but nothing to Find
    action = a.plan()
    if isinstance(action, FindAction):
        a.update(
            Observation(pose, [Detection("target1", box, beyond_depth=True)], action.action_id)
        )
        assert a.found() == {}


def test_beyond_depth_detections_are_not_sent_to_a_remote_agent():
    from genmos.proto.convert import detection_from_pb, detections_to_pb

    near = Detection("cat", Box3D([1.0, 2.0, 0.5], [0.2] * 3), 0.8)
    far = Detection("cat", Box3D([3.0, 2.0, 0.5], [0.2] * 3), 0.6, beyond_depth=True)
    sent = detections_to_pb([near, far, near])
    assert [detection_from_pb(m, i) for i, m in enumerate(sent)] == [near, near]
