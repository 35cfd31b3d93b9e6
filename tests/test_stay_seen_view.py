"""What ``stay_seen_weight`` counts as looked at (``stay_seen_view``): ``fan``, the default,
whole cells in a frame's 2D field of view, which marks the floor under the lobby's couch as
looked at from a pose that cannot see it (its Stay mass goes to 0 though no frame saw where the
cat lies); ``voxels``, per cell the share of its column's belief mass in map voxels a frame's 3D
visible volume held, so that cell keeps what was not seen; bad values name the field."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pydantic
import pytest
from hierarchy_helpers import make_search

from genmos.agent import Observation
from genmos.bench.hier import CAMERA, config, make_lobby
from genmos.geometry import yaw_pitch_pose
from genmos.local3d.config import TargetSpec

SUPPORT = (TargetSpec("cat", (0.1,) * 3, "support"),)
UNDER_COUCH = np.array([1.6, 3.9, 0.051])  # the cat's centre on the floor under the seat
# in front of the couch, 1 m up, facing it, 20 deg down: the seat hides the floor under it
POSE = yaw_pitch_pose([1.6, 2.8, 1.0], np.radians(90), np.radians(20))


@pytest.fixture(scope="module")
def world():
    return make_lobby(1)


def after_one_frame(world, view):
    hs = make_search(world, stay_seen_weight=1.0, stay_seen_view=view, targets=SUPPORT)
    hs.update(Observation(POSE, []))
    cell, _ = hs.region.cell_of(UNDER_COUCH[None, :2])
    return hs, int(np.ravel_multi_index(tuple(cell[0]), hs.region.shape))


def test_the_pose_cannot_see_under_the_couch(world):
    assert not CAMERA.sees(POSE, world.grid, world.occupancy, UNDER_COUCH[None])[0]


def test_the_fan_marks_the_floor_under_the_couch_looked_at_though_no_frame_saw_it(world):
    hs, cell = after_one_frame(world, "fan")
    mass = hs._unfound_mass()
    assert mass[cell] > 0 and hs.looked.ravel()[cell]
    assert hs._stay_mass(mass)[cell] == 0.0  # the defect the voxels view removes


def test_voxels_count_the_share_of_the_column_mass_the_frame_saw(world):
    hs, cell = after_one_frame(world, "voxels")
    # brute force: the cell's column voxels, their belief, which of them the frame's volume held
    seen = hs.map_occ.visible_volume(hs.camera, POSE, surface=True).coords
    seen = {tuple(int(v) for v in c) for c in seen}
    p = hs.area_belief.normalised("cat")
    column = np.argwhere(hs.columns.voxel_cell == cell)
    total = sum(p[tuple(v)] for v in column)
    held = sum(p[tuple(v)] for v in column if tuple(int(x) for x in v) in seen)
    share = hs.seen_share()
    assert share[cell] == pytest.approx(held / total, rel=1e-9, abs=1e-12)
    assert 0.0 < share[cell] < 0.2  # the seat top was seen, the floor under it not
    mass = hs._unfound_mass()
    assert hs._stay_mass(mass)[cell] == pytest.approx(mass[cell] * (1 - share[cell]))
    assert hs.seen_voxels.sum() == len(seen)
    assert ((share >= 0) & (share <= 1)).all() and share.max() > share[cell]


def test_the_default_is_the_fan_and_voxels_are_kept_only_when_they_count(world):
    assert config(0).stay_seen_view == "fan"
    hs = make_search(world, stay_seen_view="voxels")  # no weight: nothing discounted or kept
    hs.update(Observation(POSE, []))
    assert not hs.seen_voxels.any()
    mass = hs._unfound_mass()
    assert np.array_equal(hs._stay_mass(mass), mass)


@pytest.mark.parametrize("bad", ["3d", "", 1, None])
def test_a_bad_view_is_an_error_naming_the_field(bad):
    with pytest.raises(pydantic.ValidationError, match="stay_seen_view"):
        replace(config(0), stay_seen_view=bad)
