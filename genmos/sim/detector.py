"""SimDetector: detections from a simulated frame's segmentation and depth.

For every target label it reports, it takes the pixels of that object with a depth return (at
most ``max_range`` m away), drops depth outliers (farther than ``outlier_mads`` median absolute
deviations, and at least ``outlier_min`` m, from the median depth: a real detector's box also
catches background at the silhouette), and detects the object when ``min_pixels`` remain: the
world-frame axis-aligned box of those pixels' points, padded by ``box_pad`` (or no box in
label-only mode). A detectable object is missed with probability ``miss_rate``; each frame adds
one false detection (a random patch of the image, a random label) with probability
``false_positive_rate``. All chance comes from one generator seeded by ``seed``, so the same
frames give the same detections.

It reads ``segmentation``, ``segment_labels`` and ``targets`` from ``CameraFrame.extras``, which
the simulated robot (:class:`~genmos.sim.robot.SimRobotDriver`) fills in.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from genmos.geometry import Box3D
from genmos.plugins.interfaces import CameraFrame, Detector
from genmos.sim import render as rmath
from genmos.sim.params import SimDetectorParams, parse
from genmos.types import Detection

FALSE_POSITIVE_PATCH = 6  # half-size (px) of a false detection's image patch


class SimDetector(Detector):
    """The simulated detector; ``params`` as in :class:`~genmos.sim.params.SimDetectorParams`."""

    def __init__(self, params: dict[str, Any] | SimDetectorParams | None = None):
        self.params = parse(SimDetectorParams, params, "detector 'sim'")
        self._rng = np.random.default_rng(self.params.seed)

    def setup(self) -> None:
        self._rng = np.random.default_rng(self.params.seed)

    def detect(self, frame: CameraFrame) -> list[Detection]:
        p = self.params
        seg = frame.extras.get("segmentation")
        labels = frame.extras.get("segment_labels")
        if seg is None or labels is None or frame.depth is None:
            raise ValueError(
                "detector 'sim': the frame has no depth or no 'segmentation'/'segment_labels' extras; "
                "use it with the sim robot (robot: {plugin: sim})"
            )
        depth = np.asarray(frame.depth, dtype=np.float64)
        valid = np.isfinite(depth) & (depth > 0)
        if p.max_range is not None:
            valid &= depth <= p.max_range
        names = p.objects if p.objects is not None else list(frame.extras.get("targets", []))
        detections = []
        for name in names:
            ids = [body for body, label in labels.items() if label == name]
            mask = valid & np.isin(seg, ids) if ids else np.zeros_like(valid)
            mask = self._drop_outliers(depth, mask)
            if int(mask.sum()) < p.min_pixels:
                continue
            if p.miss_rate > 0 and self._rng.random() < p.miss_rate:
                continue
            detections.append(Detection(name, self._box(depth, frame, mask)))
        if names and p.false_positive_rate > 0 and self._rng.random() < p.false_positive_rate:
            false = self._false_detection(depth, valid, frame, names)
            if false is not None:
                detections.append(false)
        return detections

    def _drop_outliers(self, depth: np.ndarray, mask: np.ndarray) -> np.ndarray:
        if not mask.any():
            return mask
        d = depth[mask]
        median = np.median(d)
        mad = 1.4826 * np.median(np.abs(d - median))
        keep = np.abs(d - median) <= max(self.params.outlier_mads * mad, self.params.outlier_min)
        out = mask.copy()
        out[mask] = keep
        return out

    def _box(self, depth: np.ndarray, frame: CameraFrame, mask: np.ndarray) -> Box3D | None:
        if self.params.label_only:
            return None
        points = rmath.backproject(depth, frame.intrinsics, frame.pose, mask)
        return Box3D.from_points(points, pad=self.params.box_pad)

    def _false_detection(
        self, depth, valid, frame: CameraFrame, names: list[str]
    ) -> Detection | None:
        rows, cols = np.nonzero(valid)
        if rows.size == 0:
            return None
        k = int(self._rng.integers(rows.size))
        label = names[int(self._rng.integers(len(names)))]
        h = FALSE_POSITIVE_PATCH
        patch = np.zeros_like(valid)
        patch[max(rows[k] - h, 0) : rows[k] + h + 1, max(cols[k] - h, 0) : cols[k] + h + 1] = True
        return Detection(label, self._box(depth, frame, patch & valid))
