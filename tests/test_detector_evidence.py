"""The detector model derived from precision and recall, and the Find it then needs: one
false detection is not evidence enough for Find, two views of a real target are."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pydantic import ValidationError

from genmos.agent import FindAction, Observation
from genmos.bench import paper
from genmos.bench.room import TARGET_SIDE, make_room
from genmos.geometry import Box3D, look_at
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.config import PlannerConfig
from genmos.local3d.observation import DetectorModel
from genmos.types import Detection

SPOT = np.array([2.0, 3.0, TARGET_SIDE / 2 + 1e-3])  # open floor, no target near (seed 0)


def test_alpha_and_beta_from_precision_and_recall():
    m = DetectorModel(precision=0.9, recall=0.8)
    assert m.derived and m.beta == pytest.approx(0.2) and m.alpha == pytest.approx(9.0)
    assert m.alpha_for(10, 1000) == pytest.approx(900.0)  # p/(1-p) * |V| / n_B
    assert m.alpha_for(50, 50) == pytest.approx(9.0)  # a label-only detection labels all of V
    assert DetectorModel(**m.model_dump()) == m  # a dump of a derived model validates again
    plain = DetectorModel(alpha=1e8, beta=0.1)
    assert not plain.derived and plain.alpha_for(10, 1000) == 1e8


@pytest.mark.parametrize(
    "data, field, text",
    [
        ({"precision": 0.9}, "recall", "give recall too"),
        ({"recall": 0.9}, "precision", "give precision too"),
        ({"precision": 0.9, "recall": 0.8, "alpha": 1e8}, "alpha", "not both"),
        ({"precision": 0.9, "recall": 0.8, "beta": 0.1}, "beta", "not both"),
        ({"precision": 1.0, "recall": 0.8}, "precision", "less than 1"),
    ],
)
def test_bad_precision_recall_names_the_field(data, field, text):
    with pytest.raises(ValidationError) as err:
        DetectorModel(**data)
    assert field in str(err.value) and text in str(err.value)


def test_derivation_matches_the_detector_it_models():
    """Monte Carlo of the model the derivation assumes: the target at one of P places in view
    (n_B voxels each); it is detected with probability r; independently a false detection
    comes at f = r (1 - p) / p a frame, at another place. Among frames with exactly one
    detection, the share that is true must be the posterior the factors give to its box
    (uniform prior over the view)."""
    p, r, places, n_box = 0.9, 0.8, 100, 10
    m = DetectorModel(precision=p, recall=r)
    f = r * (1 - p) / p
    rng = np.random.default_rng(0)
    n = 400_000
    hit = rng.random(n) < r  # the target's own detection
    false = rng.random(n) < f  # a false one (wherever it is, it is not the target's place)
    one = hit ^ false  # exactly one detection
    true_share = float(hit[one].mean())
    visible = places * n_box
    alpha = m.alpha_for(n_box, visible)
    posterior = n_box * alpha / (n_box * alpha + (visible - n_box) * m.beta)
    # exact would be r(1-f) / (r(1-f) + (1-r) f) * ...: the derivation drops q = f n_B/|V|
    # and f against 1; both are small here
    assert posterior == pytest.approx(true_share, abs=0.01)
    assert posterior > p  # a single detection alone moves the box to about the precision...
    assert posterior < m.find_confidence  # ...and never to what Find needs


def agent(model: DetectorModel, seed: int = 0):
    room = make_room(seed, paper.CAMERA)
    config = paper.agent_config(paper.BY_NAME["occupancy-32-pouct"], room.targets, seed)
    config = dataclasses.replace(
        config, detector=model, planner=PlannerConfig(num_sims=30, max_depth=4)
    )
    pose = look_at([2.0, 1.8, 1.2], SPOT)
    return room, LocalSearchAgent(config, room.points, pose), pose


def false_detection(label: str = "target0") -> Detection:
    return Detection(label, Box3D(SPOT, [TARGET_SIDE] * 3))


def test_with_the_papers_alpha_one_false_detection_is_a_sure_find():
    """The failure of issue #18 (lobby seeds 1 and 3): one false detection, then Find."""
    room, a, pose = agent(DetectorModel(alpha=1e8, beta=0.1))
    a.update(Observation(pose, [false_detection()]))
    action = a.plan()
    assert isinstance(action, FindAction) and a.last_stats == {"sure_find": True}
    a.update(Observation(pose, [false_detection()], action_id=action.action_id))
    found = a.found()["target0"].position
    assert np.linalg.norm(np.asarray(found) - room.targets["target0"]) > 0.2


def test_one_false_detection_is_not_evidence_enough():
    room, a, pose = agent(DetectorModel(precision=0.977, recall=0.85))
    a.update(Observation(pose, [false_detection()]))
    box = a.grid.box_voxels(SPOT - 0.1, SPOT + 0.1)
    mass = float(a.octree_beliefs["target0"].prob(0, box).sum())
    assert 0.2 < mass < a.config.detector.find_confidence  # believed, not confirmed
    assert not a._confirmed
    before = a.octree_beliefs["target0"].dense().copy()
    a.update(Observation(pose, [false_detection()]))  # the same image again
    assert np.array_equal(a.octree_beliefs["target0"].dense(), before)
    action = a.plan()
    assert a.last_stats.get("sure_find") is None
    if isinstance(action, FindAction):  # the planner may try: the Find then finds nothing
        a.update(Observation(pose, [false_detection()], action_id=action.action_id))
        assert a.found() == {}


def test_a_real_target_seen_from_two_views_is_found():
    room, a, _ = agent(DetectorModel(precision=0.977, recall=0.85))
    target = room.targets["target1"]
    det = Detection("target1", Box3D(target + [0.03, -0.02, 0.0], [TARGET_SIDE] * 3))
    first, second = look_at([2.0, 1.8, 1.2], target), look_at([3.0, 2.2, 1.2], target)
    a.update(Observation(first, [det]))
    assert "target1" not in a._confirmed
    a.update(Observation(second, [det]))
    assert "target1" in a._confirmed
    action = a.plan()
    assert isinstance(action, FindAction) and a.last_stats == {"sure_find": True}
    a.update(Observation(second, [det], action_id=action.action_id))
    assert np.linalg.norm(np.asarray(a.found()["target1"].position) - target) <= 0.2
