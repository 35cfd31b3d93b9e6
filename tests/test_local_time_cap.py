"""A local search's time cap per Stay (``local_max_s``): it ends at its first plan once it has
spent the cap (robot time, planning, updates since it was made or resumed), not before; None
(the default) or a cap no search reaches takes the same actions; bad values name the field."""

from __future__ import annotations

import pydantic
import pytest
from hierarchy_helpers import START, ScriptedPlanner, answer, make_search

from genmos.agent import FindAction, MoveAction, Observation
from genmos.bench.hier import make_lobby
from genmos.global2d.config import HierarchicalConfig
from genmos.local3d.config import TargetSpec
from genmos.planning.pomdp import FIND, STAY

STEP_S = 10.0  # each local step's robot time, far above its planning


@pytest.fixture(scope="module")
def world():
    return make_lobby(1)


def run_local(world, cap, max_steps=8):
    """The local search's actions and, before each of its plans, the seconds it had spent;
    every step reports STEP_S of robot time and sees nothing (the cat is not in the lobby's
    view from any of them: detections are dropped)."""
    hs = make_search(world, local_max_steps=max_steps, local_max_s=cap)
    hs.planner = ScriptedPlanner([STAY, FIND])
    hs.update(Observation(START, []))
    answer(hs, world, hs.plan())
    actions, spent = [], []
    for _ in range(max_steps + 1):
        before = hs.locals.spent_s()
        action = hs.plan()
        if hs.active is None:
            assert isinstance(action, FindAction) and action.action_id.startswith("g")
            return actions, spent, before
        actions.append((action.action_id, getattr(action, "viewpoint", None)))
        spent.append(before)
        pose = action.viewpoint if isinstance(action, MoveAction) else hs.camera_pose
        hs.update(Observation(pose, [], action_id=action.action_id, elapsed_s=STEP_S))
    raise AssertionError("the local search never handed back")


def test_a_time_cap_ends_the_local_search_at_the_cap_exactly(world):
    cap = 3.5 * STEP_S
    actions, spent, at_end = run_local(world, cap)
    # every plan it made came before the cap; the hand-back came at the first plan past it
    assert all(s < cap for s in spent)
    assert at_end >= cap
    assert len(actions) == 4  # 3 steps: 30 s and their planning; the 4th passes 35 s
    assert at_end < cap + STEP_S + 5.0  # at the first plan past it, not a step later


def test_no_cap_and_an_unreached_cap_take_the_same_actions(world):
    free, _, _ = run_local(world, None, max_steps=5)
    high, _, _ = run_local(world, 1e9, max_steps=5)
    assert len(free) == 5 and free == high


def test_the_default_is_no_cap_and_the_bench_hier_config_keeps_it():
    from genmos.bench.hier import config

    assert HierarchicalConfig(targets=(TargetSpec("cat", (0.1,) * 3),)).local_max_s is None
    assert config(0).local_max_s is None


@pytest.mark.parametrize("bad", [0, -5.0, float("nan"), "soon"])
def test_a_bad_cap_is_an_error_naming_the_field(bad):
    with pytest.raises(pydantic.ValidationError, match="local_max_s"):
        HierarchicalConfig(targets=(TargetSpec("cat", (0.1,) * 3),), local_max_s=bad)
