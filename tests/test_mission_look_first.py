"""Mission ``look_first`` (#18): one frame from the start pose, captured, detected and folded
in with no action before the first plan; off by default, and never a step of the search."""

from __future__ import annotations

import numpy as np
from mission_fakes import START, FakeAgent, ScriptedDriver, fake_mission, fake_registry

from genmos.mission.runner import run_mission


class LooksFirst(FakeAgent):
    """A FakeAgent that takes an unsolicited frame (no action pending, none named)."""

    def update(self, observation):
        if self.pending is None:
            assert observation.action_id is None
            self.observations.append(observation)
            return None
        return super().update(observation)


def run(look_first: bool):
    agents = []

    def factory(mission, registry, point_cloud, camera_pose, camera, seed):
        agents.append(LooksFirst([t.id for t in mission.targets]))
        return agents[-1]

    m = fake_mission("look", {"move_s": 2.0}, None, ("cup",), look_first=look_first)
    m = m.model_copy(update={"robot": m.robot.model_copy(update={"call_timeout_s": 10.0})})
    result = run_mission(m, registry=fake_registry(), agent_factory=factory, poll_s=0.01)
    [driver] = ScriptedDriver.instances
    return result, driver, agents[0]


def test_look_first_folds_the_start_frame_before_the_first_plan():
    result, driver, agent = run(True)
    assert result.status == "success", result.message
    first = agent.observations[0]
    assert first.action_id is None and np.allclose(first.camera_pose.position, START)
    assert driver.calls.index("capture") < driver.calls.index(
        next(c for c in driver.calls if c.startswith("move"))
    )
    plain, plain_driver, plain_agent = run(False)
    # the same search after it: the same steps, one capture and one observation more
    assert result.stats.steps == plain.stats.steps
    assert len(agent.observations) == len(plain_agent.observations) + 1
    assert driver.calls.count("capture") == plain_driver.calls.count("capture") + 1
    assert all(o.action_id is not None for o in plain_agent.observations)
