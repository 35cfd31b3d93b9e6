"""When the local search must hand back, and a global Find that found nothing is not repeated."""

from __future__ import annotations

import numpy as np
from test_hierarchy import START, ScriptedPlanner, answer, make_search, world  # noqa: F401

from genmos.agent import FindAction, MoveAction, Observation, RegionRequest
from genmos.geometry import Box3D
from genmos.local3d.observation import Detection
from genmos.planning.model import MosPolicy
from genmos.planning.pomdp import FIND, STAY, Find, MosState


def test_a_target_seen_beyond_the_local_region_hands_back_to_the_global_level(world):  # noqa: F811
    hs = make_search(world, local_max_steps=50)
    hs.planner = ScriptedPlanner([STAY, FIND])
    hs.update(Observation(START, []))
    request = hs.plan()
    assert isinstance(request, RegionRequest)
    answer(hs, world, request)
    local = hs.plan()
    assert not local.action_id.startswith("g")
    beyond = request.box.max + [0.5, 0.5, -1.0]  # outside the local box, inside the lobby
    hs.update(
        Observation(START, [Detection("cat", Box3D(beyond, [0.1] * 3))], action_id=local.action_id)
    )
    after = hs.plan()  # the global planner again (scripted: Find)
    assert hs.active is None and isinstance(after, FindAction) and after.action_id.startswith("g")


def test_a_global_find_that_found_nothing_is_not_planned_again_from_there(world):  # noqa: F811
    hs = make_search(world)
    hs.planner = ScriptedPlanner([FIND])
    hs.update(Observation(START, []))
    find = hs.plan()
    assert isinstance(find, FindAction)
    hs.update(Observation(START, [], action_id=find.action_id))  # nothing seen
    ctx = hs._context()

    def actions(view: int):
        return MosPolicy(ctx.tables).get_all_actions(MosState(view, 0, (0,)))

    assert not any(isinstance(a, Find) for a in actions(ctx.current_view))
    assert any(isinstance(a, Find) for a in actions(0))  # a node's view: Find is there
    # after a move, Find is back
    move = MoveAction("g99-move", START)
    hs._pending, hs._pending_level = move, "global"
    hs.update(Observation(START, [], action_id=move.action_id))
    ctx = hs._context()
    assert any(isinstance(a, Find) for a in actions(ctx.current_view))
    assert np.isfinite(hs.elapsed_s)
