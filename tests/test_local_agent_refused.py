"""A viewpoint the robot could not reach is never planned again (it used to be, hundreds of times)."""

import numpy as np
import pytest

from genmos.agent import MoveAction, Observation
from genmos.geometry import look_at
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.config import LocalSearchConfig, PlannerConfig, TargetSpec


@pytest.mark.parametrize("kind", ["pouct", "greedy", "random"])
def test_refused_viewpoints_are_not_planned_again(kind):
    cfg = LocalSearchConfig(
        targets=(TargetSpec("cup"),),
        octree_size=16,
        resolution=0.2,
        origin=(0.0, 0.0, 0.0),
        planner=PlannerConfig(kind=kind, num_sims=100),
        seed=3,
    )
    start = look_at([1.6, 1.6, 1.0], [2.5, 2.5, 0.5])
    agent = LocalSearchAgent(cfg, None, start)
    refused = []
    for _ in range(12):
        action = agent.plan()
        assert isinstance(action, MoveAction)
        for p in refused:  # no move goes back to a refused viewpoint
            assert np.linalg.norm(action.viewpoint.position - p) > 0.15
        if np.linalg.norm(action.viewpoint.position - start.position) > 0.15:
            refused.append(action.viewpoint.position.copy())
        # the robot refuses every move: it stays where it is (a turn on the spot succeeds)
        agent.update(Observation(start, [], action_id=action.action_id))
        if len(agent._blocked_nodes) >= len(agent.view_graph_positions()) - 1:
            break
    assert len(refused) >= 3
