"""DetectorNoise: how a real detector and a real robot's localisation err, for simulated trials.

A simulated detector is truthful; a real one misses targets, sees targets where there are none,
puts its boxes a little off, and lifts them to 3D with a camera pose the robot only estimates.
:class:`DetectorNoise` names these four errors and :class:`NoiseSampler` draws them:

- ``miss_rate``: the chance that a detectable target is missed (per target, per frame; the
  detector that knows what is detectable draws it, e.g. the bench room's);
- ``false_positive_rate``: the chance per frame of one false detection (where and with which
  label is the caller's draw, through :meth:`NoiseSampler.choice`);
- ``box_jitter_m``: the standard deviation, per axis, of the error of a box's centre (m);
- ``pose_noise``: (standard deviation of the position error per axis in m, of the rotation
  error in degrees): the camera pose the robot reports is the true one moved by a random rigid
  transform (a rotation about a uniformly random axis by a normal angle). The error is drawn
  once per view: frames taken again from the same place carry the same error, as a localiser's
  drift does. A detection is lifted to 3D with the reported pose (:meth:`NoiseSampler.relift`),
  so its box moves with the pose error.

Every source has its own generator, seeded from ``(seed, source)``: switching one on changes
none of the others' draws, and the same seed gives the same errors.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from genmos.geometry import Box3D, Pose

_SOURCES = {"false": 2, "jitter": 3, "pose": 4}


@dataclass(frozen=True)
class DetectorNoise:
    """The four errors (see the module docstring); all zero is a truthful detector."""

    false_positive_rate: float = 0.0
    miss_rate: float = 0.0
    box_jitter_m: float = 0.0
    pose_noise: tuple[float, float] = (0.0, 0.0)  # (m per axis, degrees)

    def __post_init__(self):
        for name in ("false_positive_rate", "miss_rate"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name}: expected a probability from 0 to 1, got {v!r}")
        if not self.box_jitter_m >= 0:
            raise ValueError(f"box_jitter_m: expected >= 0 m, got {self.box_jitter_m!r}")
        if len(self.pose_noise) != 2 or not all(x >= 0 for x in self.pose_noise):
            raise ValueError(
                f"pose_noise: expected (metres >= 0, degrees >= 0), got {self.pose_noise!r}"
            )

    @property
    def recall(self) -> float:
        """The share of detectable targets detected."""
        return 1.0 - self.miss_rate

    def precision(self, targets_in_view: float = 1.0) -> float:
        """The share of detections that are true, on frames that show ``targets_in_view``
        detectable targets: ``recall * k / (recall * k + false_positive_rate)``."""
        tp = self.recall * targets_in_view
        return 1.0 if tp + self.false_positive_rate == 0 else tp / (tp + self.false_positive_rate)


def parse_pose_noise(text: str) -> tuple[float, float]:
    """``"2,2"`` (cm, degrees) as (m, degrees); a clear error for anything else."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        cm, deg = (float(p) for p in parts)
    except ValueError:
        raise ValueError(
            f"--pose-noise: expected CM,DEGREES (e.g. 2,2: 2 cm and 2 degrees), got {text!r}"
        ) from None
    if not (np.isfinite(cm) and np.isfinite(deg)) or cm < 0 or deg < 0:
        raise ValueError(f"--pose-noise: expected two numbers >= 0 (cm, degrees), got {text!r}")
    return cm / 100.0, deg


class NoiseSampler:
    """Draws a :class:`DetectorNoise`'s errors, one generator per source, seeded by ``seed``."""

    def __init__(self, noise: DetectorNoise, seed: int):
        self.noise = noise
        self._rng = {k: np.random.default_rng([int(seed), v]) for k, v in _SOURCES.items()}
        self._view: tuple[bytes, Pose] | None = None

    def false_positive(self) -> bool:
        """Whether this frame holds a false detection."""
        p = self.noise.false_positive_rate
        return p > 0 and self._rng["false"].random() < p

    def choice(self, n: int, k: int | None = None) -> int | np.ndarray:
        """A uniform index below ``n`` (or ``k`` distinct ones, at most ``n``) from the false
        detections' generator: where a false detection is, and its label."""
        if k is None:
            return int(self._rng["false"].integers(n))
        return self._rng["false"].choice(n, size=min(k, n), replace=False)

    def jitter(self, box: Box3D) -> Box3D:
        """``box`` with its centre moved by the box jitter."""
        sd = self.noise.box_jitter_m
        if sd <= 0:
            return box
        return Box3D(np.asarray(box.center) + self._rng["jitter"].normal(0.0, sd, 3), box.size)

    def reported_pose(self, true_pose: Pose) -> Pose:
        """The pose the robot reports at ``true_pose`` (the same for frames from one view)."""
        sd_m, sd_deg = self.noise.pose_noise
        if sd_m <= 0 and sd_deg <= 0:
            return true_pose
        key = np.asarray(true_pose.as_list()).tobytes()
        if self._view is not None and self._view[0] == key:
            return self._view[1]
        rng = self._rng["pose"]
        axis = rng.normal(size=3)
        axis /= max(np.linalg.norm(axis), 1e-12)
        turn = Rotation.from_rotvec(axis * np.radians(rng.normal(0.0, sd_deg)))
        rotation = turn * Rotation.from_quat(true_pose.quaternion)
        reported = Pose(true_pose.position + rng.normal(0.0, sd_m, 3), rotation.as_quat())
        self._view = (key, reported)
        return reported

    @staticmethod
    def relift(box: Box3D, true_pose: Pose, reported: Pose) -> Box3D:
        """A box seen from ``true_pose`` as the robot lifts it with ``reported``: its centre in
        the camera frame is put back into the world with the reported pose (size kept)."""
        if reported is true_pose:
            return box
        local = true_pose.inverse_transform(np.asarray(box.center)[None])
        return Box3D(reported.transform(local)[0], box.size)
