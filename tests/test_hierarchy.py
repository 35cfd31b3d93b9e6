"""HierarchicalSearch in the benchmark lobby: the Stay hand-over (a local agent whose belief
marginal is the 2D belief of its region), 3D fields of view folded into the 2D belief by the seen
fraction of each column, local searches kept and resumed, and a seeded end-to-end search."""

from __future__ import annotations

import numpy as np
import pytest
from hierarchy_helpers import (
    SEED,
    START,
    ScriptedPlanner,
    answer,
    far_node,
    make_search,
    points_in,
    step,
)

from genmos.agent import FindAction, FoundObject, MoveAction, Observation, RegionRequest
from genmos.bench.hier import CAMERA, config, make_lobby, run_trial
from genmos.geometry import Box3D, yaw_pitch_pose
from genmos.global2d.hierarchy import HierarchicalSearch
from genmos.global2d.project import ColumnMap
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.config import TargetSpec
from genmos.local3d.observation import Detection
from genmos.planning.pomdp import STAY


@pytest.fixture(scope="module")
def world():
    return make_lobby(SEED)


def local_marginal(hs: HierarchicalSearch, agent: LocalSearchAgent, object_id: str) -> np.ndarray:
    """The 3D belief of a local agent summed over each 2D cell's columns (n_cells,)."""
    dense = agent.octree_beliefs[object_id].dense(0)
    assert np.all(dense[~agent.region] == 0)
    return ColumnMap(hs.region, agent.grid, agent.region).project(dense)


def full_cells(hs: HierarchicalSearch, agent: LocalSearchAgent) -> np.ndarray:
    """Cells all of whose columns (at the local resolution) lie in the local region."""
    cm = ColumnMap(hs.region, agent.grid, agent.region)
    per_cell = round(hs.region.cell_size / agent.grid.resolution) ** 2
    columns = np.bincount(
        cm.cell_of_column[agent.region.any(axis=2)].ravel() + 1, minlength=cm.n_cells + 1
    )[1:]
    return columns == per_cell


def check_hand_over(hs: HierarchicalSearch, agent: LocalSearchAgent) -> None:
    for t in agent.targets:
        p2d = hs.beliefs2d[t.object_id].prob.ravel()
        got = local_marginal(hs, agent, t.object_id)
        cells = ColumnMap(hs.region, agent.grid, agent.region).cells_with_voxels()
        assert got.sum() == pytest.approx(1.0)
        assert np.all(got[~cells] == 0)  # nothing outside the local region
        assert np.all(got[cells & (p2d > 0)] > 0)
        # cells wholly inside the region keep their 2D proportions exactly
        full = full_cells(hs, agent) & (p2d > 0)
        assert full.sum() >= 50
        ref = p2d[full] / p2d[full].sum()
        assert np.allclose(got[full] / got[full].sum(), ref, rtol=1e-9)
        # every in-region voxel of a cell with mass has mass (all heights, no holes)
        dense = agent.octree_beliefs[t.object_id].dense(0)
        cm = ColumnMap(hs.region, agent.grid, agent.region)
        with_mass = agent.region & (cm.voxel_cell >= 0)
        with_mass &= p2d[np.maximum(cm.voxel_cell, 0)] > 0
        assert np.all(dense[with_mass] > 0)


def test_stay_hands_over_a_local_agent_with_the_2d_marginal(world):
    """Drive the search until the global planner chooses Stay; answer the RegionRequest."""
    hs = make_search(world)
    hs.update(Observation(START, world.detect(START)))
    for _ in range(40):
        action = hs.plan()
        if isinstance(action, RegionRequest):
            break
        assert hs.active is None, "local actions only come after a hand-over"
        step(hs, world, action)
        assert not hs.done, "found before any Stay: choose another seed for this test"
    else:
        pytest.fail("the global planner never chose Stay in 40 steps")
    box = action.box
    # the box is centred on the robot, shifted inside the area so none of it lies beyond it
    extent = config(SEED).local.octree_size * config(SEED).local.resolution
    lo, hi = np.asarray(hs.area[0][:2]), np.asarray(hs.area[1][:2])
    expected = np.clip(hs.camera_pose.position[:2], lo + extent / 2, hi - extent / 2)
    assert np.allclose(box.center[:2], expected)
    assert np.all(box.min[:2] >= lo - 1e-9) and np.all(box.max[:2] <= hi + 1e-9)
    assert np.allclose(box.size[:2], config(SEED).local.octree_size * config(SEED).local.resolution)
    before = {oid: b.prob for oid, b in hs.beliefs2d.items()}
    answer(hs, world, action)
    agent = hs.active
    assert isinstance(agent, LocalSearchAgent) and agent in hs.local_agents.values()
    for oid, p in before.items():  # the hand-over itself does not change the 2D belief
        assert np.allclose(hs.beliefs2d[oid].prob, p, rtol=1e-12, atol=1e-18)
    check_hand_over(hs, agent)
    # and control now runs through the local agent
    local = hs.plan()
    assert isinstance(local, MoveAction | FindAction) and not local.action_id.startswith("g")
    assert hs.last_stats["level"] == "local"


