"""A Stay not tied to the robot's position (``stay_reach``): the box is the one of most Stay
mass among those the robot can enter within that path length along the floor, and if it does
not hold the robot the robot first moves into it (a free reachable cell at least BOX_MARGIN
inside its edges), the local search following at the next plan; a failed move falls back to
today's Stay at the robot, once. None (the default, bench hier's) takes today's actions; bad
values are errors naming the field."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pydantic
import pytest
from hierarchy_helpers import START, ScriptedPlanner, make_search

from genmos.agent import FindAction, MoveAction, Observation, RegionRequest
from genmos.bench import hier
from genmos.bench.hier import config, make_lobby
from genmos.global2d import hierarchy
from genmos.global2d.graph2d import floor_distances
from genmos.global2d.handover import BOX_MARGIN
from genmos.global2d.views2d import BoxMass, local_box_center
from genmos.planning.pomdp import STAY

REACH = 3.0


@pytest.fixture(scope="module")
def world():
    return make_lobby(1)


def cells_xy(hs) -> np.ndarray:
    return hs.region.centers(np.argwhere(np.ones(hs.region.shape, bool)))


def two_patches(hs):
    """A flat mass of two patches: a light one the robot's boxes hold (just north of it) and
    a heavier one north of every box that holds the robot (whose centres are at most
    extent / 2 - BOX_MARGIN from it)."""
    xy = START.position[:2]
    c = cells_xy(hs)
    near = (np.abs(c[:, 0] - xy[0]) < 0.5) & (np.abs(c[:, 1] - 1.2) < 0.3)
    far = (np.abs(c[:, 0] - 2.5) < 0.5) & (c[:, 1] > 4.0)
    reach_y = xy[1] + hs.locals.extent / 2 - BOX_MARGIN + hs.locals.extent / 2
    assert near.any() and far.any() and c[far, 1].min() > reach_y
    mass = 1.0 * near + 2.0 * far
    return mass / mass.sum(), near, far


def inside(hs, center, xy, margin=0.0) -> np.ndarray:
    half = hs.locals.extent / 2 - margin
    return np.all(np.abs(np.asarray(xy).reshape(-1, 2) - center) <= half + 1e-9, axis=1)


def scripted(world, mass, **changes):
    """A lobby search whose global planner always Stays and whose Stay mass is ``mass``."""
    hs = make_search(world, **changes)
    hs.update(Observation(START, []))
    hs.planner = ScriptedPlanner([STAY] * 10)
    hs._unfound_mass = lambda: mass
    return hs


def test_of_two_boxes_the_one_with_more_mass_beyond_the_robots_boxes_is_chosen(world):
    hs = scripted(world, None, stay_reach=REACH)
    mass, near, far = two_patches(hs)
    hs._unfound_mass = lambda: mass
    c = cells_xy(hs)
    today = hs._box_center(START.position[:2])
    assert inside(hs, today, c[near]).all() and not inside(hs, today, c[far]).any()
    move = hs.plan()
    assert isinstance(move, MoveAction) and move.action_id.endswith("-reach")
    center = hs._pending_stay
    assert inside(hs, center, c[far]).all()  # the heavier patch's box
    assert not inside(hs, center, START.position[:2], BOX_MARGIN)[0]
    assert hs.reach_moves == 1 and hs.local_visits == []  # no local search yet
    hs.update(Observation(move.viewpoint, [], action_id=move.action_id))
    request = hs.plan()
    assert isinstance(request, RegionRequest)
    assert np.allclose(request.box.center[:2], hs.locals.box(center).center[:2])
    assert hs._pending_stay is None and len(hs.local_visits) == 1


def test_out_of_reach_the_stay_is_todays_at_the_robot(world):
    hs = scripted(world, None, stay_reach=0.3)
    mass, _, _ = two_patches(hs)
    hs._unfound_mass = lambda: mass
    request = hs.plan()
    assert isinstance(request, RegionRequest) and hs.reach_moves == 0
    want = hs.locals.box(hs._box_center(START.position[:2])).center
    assert np.allclose(request.box.center, want)


def brute_reach_best(hs, mass, dist, reach):
    """The most mass held by a box (centred over a cell, shifted inside the area) that has a
    cell at path length <= reach at least BOX_MARGIN inside its edges: every box, every cell."""
    c = cells_xy(hs)
    flat_dist = dist.ravel()
    best = -1.0
    for center in local_box_center(c, hs.locals.extent, *hs.area):
        inner = inside(hs, center, c, BOX_MARGIN)
        if inner.any() and flat_dist[inner].min() <= reach:
            best = max(best, float(mass[inside(hs, center, c)].sum()))
    return best


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_box_is_the_best_in_reach_and_the_move_pose_is_a_free_reachable_cell_in_it(world, seed):
    rng = np.random.default_rng(seed)
    hs = make_search(world, stay_reach=1.5)
    mass = rng.random(hs.region.search.size) ** 4 * hs.region.search.ravel()
    hs._unfound_mass = lambda: mass  # the mass the entry pose faces, too
    here = START.position[:2]
    dist = hs._robot_distances()
    far = hs._reach_box(here, dist, mass)
    box_mass = BoxMass(hs.region, mass, hs.locals.extent)
    today = float(box_mass.held(hs._box_center(here, mass, box_mass))[0])
    best = brute_reach_best(hs, mass, dist, 1.5)
    if far is None:  # today's box is as good as any in reach
        assert best <= today + 1e-9
        return
    assert np.isclose(float(box_mass.held(far.center)[0]), best) and best > today
    pose = hs._entry_pose(far, hs._stay_mass(mass))
    cell, ok = hs.region.cell_of(pose.position[None])
    assert ok[0] and tuple(cell[0]) == far.entry and hs.region.reachable[far.entry]
    assert inside(hs, far.center, pose.position[:2], BOX_MARGIN)[0]
    assert far.length <= 1.5 and np.isclose(far.length, dist[far.entry])
    src, _ = hs.region.cell_of(hs._floor_anchor()[None])
    assert np.isclose(
        floor_distances(hs.region, src)[0].reshape(hs.region.shape)[far.entry], far.length
    )
    # it faces the box's mass: the centroid of the mass in the box is ahead
    cells = inside(hs, far.center, cells_xy(hs))
    to = (mass * cells) @ cells_xy(hs) / (mass * cells).sum() - pose.position[:2]
    fwd = pose.rotation[:2, 2]
    assert fwd @ to / np.linalg.norm(fwd) / np.linalg.norm(to) > 0.999


def test_a_failed_move_falls_back_to_todays_stay_at_the_robot_once(world):
    hs = scripted(world, None, stay_reach=REACH)
    mass, _, _ = two_patches(hs)
    hs._unfound_mass = lambda: mass
    move = hs.plan()
    assert isinstance(move, MoveAction)
    hs.update(Observation(START, [], action_id=move.action_id))  # the robot did not move
    request = hs.plan()
    assert isinstance(request, RegionRequest) and hs.reach_moves == 1
    want = hs.locals.box(hs._box_center(START.position[:2])).center
    assert np.allclose(request.box.center, want) and hs._pending_stay is None


def run(world, n, **changes):
    """The first ``n`` actions of a seeded lobby search (frames show nothing), both planners
    on 100 simulations (fast; the actions compared are those of one configuration)."""
    base = config(1)
    fast = {
        "planner": base.planner.model_copy(update={"num_sims": 100}),
        "local": replace(
            base.local, planner=base.local.planner.model_copy(update={"num_sims": 100})
        ),
    }
    hs = make_search(world, **fast, **changes)
    hs.update(Observation(START, []))
    out = []
    for _ in range(n):
        a = hs.plan()
        out.append((a.action_id, getattr(a, "viewpoint", None), getattr(a, "box", None)))
        pose = a.viewpoint if isinstance(a, MoveAction) else hs.camera_pose
        hs.update(Observation(pose, [], action_id=a.action_id))
        if isinstance(a, FindAction) and hs.done:
            break
    return out, hs


def test_the_default_takes_todays_actions_and_the_key_changes_them(world, monkeypatch):
    base, hs = run(world, 10)
    assert hs.config.stay_reach is None and config(0).stay_reach is None
    assert any(a.endswith("-stay") for a, _, _ in base)  # a Stay was placed
    reaching, hr = run(world, 10, stay_reach=2.0)
    assert hr.reach_moves > 0 and repr(reaching) != repr(base)
    monkeypatch.setattr(hierarchy, "reach_box_center", lambda *a, **k: None)
    nothing_in_reach, hn = run(world, 10, stay_reach=2.0)
    assert repr(nothing_in_reach) == repr(base) and hn.reach_moves == 0


def test_the_lobby_trials_take_stay_reach_and_the_seen_weight_from_their_constants(monkeypatch):
    made = []

    class Recording(hier.HierarchicalSearch):
        def __init__(self, cfg, *args, **kwargs):
            made.append(cfg)
            super().__init__(cfg, *args, **kwargs)

    # the benches that borrow the lobby's configuration (floor, global) keep the defaults
    assert config(0).stay_reach is None and config(0).stay_seen_weight is None
    monkeypatch.setattr(hier, "HierarchicalSearch", Recording)
    monkeypatch.setattr(hier, "STAY_REACH", 1.5)
    monkeypatch.setattr(hier, "STAY_SEEN_WEIGHT", 0.5)
    out = hier.run_trial(0, max_steps=0)
    assert [(c.stay_reach, c.stay_seen_weight) for c in made] == [(1.5, 0.5)]
    assert out["reach_moves"] == 0


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), "far"])
def test_a_bad_reach_is_an_error_naming_the_field(bad):
    with pytest.raises(pydantic.ValidationError, match="stay_reach"):
        replace(config(0), stay_reach=bad)
