"""The hand-back look (``handback_look``): the view a local search's raised surfaces are owed,
its configuration, and the hierarchy taking it as the search hands back."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pydantic
import pytest
from test_hierarchy import START, ScriptedPlanner, answer, make_search, step, world  # noqa: F401

from genmos.agent import MoveAction, Observation, RegionRequest
from genmos.bench import hier
from genmos.global2d.config import HandbackLook, HierarchicalConfig
from genmos.global2d.handback import handback_view, raised_voxels
from genmos.planning.pomdp import FIND, STAY


def test_raised_voxels_are_those_at_least_min_height_over_the_floor():
    z = np.array([0.05, 0.15, 0.25, 0.35, 0.95])
    assert raised_voxels(z, 0.0, 0.25).tolist() == [False, False, True, True, True]
    assert raised_voxels(z, 0.1, 0.25).tolist() == [False, False, False, True, True]


def test_handback_view_is_the_brute_force_best_over_raised_mass():
    rng = np.random.default_rng(3)
    for _ in range(50):
        n, v = int(rng.integers(5, 40)), int(rng.integers(2, 12))
        visible = rng.random((v, n)) < 0.3
        mass = rng.random(n) * (rng.random(n) < 0.7)
        raised = rng.random(n) < 0.4
        share = float(rng.uniform(0.0, 0.3)) + 1e-9
        seen = [sum(mass[j] for j in range(n) if visible[i, j] and raised[j]) for i in range(v - 1)]
        best = max(range(v - 1), key=lambda i: (seen[i], -i))
        want = best if seen[best] >= share * mass.sum() and seen[best] > 0 else None
        got = handback_view(visible, mass, raised, share)
        assert got == want
        if got is not None:
            assert np.isclose(seen[got], max(seen))


def test_handback_view_never_picks_the_current_view_nor_floor_mass():
    visible = np.array([[1, 0, 0], [0, 1, 0], [1, 1, 1]], bool)  # the last row: current pose
    mass = np.array([0.5, 0.3, 0.2])
    raised = np.array([False, True, True])
    assert handback_view(visible, mass, raised, 0.1) == 1  # 0.3 raised; view 0 sees floor only
    assert handback_view(visible, mass, raised, 0.31) is None  # 0.3 < 0.31 of the total
    assert handback_view(visible, mass, np.zeros(3, bool), 0.01) is None
    assert handback_view(visible, np.zeros(3), raised, 0.01) is None


def test_handback_view_takes_only_allowed_views():
    visible = np.array([[0, 1, 1], [0, 1, 0], [1, 1, 1]], bool)
    mass, raised = np.array([0.5, 0.3, 0.2]), np.array([False, True, True])
    assert handback_view(visible, mass, raised, 0.1) == 0
    assert handback_view(visible, mass, raised, 0.1, np.array([False, True])) == 1
    assert handback_view(visible, mass, raised, 0.1, np.array([False, False])) is None


def test_handback_view_refuses_shapes_that_disagree():
    with pytest.raises(ValueError, match="must agree"):
        handback_view(np.ones((3, 4), bool), np.ones(3), np.ones(3, bool), 0.1)
    with pytest.raises(ValueError, match="allowed"):
        handback_view(np.ones((3, 3), bool), np.ones(3), np.ones(3, bool), 0.1, np.ones(3, bool))


@pytest.mark.parametrize(
    "bad", [{"share": 0.0}, {"share": 1.5}, {"min_height": -0.1}, {"max_distance": 0.0}, {"x": 1}]
)
def test_a_bad_handback_look_is_a_clear_error(bad):
    with pytest.raises(pydantic.ValidationError) as err:
        HandbackLook(**bad)
    assert next(iter(bad)) in str(err.value)


def test_handback_look_is_off_by_default_and_in_bench_hier_only_through_its_constant():
    assert HierarchicalConfig(targets=()).handback_look is None
    assert hier.config(0).handback_look is None  # bench floor and global borrow this
    look = HandbackLook(share=0.05, min_height=0.3)
    assert hier.config(0, 0, look).handback_look == look
    assert replace(hier.config(0, 0, look), handback_look=None) == hier.config(0)


def test_the_lobby_trials_take_handback_look_from_its_constant(monkeypatch):
    made = []

    class Recording(hier.HierarchicalSearch):
        def __init__(self, cfg, *args, **kwargs):
            made.append(cfg)
            super().__init__(cfg, *args, **kwargs)

    look = HandbackLook(share=0.05)
    monkeypatch.setattr(hier, "HierarchicalSearch", Recording)
    monkeypatch.setattr(hier, "HANDBACK_LOOK", look)  # today None: the plumbing is what is tested
    out = hier.run_trial(0, max_steps=0)
    assert [c.handback_look for c in made] == [look] and out["handback_looks"] == 0


def _stay_until_the_hand_back(hs, lobby, max_steps: int):
    hs.planner = ScriptedPlanner([STAY, FIND])
    hs.update(Observation(START, []))
    request = hs.plan()
    assert isinstance(request, RegionRequest)
    answer(hs, lobby, request)
    actions = []
    for _ in range(max_steps):
        action = hs.plan()
        actions.append(action)
        if action.action_id.startswith("g"):
            return actions
        step(hs, lobby, action)
    raise AssertionError("the local search did not hand back")


def test_the_hierarchy_takes_the_handback_look_at_the_raised_surface_then_plans_globally(world):  # noqa: F811
    from genmos.local3d.config import TargetSpec

    look = HandbackLook(share=1e-6, min_height=0.25)
    hs = make_search(
        world,
        local_max_steps=2,
        handback_look=look,
        targets=(TargetSpec("cat", (0.1,) * 3, "support"),),
    )
    actions = _stay_until_the_hand_back(hs, world, 4)
    handback = actions[-1]
    assert isinstance(handback, MoveAction) and handback.action_id.endswith("handback")
    assert hs.active is None and hs.handback_looks == 1
    # the view chosen is, of the ended search's views, the one seeing the most raised mass
    agent = next(iter(hs.locals.agents.values()))
    mass = agent.octree_beliefs["cat"].dense(agent.level).ravel()
    side = agent.grid.side(agent.level)
    z = agent.grid.center(np.argwhere(np.ones((side,) * 3, bool)), agent.level)[:, 2]
    raised = raised_voxels(z, agent.grid.lo[2], 0.25)
    seen = agent.views.visible[:-1].astype(float) @ np.where(raised, mass, 0.0)
    assert np.allclose(
        handback.viewpoint.position, agent.views.poses[int(np.argmax(seen))].position
    )
    # its frame folds into the record at the global level, then the global planner plans
    before = hs.area_belief.normalised("cat").copy()
    step(hs, world, handback)
    assert not np.allclose(before, hs.area_belief.normalised("cat"))
    hs.planner = ScriptedPlanner([FIND])
    assert hs.plan().action_id.endswith("find")


def test_a_handback_look_is_taken_only_within_max_distance(world):  # noqa: F811
    from genmos.local3d.config import TargetSpec

    for far in (1e-3, 0.5):
        look = HandbackLook(share=1e-6, min_height=0.25, max_distance=far)
        hs = make_search(
            world,
            local_max_steps=2,
            handback_look=look,
            targets=(TargetSpec("cat", (0.1,) * 3, "support"),),
        )
        action = _stay_until_the_hand_back(hs, world, 4)[-1]
        # the robot's own node's views (a turn in place) are within any distance
        assert action.action_id.endswith("handback")
        assert np.linalg.norm(action.viewpoint.position - hs.camera_pose.position) <= far


def test_without_handback_look_the_search_hands_back_to_the_global_planner(world):  # noqa: F811
    from genmos.local3d.config import TargetSpec

    hs = make_search(world, local_max_steps=2, targets=(TargetSpec("cat", (0.1,) * 3, "support"),))
    actions = _stay_until_the_hand_back(hs, world, 4)
    assert not actions[-1].action_id.endswith("handback") and hs.handback_looks == 0
