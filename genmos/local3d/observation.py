"""Detections and the octree-belief update from one camera frame.

The paper's observation model: within the visible volume V every voxel is labelled with an
object, FREE (free space or obstacle), or UNKNOWN (occluded, hence not in V). For target i,
``Val(v) *= alpha`` where v is labelled i and ``Val(v) *= beta`` where v is labelled FREE;
UNKNOWN voxels keep their value; a voxel seen only at a grazing angle gets
``beta ** grazing`` (see :class:`DetectorModel`). A volume of fractional line of sight (a share
f of each voxel's sub-rays clear) makes a FREE voxel's factor ``1 - f * (1 - beta)``
(:func:`free_share_factors`). A detection with a 3D box labels the voxels of
V overlapping the box (the paper's rule: a voxel nobody saw is UNKNOWN, whatever the box says;
``DetectorModel.box_labels = "whole-box"`` labels the whole box, hidden voxels included); a
label-only detection labels all of V; no detection leaves all of V FREE for that target. One
visible volume serves every target.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from genmos.geometry import Box3D, Pose
from genmos.local3d import morton
from genmos.local3d.camera import VisibleVolume
from genmos.local3d.octree import unique_sorted
from genmos.local3d.octree_belief import OctreeBelief
from genmos.sections import FieldProblem, Section
from genmos.types import Detection, UpdateReport

BOX_LABELS = ("visible", "whole-box")  # DetectorModel.box_labels


class DetectorModel(Section):
    """Detector quality: ``alpha`` scales voxels labelled the object, ``beta`` free ones.

    Either ``alpha`` and ``beta`` are given (the paper's two numbers), or they are derived from
    the detector's measured ``precision`` and ``recall``. The derivation: in one frame a target
    in view is detected with probability r (the recall), and, independently, false detections
    come at f a frame, each labelling the n_B voxels of its box at a place uniform over the
    |V| voxels in view. A precision p measured on frames that show the target (as the YOLO
    plugin's held-out renders do) is p = r / (r + f), so f = r (1 - p) / p. For the hypothesis
    "the target is in voxel v", against "it is not":

    - v labelled: r / q, with q = f n_B / |V| the chance a false box covers v, so
      ``alpha = r / q = p / (1 - p) * |V| / n_B``, per frame (:meth:`alpha_for`; the field
      ``alpha`` is its value for a label-only detection, n_B = |V|);
    - v seen and not labelled: (1 - r) / (1 - q), which is ``beta = 1 - r`` (q << 1);
    - v not seen: 1 (the reference every factor is relative to).

    One detection then moves the odds of its box by ``alpha`` and no more, so a Find needs
    the belief's confirmation: with precision and recall set, a detection counts for Find only
    once the target's belief within its box (grown by a voxel) holds ``find_confidence``, which
    a single false positive does not give unless the belief already pointed there, and a frame
    taken again from the same pose (a Find's own frame) is not folded in again (a real
    detector repeats its errors on the same image).
    """

    alpha: float = Field(1e7, gt=0, description="belief factor for voxels labelled the object")
    beta: float = Field(0.1, gt=0, description="belief factor for voxels seen free")
    precision: float | None = Field(
        None,
        gt=0,
        lt=1,
        description="the detector's measured precision: with recall, alpha and beta are "
        "derived from it (see DetectorModel) and a Find needs find_confidence",
    )
    recall: float | None = Field(
        None, gt=0, lt=1, description="the detector's measured recall (with precision)"
    )
    find_confidence: float = Field(
        0.999,
        gt=0,
        lt=1,
        description="with precision and recall: a detection counts for Find once the target's "
        "belief within its box holds this much",
    )
    # A voxel seen only at a grazing angle (an object on a surface seen past the surface's
    # edge, see genmos.local3d.visibility._clear) is labelled FREE with ``beta ** grazing``:
    # 1 trusts it like any other, 0 ignores it. The map's voxels are coarser than the detector:
    # at such angles the voxel's centre is in sight while the object in it may be hidden.
    # Measured: 0.5 fixed one occupancy-32 trial yet slowed the search on the whole bench
    # (44.3 s against 39.7 s) and cut `bench hier` to 65% from 85% (200 local simulations):
    # 1 stays the default. The local 3D search's option; the 2D fold-back uses plain beta.
    grazing: float = Field(
        1.0,
        ge=0,
        le=1,
        description="a voxel seen only at a grazing angle is labelled free with beta ** grazing",
    )
    # Which voxels a box labels: "visible" (the box's voxels in V, the paper's rule) or
    # "whole-box" (every voxel of the box, seen or not).
    box_labels: Literal["visible", "whole-box"] = Field(
        "visible",
        description="which voxels a detection's box labels: visible (those in view, the "
        "paper's rule) or whole-box (all of them, seen or not)",
    )

    @model_validator(mode="before")
    @classmethod
    def _derive(cls, data: Any) -> Any:
        if not isinstance(data, dict) or (
            data.get("precision") is None and data.get("recall") is None
        ):
            return data
        for given, other in (("precision", "recall"), ("recall", "precision")):
            if data.get(given) is not None and data.get(other) is None:
                raise FieldProblem(
                    (other,), f"{given} is given: give {other} too (both derive alpha and beta)"
                )
        p, r = data["precision"], data["recall"]
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in (p, r)):
            return data  # the fields' own checks say what is wrong
        if not (0 < p < 1 and 0 < r < 1):
            return data
        derived = {"alpha": p / (1 - p), "beta": 1 - r}
        for name, value in derived.items():
            given = data.get(name)
            # a dump of a derived model gives them back unchanged: that is no conflict
            if given is not None and not (
                isinstance(given, int | float) and math.isclose(given, value, rel_tol=1e-9)
            ):
                raise FieldProblem(
                    (name,),
                    f"{name} is derived from precision and recall ({value:.6g}): give either "
                    "alpha and beta or precision and recall, not both",
                )
        return {**data, **derived}

    @property
    def derived(self) -> bool:
        """Whether alpha and beta come from precision and recall (and Find needs confidence)."""
        return self.precision is not None

    def alpha_for(self, labelled: int, visible: int) -> float:
        """The factor of ``labelled`` voxels of a frame that sees ``visible`` voxels: ``alpha``,
        or, derived, ``p / (1 - p) * visible / labelled`` (see the class docstring)."""
        if not self.derived or labelled <= 0:
            return self.alpha
        return self.alpha * max(visible, labelled) / labelled


UNCHANGED = DetectorModel(alpha=1.0, beta=1.0)  # folds a frame in without changing a belief


def same_pose(a: Pose, b: Pose, tol_m: float = 1e-3, tol_rad: float = 1e-3) -> bool:
    """Whether two camera poses are one (within a millimetre and a milliradian): a frame from
    the pose of the last is the same image to a real detector, not new evidence."""
    if np.linalg.norm(a.position - b.position) > tol_m:
        return False
    return 2 * np.arccos(min(abs(float(np.dot(a.quaternion, b.quaternion))), 1.0)) <= tol_rad


def box_codes(volume: VisibleVolume, box: Box3D) -> np.ndarray:
    """Sorted Morton codes (at the volume's level) of the grid's voxels overlapping ``box``."""
    coords = volume.grid.box_voxels(box.min, box.max, volume.level)
    return unique_sorted(morton.encode_xyz(coords))


def labelled_codes(
    volume: VisibleVolume, detection: Detection, box_labels: str = "visible"
) -> np.ndarray:
    """Sorted Morton codes (at the volume's level) of the voxels a detection labels: all of V
    for a label-only detection, else the box's voxels in V (``"whole-box"``: all of them)."""
    if detection.box is None:
        return volume.codes
    codes = box_codes(volume, detection.box)
    if box_labels == "whole-box":
        return codes
    seen = volume.codes
    if codes.size == 0 or seen.size == 0:
        return codes[:0]
    return codes[seen[np.minimum(np.searchsorted(seen, codes), seen.size - 1)] == codes]


def free_share_factors(
    factors: np.ndarray, codes: np.ndarray, volume: VisibleVolume, model: DetectorModel
) -> None:
    """The no-detection factor of a fractional line of sight (#18), in place over ``factors``
    (one per code of ``codes``, which hold the volume's): a voxel of which a share f of the
    sub-rays is clear is FREE with ``1 - f * (1 - beta)`` (the chance a target there is seen,
    f times the recall, is what a miss rules out), raised to ``grazing`` where it was seen only
    at a grazing angle. Labelled voxels are set after this, with alpha as before."""
    at = np.searchsorted(codes, volume.codes)
    share = volume.fraction_by_code
    free = np.where(share >= 1.0, model.beta, 1.0 - share * (1.0 - model.beta))
    if volume.grazing is not None and model.grazing != 1.0:
        free[np.isin(volume.codes, volume.grazing_codes)] **= model.grazing
    factors[at] = free


def update_beliefs(
    beliefs: Mapping[str, OctreeBelief],
    volume: VisibleVolume,
    detections: Sequence[Detection],
    model: DetectorModel,
) -> UpdateReport:
    """Update every target's belief from one frame's visible volume and detections."""
    report = UpdateReport(visible=len(volume))
    per_target: dict[str, list[np.ndarray]] = {oid: [] for oid in beliefs}
    grazing = volume.grazing_codes
    for det in detections:
        if det.object_id not in beliefs:
            report.ignored.append(
                (det, f"object_id {det.object_id!r} is not a target of this search")
            )
            continue
        if det.box is not None and box_codes(volume, det.box).size == 0:
            report.ignored.append((det, "its box lies outside the search region's octree"))
            continue
        # beyond the depth range nothing is seen: its box's voxels, seen or not, are labelled
        codes = (
            box_codes(volume, det.box)
            if det.beyond_depth and det.box is not None
            else labelled_codes(volume, det, model.box_labels)
        )
        if codes.size == 0:
            report.ignored.append((det, "its box is not in view (no voxel of it was seen)"))
            continue
        per_target[det.object_id].append(codes)
    for oid, belief in beliefs.items():
        labelled = (
            unique_sorted(np.concatenate(per_target[oid])) if per_target[oid] else volume.codes[:0]
        )
        report.labelled[oid] = int(labelled.size)
        codes = (
            unique_sorted(np.concatenate([volume.codes, labelled]))
            if labelled.size
            else volume.codes
        )
        if codes.size == 0:
            continue
        factors = np.full(codes.size, model.beta)
        if grazing.size and model.grazing != 1.0:
            factors[np.searchsorted(codes, grazing)] = model.beta**model.grazing
        if volume.fraction is not None:
            free_share_factors(factors, codes, volume, model)
        factors[np.searchsorted(codes, labelled)] = model.alpha_for(
            labelled.size, volume.codes.size
        )
        belief.update_codes(volume.level, codes, factors)
    return report
