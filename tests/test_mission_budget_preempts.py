"""The mission's time budget preempts a running plan (docs/missions.md: "checked on every tick,
so a running step is cut short"): the plan's deadline is the budget left, and a planner that
honours genmos.interrupt stops there; Ctrl-C while planning cancels the plan."""

from __future__ import annotations

import _thread
import threading
import time

import pytest
from mission_fakes import FakeAgent, FakePlugin, ScriptedDriver

from genmos import interrupt
from genmos.mission.runner import run_mission
from genmos.mission.schema import Mission, parse
from genmos.plugins.manager import discover


class SlowPlanner(FakeAgent):
    """Thinks for up to ``think_s`` per plan, stopping at the token's deadline as POUCT does."""

    def __init__(self, targets, think_s: float):
        super().__init__(targets, never_find=True)
        self.think_s = think_s
        self.tokens: list[interrupt.CancelToken] = []
        self.cancelled = threading.Event()

    def plan(self):
        token = interrupt.current()
        self.tokens.append(token)
        end = time.monotonic() + self.think_s
        try:
            while time.monotonic() < end and not token.expired():
                token.check()
                time.sleep(0.01)
        except interrupt.Cancelled:
            self.cancelled.set()
            raise
        return super().plan()


def mission(time_s: float) -> Mission:
    data = {
        "name": "budget",
        "robot": {"plugin": "scripted", "params": {"move_s": 0.1}, "call_timeout_s": 5},
        "detector": {"plugin": "near"},
        "targets": [{"id": "cup"}],
        "area": {"bounds": {"min": [0, 0, 0], "max": [3, 3, 1.5]}},
        "budget": {"time_s": time_s, "steps": 50},
    }
    return parse(data, Mission)


@pytest.fixture
def registry():
    ScriptedDriver.instances.clear()
    return discover(entry_points=False, plugins=[FakePlugin()])


def run(m: Mission, registry, agent: SlowPlanner):
    return run_mission(m, registry=registry, agent_factory=lambda *a: agent, poll_s=0.01)


def test_the_time_budget_cuts_a_running_plan_short(registry):
    agent = SlowPlanner(["cup"], think_s=30.0)
    t0 = time.monotonic()
    result = run(mission(1.0), registry, agent)
    wall = time.monotonic() - t0
    assert "time budget of 1 s used up" in result.message
    assert wall < 5.0, f"the 30 s plan was not cut short ({wall:.1f} s)"
    assert 1.0 <= result.stats.used_s < 2.0 and result.stats.steps == 1
    assert agent.tokens[0].deadline == pytest.approx(t0 + 1.0, abs=0.5)


def test_each_plan_gets_the_budget_left(registry):
    agent = SlowPlanner(["cup"], think_s=0.2)
    result = run(mission(1.5), registry, agent)
    assert "time budget of 1.5 s used up" in result.message
    deadlines = [t.deadline for t in agent.tokens]
    assert len(deadlines) >= 3 and all(d is not None for d in deadlines)
    # the budget counts what was spent, so every plan's deadline is the same moment
    assert max(deadlines) - min(deadlines) < 0.5


def test_ctrl_c_while_planning_cancels_the_plan(registry, sigint_handled):
    agent = SlowPlanner(["cup"], think_s=30.0)
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    t0 = time.monotonic()
    try:
        result = run(mission(100.0), registry, agent)
    finally:
        timer.cancel()
    assert time.monotonic() - t0 < 5.0
    assert result.status in {"failed", "interrupted"} or "interrupt" in result.message.lower()
    assert agent.cancelled.wait(2.0)
