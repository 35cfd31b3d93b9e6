"""What one robot's session holds: the planning tables as compact rows with the exact values
of the float64 computation, the view rows as views of the visibility tables (not copies), and
what Find counts as packed bits, the Find rows and the view costs built only when a planner
reads them (the same values as building them at
once), and a local16 session (the `genmos bench server` agent) within its memory bound.
"""

from __future__ import annotations

import gc
import tracemalloc
from array import array

import numpy as np
import pytest

pytest.importorskip("genmos.factory")

from genmos.agent import MoveAction, Observation  # noqa: E402
from genmos.factory import agent_spec, local_config  # noqa: E402
from genmos.geometry import look_at  # noqa: E402
from genmos.local3d.agent import LocalSearchAgent  # noqa: E402
from genmos.planning.tables import Tables, _view_cost  # noqa: E402
from genmos.server.bench import local16_floor, local16_mission  # noqa: E402

POSE = look_at([0.2, 0.2, 1.0], [1.6, 1.6, 0.5])


def _agent(seed: int, planner: dict | None = None) -> LocalSearchAgent:
    mission = local16_mission(seed)
    if planner is not None:
        mission["search"]["planner"] = planner
    return LocalSearchAgent(local_config(agent_spec(mission)), local16_floor(), POSE)


def _drive(agent: LocalSearchAgent, steps: int) -> list:
    pose, trace = POSE, []
    for _ in range(steps):
        action = agent.plan()
        if isinstance(action, MoveAction):
            pose = action.viewpoint
        where = pose.position.tolist() + pose.quaternion.tolist()
        trace.append((type(action).__name__, action.action_id, where))
        agent.update(Observation(pose, [], action_id=action.action_id))
    return trace


def test_tables_are_compact_rows_with_the_exact_float64_values():
    agent = _agent(5, {"kind": "pouct", "num_sims": 50, "max_depth": 6, "seconds_per_step": 2.0})
    _drive(agent, 3)  # the current view's row refreshed a few times
    t, views, graph = agent._tables, agent._views, agent._graph
    cost = _view_cost(graph, views, agent.config.motion, slice(None))
    cost[-1] = _view_cost(graph, views, agent.config.motion, views.current)  # as refreshed
    assert all(isinstance(r, array) and r.typecode == "d" for r in t.view_cost)
    # bit for bit; the column of the current view keeps its costs of the build (only the
    # current view's own row is refreshed as the camera moves)
    held = np.array(t.view_cost)
    assert np.array_equal(held[:, :-1], cost[:, :-1]) and np.array_equal(held[-1], cost[-1])
    steps = np.maximum(1, np.rint(cost / 2.0)).astype(int)
    assert all(isinstance(r, array) and r.typecode == "i" for r in t.view_steps)
    held = np.array(t.view_steps)
    assert np.array_equal(held[:, :-1], steps[:, :-1]) and np.array_equal(held[-1], steps[-1])
    assert np.array_equal(np.array(t.best_view), views.best_view)
    assert isinstance(t.node_dist[0][0], float) and isinstance(t.best_view[0][0], int)
    # the node views' rows read the visibility tables themselves
    v = 0
    assert isinstance(views.rows[v], memoryview) and views.rows[v].readonly
    assert bytes(views.rows[v]) == bytes(views.visible[v].astype(np.uint8))
    assert bytes(views.find_rows[v]) == bytes(views.find_visible[v].astype(np.uint8))
    assert views.rows[v][int(np.argmax(views.visible[v]))] == 1


def _tables(agent: LocalSearchAgent) -> Tables:
    c = agent.config
    return Tables(
        agent._graph, agent._views, c.motion, len(agent.targets), agent._plan_centers,
        turn_in_place=c.planner.turn_in_place, seconds_per_step=2.0,
    )  # fmt: skip


