"""Detector noise (genmos.sim.noise) and the noisy detector of `genmos bench paper`."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from genmos.bench import paper
from genmos.bench.room import make_room, start_pose
from genmos.cli import build_parser
from genmos.geometry import Box3D, look_at
from genmos.local3d.observation import DetectorModel
from genmos.sim.noise import DetectorNoise, NoiseSampler, parse_pose_noise


@pytest.mark.parametrize(
    "kwargs, text",
    [
        ({"false_positive_rate": 1.5}, "false_positive_rate"),
        ({"miss_rate": -0.1}, "miss_rate"),
        ({"box_jitter_m": -1.0}, "box_jitter_m"),
        ({"pose_noise": (0.02, -2.0)}, "pose_noise"),
    ],
)
def test_bad_noise_names_the_field(kwargs, text):
    with pytest.raises(ValueError, match=text):
        DetectorNoise(**kwargs)


def test_pose_noise_text():
    assert parse_pose_noise("2,2") == (0.02, 2.0)
    assert parse_pose_noise(" 0.5 , 1 ") == (0.005, 1.0)
    for bad in ("2", "2,2,2", "a,b", "-1,2", "nan,1"):
        with pytest.raises(ValueError, match="--pose-noise"):
            parse_pose_noise(bad)


def test_cli_noise_options(capsys):
    args = build_parser().parse_args(
        ["bench", "paper", "--false-positive-rate", "0.02", "--miss-rate", "0.15",
         "--box-jitter", "3", "--pose-noise", "2,2"]
    )  # fmt: skip
    assert paper.noise_overrides(args) == {
        "false_positive_rate": 0.02,
        "miss_rate": 0.15,
        "box_jitter_m": 0.03,
        "pose_noise": (0.02, 2.0),
    }
    for argv, text in (
        (["--pose-noise", "2"], "--pose-noise: expected CM,DEGREES"),
        (["--miss-rate", "2"], "--miss-rate: expected a probability"),
        (["--box-jitter", "-3"], "--box-jitter: expected cm >= 0"),
    ):
        with pytest.raises(SystemExit):
            build_parser().parse_args(["bench", "paper", *argv])
        assert text in capsys.readouterr().err


def test_the_noisy_row_and_its_detector_model():
    noise = paper.BY_NAME["occupancy-32-pouct-noisy"].noise
    assert noise == paper.NOISY
    assert noise.false_positive_rate == 0.02 and noise.miss_rate == 0.15
    assert noise.box_jitter_m == 0.03 and noise.pose_noise == (0.02, 2.0)
    assert noise.recall == pytest.approx(0.85)
    assert noise.precision() == pytest.approx(0.85 / 0.87)
    model = paper.detector_model(noise)
    assert model.derived and model.recall == pytest.approx(0.85)
    # the clean rows keep the paper's model (their results do not change)
    assert paper.detector_model(None) == DetectorModel(alpha=1e8, beta=0.1)
    assert paper.detector_model(paper.TRUTHFUL) == DetectorModel(alpha=1e8, beta=0.1)
    assert all(s.noise is None for s in paper.SETTINGS if s.name != "occupancy-32-pouct-noisy")


def test_sources_are_seeded_and_independent():
    a = NoiseSampler(DetectorNoise(false_positive_rate=0.3), 5)
    b = NoiseSampler(DetectorNoise(false_positive_rate=0.3, box_jitter_m=0.05), 5)
    box = Box3D([1.0, 1.0, 1.0], [0.1, 0.1, 0.1])
    draws_a = [a.false_positive() for _ in range(200)]
    draws_b = []
    for _ in range(200):
        b.jitter(box)  # the jitter's draws do not move the false positives'
        draws_b.append(b.false_positive())
    assert draws_a == draws_b and 30 < sum(draws_a) < 90
    c = NoiseSampler(DetectorNoise(false_positive_rate=0.3), 6)
    assert [c.false_positive() for _ in range(200)] != draws_a


def test_jitter_and_pose_errors_have_their_spread():
    noise = DetectorNoise(box_jitter_m=0.03, pose_noise=(0.02, 2.0))
    s = NoiseSampler(noise, 0)
    box = Box3D([1.0, 2.0, 0.5], [0.1, 0.1, 0.1])
    offsets = np.array([s.jitter(box).center - box.center for _ in range(3000)])
    assert offsets.std(axis=0) == pytest.approx([0.03] * 3, rel=0.08)
    assert np.abs(offsets.mean(axis=0)).max() < 0.003
    errors, angles = [], []
    for k in range(3000):
        true = look_at([0.1 * k, 1.0, 1.0], [0.1 * k + 1.0, 2.0, 0.5])
        rep = s.reported_pose(true)
        assert s.reported_pose(true) is rep  # the same view: the same error
        errors.append(rep.position - true.position)
        rel = Rotation.from_quat(rep.quaternion) * Rotation.from_quat(true.quaternion).inv()
        angles.append(np.degrees(rel.magnitude()))
    assert np.std(errors, axis=0) == pytest.approx([0.02] * 3, rel=0.08)
    # |N(0, 2 deg)| has mean 2 sqrt(2 / pi)
    assert np.mean(angles) == pytest.approx(2.0 * np.sqrt(2 / np.pi), rel=0.06)


def test_relift_keeps_the_box_where_the_camera_saw_it():
    s = NoiseSampler(DetectorNoise(pose_noise=(0.05, 5.0)), 1)
    true = look_at([0.0, 0.0, 1.0], [2.0, 1.0, 0.5])
    reported = s.reported_pose(true)
    box = Box3D([2.0, 1.0, 0.5], [0.1, 0.2, 0.3])
    lifted = s.relift(box, true, reported)
    assert np.allclose(
        reported.inverse_transform(lifted.center[None]), true.inverse_transform(box.center[None])
    )
    assert np.array_equal(lifted.size, box.size)
    assert not np.allclose(lifted.center, box.center)


def test_noisy_detector_false_positives_are_on_surfaces_in_view():
    room = make_room(3, paper.CAMERA)
    det = paper.NoisyDetector(room, DetectorNoise(false_positive_rate=0.5, miss_rate=0.05), 3)
    pose = start_pose(3, room)
    frames = [det.observe(pose) for _ in range(200)]
    truth = [d.object_id for d in room.detect(pose)]
    assert truth == []  # nothing to see from here: every detection is false
    n_false = sum(len(dets) for _, dets in frames)
    assert 100 - 4 * 7.1 < n_false < 100 + 4 * 7.1  # binomial(200, 0.5)
    for reported, dets in frames:
        assert reported is pose  # no pose noise
        for d in dets:
            assert d.object_id in room.targets
            assert paper.CAMERA.in_frustum(pose, d.box.center[None])[0]
            assert np.linalg.norm(room.points - d.box.center, axis=1).min() < 0.1  # a surface


def test_noisy_trial_is_seeded():
    setting = dataclasses.replace(paper.BY_NAME["occupancy-32-pouct-noisy"], num_sims=100)
    a = paper.run_trial(setting, 4, max_steps=3)
    b = paper.run_trial(setting, 4, max_steps=3)
    for r in (a, b):
        r.pop("planning_s"), r.pop("total_s"), r.pop("sims_per_s")
    assert a == b and a["steps"] == 3 and a["false_finds"] == 0
