"""A Stay's box placed by what is still unseen (``stay_seen_weight``): the cells already in a
frame's 2D field of view count that share less in the mass the box is placed by, so of two
boxes with the same mass the one over unseen floor is chosen; the frames' fields of view are
what is kept as looked at; None (the default, bench hier's and the missions') keeps none and
takes the same actions; bad values are errors naming the field."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pydantic
import pytest
from hierarchy_helpers import START, make_search

from genmos.agent import FindAction, MoveAction, Observation, RegionRequest
from genmos.bench import floor as bench_floor
from genmos.bench.hier import config, make_lobby
from genmos.geometry import yaw_pitch_pose
from genmos.global2d.config import HierarchicalConfig
from genmos.global2d.fov2d import fan_visible, heading
from genmos.global2d.views2d import best_box_center
from genmos.local3d.config import TargetSpec


@pytest.fixture(scope="module")
def world():
    return make_lobby(1)


def two_patches(hs):
    """Robot (x, y), a flat mass of two equal patches west and east of it (each inside some
    box that holds the robot, not both in one), and the patches' cell masks."""
    xy = START.position[:2]
    centers = hs.region.centers(np.argwhere(np.ones(hs.region.shape, bool)))
    reach = hs.locals.extent / 2 - 0.3
    near_y = np.abs(centers[:, 1] - xy[1]) < 0.6
    west = near_y & (centers[:, 0] < xy[0] - reach) & (centers[:, 0] > xy[0] - reach - 0.9)
    east = near_y & (centers[:, 0] > xy[0] + reach) & (centers[:, 0] < xy[0] + reach + 0.9)
    assert west.sum() == east.sum() > 0
    mass = (west | east).astype(float)
    return xy, mass / mass.sum(), west, east


def test_of_two_boxes_with_the_same_mass_the_unseen_one_is_chosen(world):
    hs = make_search(world, stay_seen_weight=1.0)
    xy, mass, west, east = two_patches(hs)
    for seen, unseen in ((west, east), (east, west)):
        hs.looked = seen.reshape(hs.region.shape).copy()
        c = hs._box_center(xy, mass)
        lo, hi = c - hs.locals.extent / 2, c + hs.locals.extent / 2
        cells = hs.region.centers(np.argwhere(np.ones(hs.region.shape, bool)))
        inside = np.all((cells >= lo) & (cells <= hi), axis=1)
        assert inside[unseen].all() and not inside[seen].any()


@pytest.mark.parametrize("w", [0.25, 0.5, 1.0])
def test_the_box_is_the_best_for_the_mass_with_looked_cells_discounted(world, w):
    hs = make_search(world, stay_seen_weight=w)
    rng = np.random.default_rng(3)
    mass = rng.random(hs.region.search.size) * hs.region.search.ravel()
    hs.looked = rng.random(hs.region.shape) < 0.5
    xy = START.position[:2]
    want = best_box_center(
        xy,
        hs.locals.extent,
        hs.region,
        mass * (1 - w * hs.looked.ravel()),
        *hs.area,
        0.3,
    )
    assert np.allclose(hs._box_center(xy, mass), want)
    none = make_search(world)
    none.looked = hs.looked
    plain = best_box_center(xy, none.locals.extent, none.region, mass, *none.area, 0.3)
    assert np.allclose(none._box_center(xy, mass), plain)


def test_the_frames_fields_of_view_are_what_is_looked_at(world):
    hs = make_search(world, stay_seen_weight=0.5)
    cam = hs.camera
    hfov = float(np.degrees(2 * np.arctan(cam.tan_h)))
    poses = [START, yaw_pitch_pose([2.8, 0.45, 1.0], np.radians(0), np.radians(20))]
    want = np.zeros(hs.region.shape, bool)
    for pose in poses:
        hs.update(Observation(pose, []))
        want |= fan_visible(hs.region, pose.position[:2], heading(pose), hfov, cam.far, cam.near)
        assert np.array_equal(hs.looked, want)
    assert want.any() and not want.all()
    default = make_search(world)
    for pose in poses:
        default.update(Observation(pose, []))
    assert not default.looked.any()  # not kept by default


def run(world, n, keep_looked=True, **changes):
    """The first ``n`` actions of a seeded search in the lobby (frames show nothing);
    ``keep_looked=False``: nothing is kept as looked at."""
    hs = make_search(world, **changes)
    if not keep_looked:
        hs._note_looked = lambda pose: None
    hs.update(Observation(START, []))
    out = []
    for _ in range(n):
        a = hs.plan()
        out.append((type(a).__name__, getattr(a, "viewpoint", None), getattr(a, "box", None)))
        if isinstance(a, RegionRequest):
            hs.update(Observation(hs.camera_pose, [], action_id=a.action_id))
        else:
            pose = a.viewpoint if isinstance(a, MoveAction) else hs.camera_pose
            hs.update(Observation(pose, [], action_id=a.action_id))
        if isinstance(a, FindAction) and hs.done:
            break
    return out, hs


def test_the_default_takes_the_same_actions_as_a_discount_with_nothing_looked_at(world):
    base, hs = run(world, 12)
    assert hs.config.stay_seen_weight is None
    kept_empty, _ = run(world, 12, keep_looked=False, stay_seen_weight=1.0)
    assert repr(base) == repr(kept_empty)
    assert any(kind == "RegionRequest" for kind, _, _ in base)  # a Stay was placed


def test_the_default_is_no_discount_and_the_lobby_config_others_borrow_keeps_it():
    assert HierarchicalConfig(targets=(TargetSpec("cat", (0.1,) * 3),)).stay_seen_weight is None
    assert config(0).stay_seen_weight is None
    floor = bench_floor.floor_for_trial(100.0, 0)
    agent = bench_floor.make_agent("pouct", floor, 0)
    assert agent.config.stay_seen_weight == bench_floor.STAY_SEEN_WEIGHT


@pytest.mark.parametrize("bad", [0, -0.5, 1.5, float("nan"), "half"])
def test_a_bad_weight_is_an_error_naming_the_field(bad):
    with pytest.raises(pydantic.ValidationError, match="stay_seen_weight"):
        replace(config(0), stay_seen_weight=bad)