def test_hand_over_with_an_occupancy_prior_keeps_the_marginal(world):
    """The occupancy prior (the area's, on the map grid) shares each cell's mass out within its
    columns, and the local belief is its slice."""
    target = TargetSpec("cat", (0.1,) * 3, prior="occupancy")
    hs = make_search(world, targets=(target,))
    hs.update(Observation(START, world.detect(START)))  # a non-uniform 2D belief
    box = Box3D([2.8, 1.9, 0.75], [3.2, 3.2, 1.5])
    agent = hs._create_local(box, points_in(world, box))
    check_hand_over(hs, agent)
    # within a full cell, voxels in occupied 4^3 blocks of the map get the prior's weight of
    # 100 x the others
    dense = agent.octree_beliefs["cat"].dense(0)
    blocks = hs.map_occ.dense(2)
    on_map = np.repeat(np.repeat(np.repeat(blocks, 4, 0), 4, 1), 4, 2)
    off, m = np.array(agent.grid.offset) - np.array(hs.map_grid.offset), agent.grid.size
    part = on_map[tuple(slice(o, o + m) for o in off)]  # the map box ends below the octree's top
    boosted = np.zeros((m,) * 3, bool)
    boosted[tuple(slice(0, s) for s in part.shape)] = part
    boosted &= agent.region
    cm = ColumnMap(hs.region, agent.grid, agent.region)
    mixed = [
        c
        for c in np.flatnonzero(full_cells(hs, agent))
        if (boosted & (cm.voxel_cell == c)).any()
        and (~boosted & agent.region & (cm.voxel_cell == c)).any()
    ]
    assert mixed
    unseen = visible_fraction(hs, START).ravel() == 0  # the START frame left these as they were
    mixed = [c for c in mixed if unseen[c]]
    assert mixed
    for c in mixed[:5]:
        in_cell = cm.voxel_cell == c
        hi, lo = dense[in_cell & boosted], dense[in_cell & ~boosted & agent.region]
        assert (
            np.allclose(hi, hi[0])
            and np.allclose(lo, lo[0])
            and hi[0] / lo[0] == pytest.approx(100.0)
        )


def test_cells_cut_by_the_local_box_get_only_their_share(world):
    hs = make_search(world)  # a uniform 2D belief over the lobby...
    box = Box3D([2.83, 1.91, 0.75], [3.2, 3.2, 1.5])  # ...and a box whose edges cut cells
    agent = hs._create_local(box, points_in(world, box))
    dense = agent.octree_beliefs["cat"].dense(0)
    inside = agent.region & (ColumnMap(hs.region, agent.grid, agent.region).voxel_cell >= 0)
    # ...hand over a uniform 3D belief: every in-region voxel equally likely
    assert np.allclose(dense[inside], dense[inside].mean(), rtol=1e-6)


def visible_fraction(hs: HierarchicalSearch, pose) -> np.ndarray:
    """Per cell: the fraction of its column's in-area map voxels in the 3D field of view, counted
    voxel by voxel (independently of ColumnMap)."""
    volume = hs.map_occ.visible_volume(CAMERA, pose, surface=True)
    mask = hs.columns.mask
    all_vox = np.argwhere(mask)
    cells_all, inside_all = hs.region.cell_of(hs.map_grid.center(all_vox)[:, :2])
    flat_all = np.ravel_multi_index(tuple(cells_all[inside_all].T), hs.region.shape)
    total = np.bincount(flat_all, minlength=hs.columns.n_cells)
    seen_vox = volume.coords[mask[tuple(volume.coords.T)]]
    cells_seen, inside_seen = hs.region.cell_of(hs.map_grid.center(seen_vox)[:, :2])
    flat_seen = np.ravel_multi_index(tuple(cells_seen[inside_seen].T), hs.region.shape)
    seen = np.bincount(flat_seen, minlength=hs.columns.n_cells)
    return np.divide(seen, total, out=np.zeros(len(seen)), where=total > 0).reshape(hs.region.shape)