def test_view_costs_built_on_first_read_hold_what_an_eager_build_holds():
    """Two tables of the same views, one read at once (what the tables did before: build the
    costs in the constructor), one read only after the current view moved three times."""
    agent = _agent(2)
    _drive(agent, 1)
    views = agent._views
    eager, lazy = _tables(agent), _tables(agent)
    assert eager.view_cost is not None and "view_cost" not in vars(lazy)
    cur, d = views.current, 40
    for v in (3, d + 7, 2 * d + 1):  # the camera takes the pose of node views
        views.directions[cur] = views.directions[v]
        views.node_of[cur] = views.node_of[v]
        for t in (eager, lazy):
            t.refresh_view(cur, agent._graph, views, agent.config.motion)
    assert "view_cost" not in vars(lazy)
    assert np.array(lazy.view_cost).tobytes() == np.array(eager.view_cost).tobytes()
    assert np.array(lazy.view_steps).tobytes() == np.array(eager.view_steps).tobytes()
    # after the build a refresh writes the row in place, as before
    views.directions[cur] = views.directions[5]
    for t in (eager, lazy):
        t.refresh_view(cur, agent._graph, views, agent.config.motion)
    assert np.array(lazy.view_cost).tobytes() == np.array(eager.view_cost).tobytes()
    with pytest.raises(AttributeError, match="no_such_table"):
        _ = lazy.no_such_table


def test_greedy_and_random_sessions_never_build_the_view_costs_or_find_rows():
    for planner in (None, {"kind": "random"}):
        agent = _agent(3, planner)
        _drive(agent, 5)
        t = vars(agent._tables)
        assert "view_cost" not in t and "view_steps" not in t and "find_rows" not in t
        assert agent._views._find_rows is None  # only the packed bits


def test_find_cells_are_packed_bits_read_as_the_same_rows():
    agent = _agent(4, {"kind": "pouct", "num_sims": 30, "max_depth": 5})
    _drive(agent, 3)  # the current view's Find row set a few times
    views, t = agent._views, agent._tables
    n = views.visible.shape[1]
    assert views.find_bits.dtype == np.uint8 and views.find_bits.shape == (
        len(views.poses),
        -(-n // 8),
    )
    find = views.find_visible
    assert find.dtype == bool and find.shape == views.visible.shape
    assert not (find & ~views.visible).any() and find.any()  # Find cells are cells in view
    with pytest.raises(ValueError):
        find[0, 0] = True  # a copy: writing it must fail, not be lost
    rows = np.array([np.frombuffer(bytes(r), np.uint8) for r in t.find_rows])
    assert np.array_equal(rows, find.view(np.uint8)) and t.find_rows[0] is views.find_rows[0]
    v = views.current
    row = np.zeros(n, bool)
    row[[0, 7, 8, n - 1]] = True
    views.set_find_row(v, row)
    assert np.array_equal(views.find_visible[v], row)
    assert bytes(views.find_rows[v]) == bytes(row.view(np.uint8))


def test_a_local16_session_holds_under_4_mb():
    _drive(_agent(0), 3)  # imports, kernels and caches outside the measure
    gc.collect()
    tracemalloc.start()
    try:
        before = tracemalloc.take_snapshot()
        agent = _agent(1)
        _drive(agent, 10)
        gc.collect()
        after = tracemalloc.take_snapshot()
    finally:
        tracemalloc.stop()
    held = sum(d.size_diff for d in after.compare_to(before, "filename"))
    assert held < 4 * 2**20, f"a local16 session holds {held / 2**20:.1f} MiB"
    assert agent is not None


@pytest.mark.parametrize(
    "planner",
    [
        {"kind": "pouct", "num_sims": 40, "max_depth": 6, "seconds_per_step": 2.0},
        {
            "kind": "pouct",
            "num_sims": 40,
            "max_depth": 6,
            "rollout": "observed",
            "reuse_tree": True,
        },
        None,  # greedy
    ],
)
def test_seeded_searches_take_the_same_actions_with_tables_built_at_once(monkeypatch, planner):
    """Tables that build everything in the constructor (as before) and tables that build on
    first read: the same actions, step for step."""
    lazy = _drive(_agent(6, planner), 8)
    init = Tables.__init__

    def eager(self, *args, **kwargs):
        init(self, *args, **kwargs)
        _ = self.view_cost, self.find_rows

    monkeypatch.setattr(Tables, "__init__", eager)
    agent = _agent(6, planner)
    assert _drive(agent, 8) == lazy
    assert "view_cost" in vars(agent._tables)  # the eager twin really was eager
