"""The belief of record of a hierarchical search (#14 defects 2, 5, 6): a frame folded into the
area's 3D belief counts only what the camera saw; the local search's belief is a slice of it, so
its column marginal and the 2D belief agree over the local box frame after frame; plugin priors
reach the local searches."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_hierarchy import (  # noqa: F401
    SEED,
    START,
    ScriptedPlanner,
    answer,
    full_cells,
    local_marginal,
    make_search,
    world,
)

from genmos.agent import FindAction, MoveAction, Observation, RegionRequest
from genmos.bench.hier import CAMERA, config
from genmos.geometry import Box3D, yaw_pitch_pose
from genmos.global2d.hierarchy import HierarchicalSearch
from genmos.local3d.config import TargetSpec
from genmos.local3d.observation import Detection
from genmos.planning.pomdp import STAY

POSE = yaw_pitch_pose([2.5, 2.5, 0.6], np.radians(30), np.radians(25))


def expected_2d(hs: HierarchicalSearch, log3d: np.ndarray, factor: np.ndarray) -> np.ndarray:
    """The column marginal of exp(log3d) * factor, normalised, brute force over the voxels."""
    mass = np.where(np.isfinite(log3d), np.exp(log3d - log3d[np.isfinite(log3d)].max()), 0.0)
    per_cell = hs.columns.project(mass * factor)
    return (per_cell / per_cell.sum()).reshape(hs.region.shape)


def seen_mask(hs: HierarchicalSearch, pose) -> np.ndarray:
    volume = hs.map_occ.visible_volume(CAMERA, pose, surface=True)
    seen = np.zeros(hs.map_grid.shape, bool)
    seen[tuple(volume.coords.T)] = True
    return seen


def box_mask(hs: HierarchicalSearch, box: Box3D) -> np.ndarray:
    m = np.zeros(hs.map_grid.shape, bool)
    m[tuple(hs.map_grid.box_voxels(box.min, box.max).T)] = True
    return m


# ----------------------------------------------------------------------------- defect 2
def test_a_box_detection_raises_only_its_seen_voxels(world):  # noqa: F811
    hs = make_search(world)
    log3d = hs.area_belief.log3d["cat"].copy()
    det = config(SEED).local.detector
    box = Box3D([3.05, 2.85, 0.3], [0.3] * 3)  # in view, partly hidden
    seen, inside = seen_mask(hs, POSE), box_mask(hs, box)
    assert (seen & inside).any() and (inside & ~seen).any()
    hs.update(Observation(POSE, [Detection("cat", box)]))
    factor = np.where(seen & inside, det.alpha, np.where(seen, det.beta, 1.0))
    want = expected_2d(hs, log3d, factor)
    assert np.allclose(hs.beliefs2d["cat"].prob, want, rtol=1e-9, atol=1e-15)


def test_a_box_behind_the_camera_does_not_raise_its_cell(world):  # noqa: F811
    hs = make_search(world)
    p0 = hs.beliefs2d["cat"].prob
    behind = POSE.position - 1.0 * POSE.rotation[:, 2]
    behind[2] = 0.3
    box = Box3D(behind, [0.1] * 3)
    assert not (seen_mask(hs, POSE) & box_mask(hs, box)).any()
    cell = tuple(hs.region.cell_of(behind[None])[0][0])
    hs.update(Observation(POSE, [Detection("cat", box)]))
    hs2 = make_search(world)
    hs2.update(Observation(POSE))  # the same frame with nothing detected
    p1 = hs.beliefs2d["cat"].prob
    assert p1[cell] < 0.01, f"the unseen box took its cell from {p0[cell]:.4f} to {p1[cell]:.4f}"
    assert np.allclose(p1, hs2.beliefs2d["cat"].prob, rtol=1e-12, atol=0)
    assert hs._detected == {}, "a box nobody saw is no detection for a global Find"


def test_a_label_only_detection_raises_only_the_seen_part_of_each_column(world):  # noqa: F811
    hs = make_search(world)
    log3d = hs.area_belief.log3d["cat"].copy()
    seen = seen_mask(hs, POSE)
    hs.update(Observation(POSE, [Detection("cat")]))
    want = expected_2d(hs, log3d, np.where(seen, config(SEED).local.detector.alpha, 1.0))
    assert np.allclose(hs.beliefs2d["cat"].prob, want, rtol=1e-9, atol=1e-15)


# ----------------------------------------------------------------------------- defect 5
def random_frame(agent, rng: np.random.Generator):
    lo = agent.grid.lo
    pos = lo + rng.uniform([0.4, 0.4, 0.5], [2.8, 2.8, 1.3])
    pose = yaw_pitch_pose(pos, rng.uniform(0, 2 * np.pi), rng.uniform(0.0, 0.9))
    kind = rng.integers(4)
    if kind == 0:
        return pose, []
    if kind == 1:
        return pose, [Detection("cat")]
    ahead = pos + rng.uniform(0.4, 1.2) * pose.rotation[:, 2]
    ahead[2] = max(ahead[2], 0.05)
    return pose, [Detection("cat", Box3D(ahead, [rng.uniform(0.1, 0.4)] * 3))]


@pytest.mark.parametrize("prior", ["uniform", "support"])
def test_local_and_2d_beliefs_agree_over_the_local_box_for_20_random_frames(world, prior):  # noqa: F811
    hs = make_search(world, targets=(TargetSpec("cat", (0.1,) * 3, prior),), local_max_steps=50)
    hs.planner = ScriptedPlanner([STAY])
    hs.update(Observation(START, world.detect(START)))
    request = hs.plan()
    assert isinstance(request, RegionRequest)
    answer(hs, world, request)
    agent = hs.active
    full = full_cells(hs, agent)
    assert full.sum() >= 50
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(20):
        pose, dets = random_frame(agent, rng)
        hs.update(Observation(pose, dets))  # unsolicited frames reach the active local search
        assert hs.active is agent
        got = local_marginal(hs, agent, "cat")[full]
        want = hs.beliefs2d["cat"].prob.ravel()[full]
        got, want = got / got.sum(), want / want.sum()
        worst = max(worst, float(np.max(np.abs(got - want) / np.maximum(want, 1e-300))))
        assert np.allclose(got, want, rtol=1e-9, atol=1e-15)
    assert worst <= 1e-9


def test_a_resumed_local_search_starts_from_the_record(world):  # noqa: F811
    """Frames taken while a local search waits reach its belief through the record."""
    hs = make_search(world, local_max_steps=1)
    hs.planner = ScriptedPlanner([STAY, STAY])
    hs.update(Observation(START, world.detect(START)))
    answer(hs, world, hs.plan())
    agent = hs.active
    hs.active = None  # the local search ends; the global level takes a frame inside its region
    hs.update(Observation(yaw_pitch_pose([2.6, 1.2, 1.0], np.radians(60), np.radians(30))))
    hs.update(Observation(START))
    action = hs.plan()  # Stay again: the same agent, resumed
    assert hs.active is agent and isinstance(action, MoveAction | FindAction)
    want = hs.area_belief.slice("cat", agent.grid, agent.region).dense(0)
    assert np.allclose(agent.octree_beliefs["cat"].dense(0), want, rtol=1e-9, atol=1e-15)


# ----------------------------------------------------------------------------- defect 6
def test_a_plugin_prior_reaches_the_first_local_search(world, tmp_path):  # noqa: F811
    spot = np.array([3.05, 1.45, 0.45])
    np.savez(tmp_path / "p.npz", points=[spot], values=[1e5])
    target = TargetSpec("cat", (0.1,) * 3, "from-file", {"path": str(tmp_path / "p.npz")})
    hs = HierarchicalSearch(replace(config(SEED), targets=(target,)), world.points, START)
    p = hs.beliefs2d["cat"].prob
    assert np.unravel_index(np.argmax(p), p.shape) == tuple(hs.region.cell_of(spot[None])[0][0])
    hs.planner = ScriptedPlanner([STAY])
    hs.update(Observation(START, []))
    answer(hs, world, hs.plan())  # the first Stay: the local search is made
    local = hs.plan()
    assert isinstance(local, MoveAction | FindAction) and hs.last_stats["level"] == "local"
    peak = hs.active.beliefs()["cat"].peak_position
    assert np.linalg.norm(np.subtract(peak, spot)) < 0.1


def test_mission_hierarchical_agents_get_the_plugin_priors(tmp_path):
    from genmos.bench.hier import lobby_boxes
    from genmos.mission.build import agent_for, agent_spec_from_dict, local_config
    from genmos.plugins import builtin
    from genmos.plugins.manager import discover
    from genmos.scene import boxes_points

    np.savez(tmp_path / "p.npz", points=[[3.05, 1.45, 0.45]], values=[1e5])
    spec = agent_spec_from_dict(
        {
            "targets": [
                {
                    "id": "cat",
                    "prior": {"name": "from-file", "params": {"path": str(tmp_path / "p.npz")}},
                }
            ],
            "area": {"bounds": {"min": [0, 0, 0], "max": [5, 5, 1.5]}},
            "search": {"mode": "hierarchical"},
        }
    )
    registry = discover(entry_points=False, plugins=[builtin])
    agent = agent_for(spec, local_config(spec), boxes_points(lobby_boxes(), 0.05), START, registry)
    assert isinstance(agent, HierarchicalSearch) and agent.registry is registry
    p = agent.beliefs2d["cat"].prob  # the file's spot holds the peak
    assert np.unravel_index(np.argmax(p), p.shape) == tuple(
        agent.region.cell_of(np.array([[3.05, 1.45, 0.45]]))[0][0]
    )
