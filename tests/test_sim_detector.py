"""The simulated detector against the world's ground truth."""

from __future__ import annotations

import numpy as np
import pytest
from fixture_helpers import connected

from genmos.geometry import Pose, look_at
from genmos.plugins.interfaces import CameraFrame
from genmos.sim.detector import SimDetector
from genmos.sim.robot import SimRobotDriver


@pytest.fixture(scope="module")
def lobby():
    """Placement 0: the cat on the tall chair, the duck under the couch."""
    yield from connected(SimRobotDriver({"world": "lobby", "distractors": 0}))


@pytest.fixture(scope="module")
def behind():
    """Placement 2: the cat on the floor behind the couch."""
    yield from connected(
        SimRobotDriver({"world": "lobby", "target_placement": 2, "distractors": 0})
    )


def frame_at(robot, eye, target) -> CameraFrame:
    result = robot.move_to(look_at(eye, target))
    assert result.ok, result.message
    return robot.capture()


def test_fully_visible_target_is_detected_with_a_tight_box(lobby):
    cat = np.array(lobby.ground_truth()["cat"])
    frame = frame_at(lobby, (3.2, 2.6, 1.1), cat)
    dets = SimDetector({}).detect(frame)
    assert [d.object_id for d in dets] == ["cat"]
    box, truth = dets[0].box, lobby.world.target_box("cat")
    assert np.linalg.norm(box.center - truth.center) < 0.05
    # the box holds the visible surface only: inside the true box (plus the padding)
    assert np.all(box.min >= truth.min - 0.021) and np.all(box.max <= truth.max + 0.021)
    assert np.all(box.size > 0.05)


def test_target_under_the_couch_is_detected_from_low(lobby):
    duck = np.array(lobby.ground_truth()["duck"])
    frame = frame_at(lobby, (1.6, 3.2, 0.3), duck)
    dets = SimDetector({}).detect(frame)
    assert "duck" in [d.object_id for d in dets]
    duck_det = next(d for d in dets if d.object_id == "duck")
    assert np.linalg.norm(duck_det.box.center - duck) < 0.06


def test_target_occluded_by_furniture_is_not_detected(behind):
    cat = np.array(behind.ground_truth()["cat"])
    frame = frame_at(behind, (1.0, 3.35, 0.5), cat)
    # in the frustum and in range: only the couch hides it
    assert behind.camera_model().in_frustum(frame.pose, cat[None])[0]
    assert SimDetector({}).detect(frame) == []
    # walking behind the couch, it is seen
    frame = frame_at(behind, (2.1, 4.7, 0.5), cat)
    assert [d.object_id for d in SimDetector({}).detect(frame)] == ["cat"]


def test_target_beyond_max_range_is_not_detected(lobby):
    cat = np.array(lobby.ground_truth()["cat"])
    frame = frame_at(lobby, (3.2, 2.6, 1.1), cat)
    assert SimDetector({"max_range": 0.4}).detect(frame) == []
    assert SimDetector({"min_pixels": 320 * 240}).detect(frame) == []


def test_out_of_range_of_the_depth_camera_is_not_detected(lobby):
    # 2.2 m from the cat: RGB shows it, depth (far = 1.5 m) does not: no detection
    cat = np.array(lobby.ground_truth()["cat"])
    frame = frame_at(lobby, (1.7, 2.7, 1.1), cat)
    labels = frame.extras["segmentation"] == lobby.world.target_ids["cat"]
    assert labels.sum() > 30
    assert SimDetector({}).detect(frame) == []


def test_label_only_and_object_filter(lobby):
    cat = np.array(lobby.ground_truth()["cat"])
    frame = frame_at(lobby, (3.2, 2.6, 1.1), cat)
    dets = SimDetector({"label_only": True}).detect(frame)
    assert len(dets) == 1 and dets[0].box is None
    assert SimDetector({"objects": ["mug"]}).detect(frame) == []


def test_depth_outliers_are_dropped(lobby):
    cat = np.array(lobby.ground_truth()["cat"])
    frame = frame_at(lobby, (3.2, 2.6, 1.1), cat)
    clean = SimDetector({}).detect(frame)[0].box
    # corrupt a few cat pixels with far depths (a background leak at the silhouette)
    depth = frame.depth.copy()
    rows, cols = np.nonzero(frame.extras["segmentation"] == lobby.world.target_ids["cat"])
    depth[rows[:5], cols[:5]] = 1.45
    noisy = CameraFrame(frame.rgb, depth, frame.intrinsics, frame.pose, frame.stamp, frame.extras)
    box = SimDetector({}).detect(noisy)[0].box
    # the 5 pixels are gone, the rest is the clean box
    assert np.all(box.min >= clean.min - 1e-9) and np.all(box.max <= clean.max + 1e-9)
    assert np.allclose(box.size, clean.size, atol=0.01)
    # with the rejection switched off, the box would reach back 1.45 m from the camera
    loose = SimDetector({"outlier_mads": 1e6, "outlier_min": 10.0}).detect(noisy)[0].box
    assert np.max(loose.size) > 0.5


def test_miss_and_false_positive_rates_are_seeded(lobby):
    cat = np.array(lobby.ground_truth()["cat"])
    frame = frame_at(lobby, (3.2, 2.6, 1.1), cat)
    assert SimDetector({"miss_rate": 1.0}).detect(frame) == []

    def run(seed):
        det = SimDetector({"miss_rate": 0.5, "false_positive_rate": 0.5, "seed": seed})
        return [
            tuple(
                (d.object_id, None if d.box is None else tuple(d.box.center))
                for d in det.detect(frame)
            )
            for _ in range(30)
        ]

    a, b, c = run(7), run(7), run(8)
    assert a == b and a != c
    hits = sum(
        any(d[0] == "cat" and np.linalg.norm(np.array(d[1]) - cat) < 0.1 for d in f) for f in a
    )
    assert 5 < hits < 25, "about half the frames detect the cat"
    false = sum(len(f) for f in a) - hits
    assert 5 < false < 25, "about half the frames add a false detection"


def test_false_detection_lies_in_view(lobby):
    frame = frame_at(lobby, (2.5, 1.0, 1.0), (2.5, 2.5, 0.0))  # nothing but floor
    dets = SimDetector({"false_positive_rate": 1.0, "objects": ["cat"]}).detect(frame)
    assert len(dets) == 1 and dets[0].object_id == "cat"
    assert lobby.camera_model().in_frustum(frame.pose, dets[0].box.center[None])[0]


def test_a_frame_without_segmentation_is_refused():
    frame = CameraFrame(None, np.ones((4, 4), np.float32), np.eye(3), Pose([0, 0, 0]))
    with pytest.raises(ValueError, match="segmentation"):
        SimDetector({}).detect(frame)


def test_bad_params_name_the_key():
    with pytest.raises(ValueError, match=r"params\.miss_rate"):
        SimDetector({"miss_rate": 1.5})
    with pytest.raises(ValueError, match=r"params\.colour"):
        SimDetector({"colour": "red"})
