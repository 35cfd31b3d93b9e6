"""A global move to the pose of the last folded frame (#18, lobby_yolo seed 13): with a derived
detector model the same image is not folded twice, so such a look can never confirm a
detection, and the global planner's choice of it became a search stuck in place for 143
steps. The hierarchy searches there locally instead."""

from __future__ import annotations

from hierarchy_helpers import START, ScriptedPlanner, make_search
from test_hierarchy import world  # noqa: F401

from genmos.agent import MoveAction, Observation, RegionRequest
from genmos.local3d.observation import DetectorModel
from genmos.planning.pomdp import Move


def look_again_here(ctx):
    """A Move to the current view's node, looking the current view's way."""
    ctx.stats["look_view"] = ctx.current_view
    return Move(int(ctx.views.node_of[ctx.current_view]))


def test_a_look_again_from_the_last_frames_pose_becomes_a_local_search(world):  # noqa: F811
    hs = make_search(world)
    hs.detector = DetectorModel(precision=0.94, recall=0.82)
    hs.planner = ScriptedPlanner([look_again_here])
    hs.update(Observation(START, world.detect(START)))
    assert isinstance(hs.plan(), RegionRequest)  # not the same image again


def test_with_the_papers_model_the_look_again_is_kept(world):  # noqa: F811
    hs = make_search(world)  # alpha/beta given: a frame from the same pose counts again
    assert not hs.detector.derived
    hs.planner = ScriptedPlanner([look_again_here])
    hs.update(Observation(START, world.detect(START)))
    action = hs.plan()
    assert isinstance(action, MoveAction) and action.action_id.startswith("g")
