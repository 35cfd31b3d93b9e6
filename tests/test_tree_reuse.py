"""POUCT's tree kept between steps (``reuse_tree``): the next plan continues the branch of the
Move the robot took and the observation it got, and plans afresh whenever that branch is not
the real situation. Deterministic for a seed, and still bounded by ``planning_time``.

On the scene of :mod:`tests.test_planners` (a table, a closed box, 8 view nodes).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest
from pomdp_py.algorithms.po_uct import RootVNode

from genmos.local3d.config import PlannerConfig
from genmos.local3d.prior import region_belief
from genmos.planning.planners import POUCTPlanner
from genmos.planning.pomdp import Move, observation
from genmos.sections import MAX_NUM_SIMS
from tests.test_planners import Scene

REUSE = PlannerConfig(
    kind="pouct", num_sims=300, max_depth=8, exploration_const=1000.0, reuse_tree=True
)


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene()


def uniform(scene: Scene):
    return [region_belief(scene.mask), region_belief(scene.mask)]


def hidden(scene: Scene):
    """Both targets almost surely inside the closed box: no view sees them."""
    voxel = int(np.ravel_multi_index((13, 3, 13), (16,) * 3))
    return [scene.belief_at(voxel, 1 - 1e-9), scene.belief_at(voxel, 1 - 1e-9)]


def plan_twice(
    scene: Scene, config=REUSE, last_move=True, detected=0, tables=None, beliefs=uniform
):
    """Plan, then plan again as if the robot had taken the chosen Move and seen ``detected``."""
    planner = POUCTPlanner(config)
    first = scene.context(beliefs(scene), seed=3)
    action = planner.plan(first)
    kept_tree = planner._kept[2]
    second = scene.context(beliefs(scene), detected=detected, seed=4)
    if tables is not None:
        second = dataclasses.replace(second, tables=tables)
    second.last_move = action if last_move else None
    return planner, action, kept_tree, second, planner.plan(second)


def test_the_next_plan_continues_the_branch_of_the_move_and_observation(scene):
    _, action, tree, ctx, _ = plan_twice(scene)
    assert isinstance(action, Move)
    branch = tree.children[action].children[observation(0)]
    assert ctx.stats["reused_visits"] == branch.num_visits > 1
    # the branch's simulations count toward num_sims; at least a quarter are new
    expected = max(REUSE.num_sims - branch.num_visits, REUSE.num_sims // 4)
    assert ctx.stats["num_sims"] == expected


def test_no_move_or_new_tables_or_an_unseen_observation_plan_afresh(scene):
    for kwargs in (
        {"last_move": False},
        {"tables": Scene().tables},
        # a target seen where the belief says no view can see one: no simulation met that
        {"detected": 0b01, "beliefs": hidden},
    ):
        _, action, tree, ctx, _ = plan_twice(scene, **kwargs)
        if "detected" in kwargs:
            assert set(tree.children[action].children) == {observation(0)}
        assert ctx.stats["reused_visits"] == 0 and ctx.stats["num_sims"] == REUSE.num_sims


def test_without_reuse_nothing_is_kept(scene):
    off = REUSE.model_copy(update={"reuse_tree": False})
    planner = POUCTPlanner(off)
    planner.plan(scene.context(uniform(scene), seed=3))
    assert planner._kept is None


def test_reuse_is_deterministic_for_a_seed(scene):
    runs = []
    for _ in range(2):
        _, a1, _, ctx, a2 = plan_twice(scene)
        runs.append((a1, a2, ctx.stats["num_sims"], ctx.stats["reused_visits"]))
    assert runs[0] == runs[1]


def test_the_reused_root_is_a_root_with_the_branch_statistics(scene):
    _, action, tree, _, _ = plan_twice(scene)
    branch = tree.children[action].children[observation(0)]
    root = RootVNode.from_vnode(branch, ())
    assert root.num_visits == branch.num_visits
    assert set(root.children) == set(branch.children)


def test_planning_time_still_caps_a_plan_that_reuses_its_tree(scene):
    capped = REUSE.model_copy(update={"num_sims": MAX_NUM_SIMS, "planning_time": 0.3})
    planner = POUCTPlanner(capped)
    first = scene.context(uniform(scene), seed=3)
    action = planner.plan(first)
    second = scene.context(uniform(scene), seed=4)
    second.last_move = action
    t0 = time.monotonic()
    planner.plan(second)
    assert time.monotonic() - t0 < 1.5
    assert second.stats["reused_visits"] > 0
    assert 0 < second.stats["num_sims"] < MAX_NUM_SIMS


def test_bench_paper_takes_reuse_tree_and_rollout_and_leaves_the_rows_alone_without_them():
    import argparse

    from genmos.bench import paper

    parser = argparse.ArgumentParser()
    paper.add_search_arguments(parser)
    search = paper.search_overrides(parser.parse_args(["--reuse-tree", "--rollout", "observed"]))
    assert search == {"reuse_tree": True, "rollout": "observed"}
    targets = {"t": np.array([1.0, 1.0, 0.06])}
    for name in ("occupancy-32-pouct", "uniform-16-pouct", "occupancy-32-greedy"):
        setting = paper.BY_NAME[name]
        on = paper.agent_config(setting, targets, 1, search=search)
        off = paper.agent_config(setting, targets, 1)
        assert on.planner.reuse_tree and on.planner.rollout == "observed"
        assert not off.planner.reuse_tree and off.planner.rollout == "state"
        # nothing else of the row changes
        assert (
            on.planner.model_copy(update={"reuse_tree": False, "rollout": "state"}) == off.planner
        )
        assert dataclasses.replace(on, planner=off.planner) == off
    assert paper.search_overrides(parser.parse_args(["--cover-peak", "2"])) == {"cover_peak": 2}
    for bad in (["--reuse-tree", "yes"], ["--rollout", "sampled"]):
        with pytest.raises(SystemExit):
            parser.parse_args(bad)
