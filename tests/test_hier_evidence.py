"""The hierarchical search with a detector model from precision and recall: a detection the
global level folds counts for its Find only once the belief of record confirms it, and a frame
from the same pose is not folded in twice."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from genmos.agent import Observation
from genmos.bench.hier import config, make_lobby
from genmos.geometry import Box3D, yaw_pitch_pose
from genmos.global2d.hierarchy import HierarchicalSearch
from genmos.local3d.observation import Detection, DetectorModel

SEED = 1
START = yaw_pitch_pose([2.8, 0.45, 1.0], np.radians(90), np.radians(20))


@pytest.fixture(scope="module")
def world():
    return make_lobby(SEED)


def search(world, model: DetectorModel) -> HierarchicalSearch:
    c = config(SEED)
    return HierarchicalSearch(
        replace(c, local=replace(c.local, detector=model)), world.points, START
    )


def false_detection(world) -> Detection:
    """A cat-sized box on the floor in view of START, far from the cat."""
    centre = np.array([2.8, 1.6, 0.06])
    assert np.linalg.norm(centre - world.target) > 0.5
    return Detection("cat", Box3D(centre, [0.12, 0.12, 0.12]))


def test_mass_in_box_is_the_normalised_belief_there(world):
    hs = search(world, DetectorModel(alpha=1e8, beta=0.1))
    lo, hi = np.array([2.0, 1.0, 0.0]), np.array([2.6, 1.5, 0.5])
    coords = hs.map_grid.box_voxels(lo, hi)
    expected = hs.area_belief.normalised("cat")[tuple(coords.T)].sum()
    assert hs.area_belief.mass_in_box("cat", lo, hi) == pytest.approx(expected)
    assert hs.area_belief.mass_in_box("cat", [-9, -9, -9], [-8, -8, -8]) == 0.0


def test_papers_alpha_counts_one_false_detection_for_find(world):
    hs = search(world, DetectorModel(alpha=1e8, beta=0.1))
    hs.update(Observation(START, [false_detection(world)]))
    assert "cat" in hs._detected


def test_derived_model_wants_confirmation(world):
    hs = search(world, DetectorModel(precision=0.916, recall=0.855))
    det = false_detection(world)
    hs.update(Observation(START, [det]))
    pad = hs.map_grid.resolution
    mass = hs.area_belief.mass_in_box("cat", det.box.min - pad, det.box.max + pad)
    assert 0.01 < mass < hs.detector.find_confidence  # raised, not confirmed
    assert hs._detected == {}
    before = hs.area_belief.log3d["cat"].copy()
    hs.update(Observation(START, [det]))  # the same image again: no new evidence
    assert np.array_equal(hs.area_belief.log3d["cat"], before) and hs._detected == {}
