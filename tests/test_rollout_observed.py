"""The ``observed`` rollout: it Finds from the simulated observations and heads for a belief
sample drawn apart from the state, never for the state's own targets.

On the hand-made scene of :mod:`tests.test_mos` (a wall between a west and an east node, a south
node joining them); the expected moves come from the node positions, not from the tables.
"""

from __future__ import annotations

import random
from collections import Counter

import numpy as np
import pytest

from genmos.local3d.views import build_views
from genmos.planning.model import MosModel, MosPolicy
from genmos.planning.pomdp import FIND, MosState, Move
from genmos.planning.tables import Tables
from tests.test_mos import (
    BEHIND,
    CAMERA,
    EAST,
    GRID,
    MOTION,
    POSITIONS,
    SOUTH,
    SOUTHERN,
    WEST,
    Scene,
    view_facing,
)


@pytest.fixture
def scene() -> Scene:
    return Scene()  # fresh tables: the goals are set per test


def test_a_target_in_view_but_not_observed_is_not_found(scene):
    policy = MosPolicy(scene.tables, random.Random(0), kind="observed")
    targets = (scene.voxel(BEHIND), scene.voxel(SOUTHERN))
    view = scene.views.best_view[EAST, targets[0]]
    assert scene.tables.detected(view, targets, scene.tables.find_rows) == 0b01
    # the state has it in view, but no observation said so: the rollout does not Find
    assert all(
        isinstance(policy.rollout(MosState(view, 0, targets, seen=0)), Move) for _ in range(20)
    )
    # observed on arriving here: Find
    assert policy.rollout(MosState(view, 0, targets, seen=0b01)) == FIND
    # observed but already found: no Find
    assert isinstance(policy.rollout(MosState(view, 0b01, targets, seen=0b01)), Move)


def test_an_observed_target_outside_the_find_cone_is_not_a_find(scene):
    views = build_views(scene.graph, CAMERA, GRID, scene.occ, scene.views.poses[-1], 0, 10.0)
    side = GRID.side(0)
    centers = GRID.center(np.argwhere(np.ones((side,) * 3, bool)), 0)
    t = Tables(scene.graph, views, MOTION, 2, centers)
    policy = MosPolicy(t, random.Random(0), kind="observed")
    targets = (scene.voxel(BEHIND), scene.voxel(SOUTHERN))
    outside = [
        v for v in range(len(t.rows)) if t.rows[v][targets[0]] and not t.find_rows[v][targets[0]]
    ]
    inside = [v for v in range(len(t.rows)) if t.find_rows[v][targets[0]]]
    assert outside and inside
    for v in outside:
        assert isinstance(policy.rollout(MosState(v, 0, targets, seen=0b01)), Move)
    for v in inside:
        assert policy.rollout(MosState(v, 0, targets, seen=0b01)) == FIND


def test_the_model_records_what_the_arrival_observed(scene):
    targets = (scene.voxel(BEHIND), scene.voxel(SOUTHERN))
    nxt, obs, _, _ = MosModel(scene.tables).sample(
        MosState(scene.views.current, 0, targets), Move(EAST)
    )
    assert nxt.seen == obs.bits


def closer_to(node: int, points) -> set[int]:
    here = [np.linalg.norm(np.asarray(p) - POSITIONS[node]) for p in points]
    neighbours = {WEST: (SOUTH,), EAST: (SOUTH,), SOUTH: (WEST, EAST)}[node]
    return {
        j
        for j in neighbours
        if any(np.linalg.norm(np.asarray(p) - POSITIONS[j]) < h for p, h in zip(points, here))
    }


def test_moves_head_for_the_goal_not_for_the_states_targets(scene):
    t = scene.tables
    policy = MosPolicy(t, random.Random(1), kind="observed")
    east_goal = (scene.voxel((2.9, 0.9, 0.7)),) * 2  # closer from the east node only
    west_goal = (scene.voxel((0.5, 1.1, 0.9)),) * 2  # closer from the west node only
    assert closer_to(SOUTH, [scene.center(east_goal[0])]) == {EAST}
    assert closer_to(SOUTH, [scene.center(west_goal[0])]) == {WEST}
    view = view_facing(scene, SOUTH, [0, -1, 0])
    t.set_rollout_goals([west_goal])
    # the state's targets are east: the paper's rollout goes east, this one west (its goal)
    east_targets = east_goal
    assert MosPolicy(t, random.Random(1)).rollout(MosState(view, 0, east_targets)) == Move(EAST)
    counts = Counter(policy.rollout(MosState(view, 0, east_targets)) for _ in range(50))
    assert counts == Counter({Move(WEST): 50})


def test_each_simulated_world_keeps_its_goal_and_worlds_take_the_goals_in_turn(scene):
    t = scene.tables
    goals = [(1, 2), (3, 4), (5, 6)]
    t.set_rollout_goals(goals)
    worlds = [(10, 11), (12, 13), (14, 15), (16, 17)]
    assert [t.rollout_goal(w) for w in worlds] == [(1, 2), (3, 4), (5, 6), (1, 2)]
    assert [t.rollout_goal(w) for w in reversed(worlds)] == [(1, 2), (5, 6), (3, 4), (1, 2)]
    t.set_rollout_goals([(7, 8)])  # a new plan forgets the old goals
    assert t.rollout_goal((10, 11)) == (7, 8)


def test_an_unknown_rollout_kind_is_refused(scene):
    with pytest.raises(ValueError, match="planner.rollout"):
        MosPolicy(scene.tables, kind="oracle")