def test_a_3d_view_lowers_each_cell_by_the_seen_fraction_of_its_column(world):
    hs = make_search(world)
    p0 = hs.beliefs2d["cat"].prob
    pose = yaw_pitch_pose([2.5, 2.5, 0.6], np.radians(30), np.radians(25))
    f = visible_fraction(hs, pose)
    partial = (f > 0.05) & (f < 0.95) & (p0 > 0)
    assert partial.sum() >= 5, "the view should see only part of some columns"
    hs.update(Observation(pose))  # an unsolicited frame, nothing detected
    beta = config(SEED).local.detector.beta
    want = p0 * ((1 - f) + f * beta)
    want /= want.sum()
    p1 = hs.beliefs2d["cat"].prob
    assert p1.sum() == pytest.approx(1.0)
    assert np.allclose(p1, want, rtol=1e-9, atol=1e-15)
    # a half-seen cell is not treated as a fully seen one
    unseen = (f == 0) & (p0 > 0)
    ratio = (p1[partial] / p0[partial]) / (p1[unseen][0] / p0[unseen][0])
    assert np.allclose(ratio, (1 - f[partial]) + f[partial] * beta)
    assert np.all(ratio > beta + 0.04)


def test_a_local_search_is_kept_and_resumed_on_return(world):
    hs = make_search(world, local_max_steps=1)
    hs.planner = ScriptedPlanner([STAY, far_node, STAY, STAY])
    hs.update(Observation(START, world.detect(START)))
    request = hs.plan()
    assert isinstance(request, RegionRequest)
    answer(hs, world, request)
    agent = hs.active
    assert isinstance(agent, LocalSearchAgent)
    step(hs, world, hs.plan())  # one local step
    # Mark the local belief with a detection the local search hears (an unsolicited frame):
    # what it learns goes into the record, and a resume starts from there.
    seen = agent.camera.visible_volume(hs.camera_pose, agent.grid, agent.occupancy).coords
    seen = seen[agent.region[tuple(seen.T)]]
    mark = agent.grid.center(seen[len(seen) // 2][None], 0)[0]
    hs.update(Observation(hs.camera_pose, [Detection("cat", Box3D(mark, (0.05,) * 3))]))
    peak = agent.beliefs()["cat"].peak_position
    assert np.linalg.norm(np.subtract(peak, mark)) < 0.1
    away = hs.plan()  # the step budget is spent: back to the global planner, which moves away
    assert hs.active is None and isinstance(away, MoveAction) and away.action_id.startswith("g")
    assert np.linalg.norm(away.viewpoint.position[:2] - START.position[:2]) > 1.5
    step(hs, world, away)
    request2 = hs.plan()  # Stay over there: a new region, a new agent
    assert isinstance(request2, RegionRequest)
    answer(hs, world, request2)
    assert hs.active is not agent and len(hs.local_agents) == 2
    hs.active = None  # as if that local search had ended ...
    hs.update(Observation(START, world.detect(START)))  # ... and the robot came back
    resumed = hs.plan()  # Stay here again
    assert not isinstance(resumed, RegionRequest), (
        "the old local agent should be reused, not rebuilt"
    )
    assert hs.active is agent and len(hs.local_agents) == 2
    assert isinstance(resumed, MoveAction | FindAction) and not resumed.action_id.startswith("g")
    # its belief is the record's slice (what it learnt, and the frames taken since): the mark is
    # still there
    want = hs.area_belief.slice("cat", agent.grid, agent.region).dense(0)
    assert np.allclose(agent.octree_beliefs["cat"].dense(0), want, rtol=1e-9, atol=1e-15)
    assert agent.beliefs()["cat"].peak_position == peak


def test_a_resumed_local_search_skips_targets_found_since(world):
    """A kept local agent learns, when resumed, what was found while it waited: it neither
    searches for it nor Finds it (its last frame may still hold that target)."""
    two = (TargetSpec("cat", (0.1,) * 3), TargetSpec("dog", (0.1,) * 3))
    hs = make_search(world, targets=two, local_max_steps=1)
    hs.planner = ScriptedPlanner([STAY, STAY])
    hs.update(Observation(START, world.detect(START)))
    request = hs.plan()
    answer(hs, world, request)
    agent = hs.active
    assert set(agent.octree_beliefs) == {"cat", "dog"}
    ahead = START.position + 0.8 * START.rotation[:, 2]
    step(hs, world, hs.plan())
    hs.active = None  # the local search ended; meanwhile the dog was found elsewhere
    hs._found["dog"] = FoundObject("dog", tuple(ahead), hs.elapsed_s)
    agent._detected["dog"] = Detection("dog", Box3D(ahead, (0.1,) * 3))  # still in its frame
    agent.camera_pose = START
    resumed = hs.plan()
    assert hs.active is agent and "dog" in agent.found() and not agent.done
    assert not isinstance(resumed, FindAction), "Find for a target found elsewhere"


def test_unsolicited_frames_reach_the_active_local_search(world):
    hs = make_search(world)
    hs.planner = ScriptedPlanner([STAY])
    hs.update(Observation(START, world.detect(START)))
    answer(hs, world, hs.plan())
    agent = hs.active
    step(hs, world, hs.plan())  # a local step, reported
    before = len(agent.history)
    frame = yaw_pitch_pose(START.position, np.radians(150), np.radians(30))
    hs.update(Observation(frame, world.detect(frame)))  # no action id: a frame between actions
    assert len(agent.history) == before + 1 and agent.camera_pose == frame


def test_end_to_end_seeded_search_finds_the_target():
    result = run_trial(9)  # a lobby trial that needs a local search (under the table)
    assert result["success"], result
    assert result["total_s"] <= 180.0
    assert result["local_searches"] >= 1


def test_a_kept_local_belief_learns_from_frames_taken_while_inactive(world):
    hs = make_search(world)
    hs.planner = ScriptedPlanner([STAY, STAY])
    hs.update(Observation(START, world.detect(START)))
    request = hs.plan()
    answer(hs, world, request)
    agent = hs.active
    before = agent.octree_beliefs["cat"].dense(0)
    hs.active = None  # the local search ends; the global level takes a frame inside the region
    frame = yaw_pitch_pose([2.6, 1.2, 1.0], np.radians(60), np.radians(30))
    hs.update(Observation(frame))
    hs.update(Observation(START))
    hs.plan()  # Stay again: the same agent
    assert hs.active is agent
    after = agent.octree_beliefs["cat"].dense(0)
    seen = CAMERA.visible_volume(frame, agent.grid, agent.occupancy, surface=True).coords
    assert len(seen) > 100
    seen_mask = np.zeros(agent.region.shape, bool)
    seen_mask[tuple(seen.T)] = True
    has = before > 0
    ratio = after / np.where(has, before, 1.0)
    assert np.median(ratio[seen_mask & has]) < 0.5 * np.median(ratio[~seen_mask & has])


def test_the_same_view_twice_lowers_a_cell_only_as_far_as_what_is_left_of_its_column(world):
    """The 2D belief is the column marginal of a 3D belief: seeing the same voxels again lowers
    only them again, not the unseen rest of the column."""
    hs = make_search(world)
    p0 = hs.beliefs2d["cat"].prob
    pose = yaw_pitch_pose([2.5, 2.5, 0.6], np.radians(30), np.radians(25))
    f = visible_fraction(hs, pose)
    beta = config(SEED).local.detector.beta
    for _ in range(3):
        hs.update(Observation(pose))
    want = p0 * ((1 - f) + f * beta**3)  # per column: the unseen part, plus the seen part x beta^3
    want /= want.sum()
    assert np.allclose(hs.beliefs2d["cat"].prob, want, rtol=1e-9, atol=1e-15)
    compounding = p0 * ((1 - f) + f * beta) ** 3
    partial = (f > 0.2) & (f < 0.8)
    assert partial.any() and not np.allclose(
        want[partial], (compounding / compounding.sum())[partial]
    )


def test_a_support_prior_puts_the_2d_prior_where_the_surfaces_are(world):
    target = TargetSpec("cat", (0.1,) * 3, prior="support")
    hs = make_search(world, targets=(target,))
    p = hs.beliefs2d["cat"].prob
    # a cell under a table top holds the floor and the top: more than a bare floor cell
    table, bare = hs.region.cell_of(np.array([[1.3, 1.4, 0.0], [2.8, 2.2, 0.0]]))[0]
    assert p[tuple(table)] > 1.5 * p[tuple(bare)] > 0
