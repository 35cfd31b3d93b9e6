"""The local agent tells the planner which Move arrived since the last plan (for POUCT's tree
reuse): the Move it planned when the robot got there, nothing after a refused move or after a
pause (``resume``)."""

import numpy as np

from genmos.agent import MoveAction, Observation
from genmos.geometry import look_at
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.config import LocalSearchConfig, PlannerConfig, TargetSpec
from genmos.planning.pomdp import Move


def agent(reuse: bool = True) -> LocalSearchAgent:
    cfg = LocalSearchConfig(
        targets=(TargetSpec("cup"),),
        octree_size=16,
        resolution=0.2,
        origin=(0.0, 0.0, 0.0),
        planner=PlannerConfig(kind="pouct", num_sims=100, reuse_tree=reuse),
        seed=5,
    )
    return LocalSearchAgent(cfg, None, look_at([1.6, 1.6, 1.0], [2.5, 2.5, 0.5]))


def test_an_arrived_move_is_passed_on_and_its_tree_reused():
    a = agent()
    action = a.plan()
    assert isinstance(action, MoveAction)
    node = int(action.action_id.rsplit("-", 1)[1])
    a.update(Observation(action.viewpoint, [], action_id=action.action_id))
    ctx = a._context()
    assert ctx.last_move == Move(node)
    a.plan()
    assert a.last_stats["reused_visits"] > 0


def test_a_refused_move_or_a_pause_pass_no_move_on():
    a = agent()
    start = a.camera_pose
    refused = False
    for _ in range(6):
        action = a.plan()
        node = int(action.action_id.rsplit("-", 1)[1])
        far = np.linalg.norm(action.viewpoint.position - start.position) > 0.15
        a.update(Observation(start, [], action_id=action.action_id))  # the robot stays put
        if far:
            assert a._context().last_move is None
            refused = True
            break
        assert a._context().last_move == Move(node)  # a turn in place: it got there
    assert refused
    action = a.plan()
    a.update(Observation(action.viewpoint, [], action_id=action.action_id))
    a.resume(a.camera_pose)
    assert a._context().last_move is None


def test_without_reuse_each_plan_is_fresh():
    a = agent(reuse=False)
    for _ in range(3):
        action = a.plan()
        a.update(Observation(action.viewpoint, [], action_id=action.action_id))
        assert a.last_stats["reused_visits"] == 0
