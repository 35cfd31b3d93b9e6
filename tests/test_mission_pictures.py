"""The report's pictures: their geometry exactly (marginals, slice heights, step labels), the
hierarchical 3D belief they draw, and the files (size, frames) on a scripted run."""

from __future__ import annotations

import numpy as np
import pytest
from mission_fakes import FakeAgent, FakePlugin, ScriptedDriver

from genmos.mission import agentview
from genmos.mission.pictures import (
    BeliefHistory,
    belief_rgba,
    marginal_2d,
    mass_window,
    slice_heights,
    step_groups,
)
from genmos.mission.report import write_report
from genmos.mission.runner import run_mission
from genmos.mission.schema import Mission, parse
from genmos.plugins import manager


def test_marginal_sums_columns_exactly():
    c = np.array([[0.05, 0.05, 0.05], [0.05, 0.05, 0.95], [0.15, 0.05, 0.05], [0.95, 0.95, 0.5]])
    v = agentview.Voxels(c, 0.1, np.array([0.1, 0.2, 0.3, 0.4]))
    img, extent = marginal_2d(v, np.zeros(3), np.ones(3))
    assert img.shape == (10, 10) and extent == (0.0, 1.0, 0.0, 1.0)
    assert img[0, 0] == pytest.approx(0.3) and img[0, 1] == pytest.approx(0.3)
    assert img[9, 9] == pytest.approx(0.4) and img.sum() == pytest.approx(1.0)


def test_slices_are_the_layers_with_most_mass_low_to_high():
    z = np.array([0.05, 0.15, 0.25, 0.35, 0.85, 0.85])
    c = np.column_stack([np.full(6, 0.5), np.linspace(0.1, 0.9, 6), z])
    v = agentview.Voxels(c, 0.1, np.array([0.05, 0.1, 0.05, 0.2, 0.3, 0.3]))
    got = slice_heights(v, 2)
    assert [h for h, _ in got] == [0.35, 0.85]  # not z = 0: the mass is high
    assert [s for _, s in got] == pytest.approx([0.2, 0.6])
    assert slice_heights(agentview.Voxels.empty()) == []


def test_step_labels_group_the_steps_taken_at_one_place():
    path = np.array([[0, 0, 1], [1, 0, 1], [1.05, 0, 1], [2, 0, 1], [1, 0.02, 1], [3, 0, 1]])
    got = step_groups(path, [0, 1, 2, 3, 4, 5])
    assert [t for _, t in got] == ["0", "1-2, 4", "3", "5"]
    many = np.zeros((12, 3))
    assert step_groups(many, list(range(0, 24, 2)))[0][1] == "0, 2, 4, ..."


def test_belief_colours_fade_out_where_the_belief_is_low():
    rgba = belief_rgba(np.array([[0.0, 1e-5, 0.01, 0.5, 1.0]]))
    alpha = rgba[0, :, 3]
    assert alpha[0] == 0 and alpha[1] == 0  # below 1e-3 of the peak: the floor plan shows
    assert np.all(np.diff(alpha[1:]) > 0) and alpha[-1] == pytest.approx(0.95)


def test_mass_window_holds_the_mass_and_stays_in_the_area():
    c = np.array([[1.0, 1.0, 0.5], [1.2, 1.1, 0.5], [4.9, 4.9, 0.5]])
    v = agentview.Voxels(c, 0.1, np.array([0.6, 0.395, 0.005]))
    lo, hi = mass_window(v, np.zeros(3), np.full(3, 5.0), share=0.99, pad=0.5, min_side=2.0)
    assert np.all(lo <= [1.0, 1.0]) and np.all(hi >= [1.2, 1.1])
    assert np.allclose(hi - lo, 2.0) and np.all(lo >= 0)


def test_hierarchical_3d_belief_has_the_2d_belief_as_its_column_marginal():
    from dataclasses import replace

    from genmos.bench.hier import config, make_lobby
    from genmos.geometry import yaw_pitch_pose
    from genmos.global2d.hierarchy import HierarchicalSearch
    from genmos.local3d.config import TargetSpec

    world = make_lobby(1)
    start = yaw_pitch_pose([2.8, 0.45, 1.0], np.radians(90), np.radians(20))
    cfg = replace(config(1), targets=(TargetSpec("cat", (0.1,) * 3),))
    hs = HierarchicalSearch(cfg, world.points, start)
    vox = agentview.belief_3d(hs, "cat")
    assert vox.values.sum() == pytest.approx(1.0) and vox.size == hs.map_grid.resolution
    cells, inside = hs.region.cell_of(vox.centres)
    per_cell = np.zeros(hs.region.shape)
    np.add.at(per_cell, tuple(cells[inside].T), vox.values[inside])
    assert np.allclose(per_cell, hs.beliefs2d["cat"].prob, atol=1e-9)
    # and the heights that hold it are not only z = 0
    assert len({round(z, 3) for z, _ in slice_heights(vox, 4)}) == 4


def mission() -> Mission:
    return parse(
        {
            "name": "pics",
            "robot": {"plugin": "scripted", "call_timeout_s": 0.5},
            "detector": {"plugin": "near"},
            "targets": [{"id": "cup"}],
            "area": {"bounds": {"min": [0, 0, 0], "max": [3, 3, 1.5]}},
        },
        Mission,
    )


def test_pictures_are_written_big_enough_and_the_animation_has_a_frame_a_step(tmp_path):
    import imageio.v3 as iio

    ScriptedDriver.instances.clear()
    registry = manager.discover(entry_points=False, plugins=[FakePlugin()])
    history = BeliefHistory()

    def factory(mission, registry, point_cloud, camera_pose, camera, seed):
        return FakeAgent([t.id for t in mission.targets])

    result = run_mission(
        mission(), registry=registry, agent_factory=factory, poll_s=0.01, observers=[history]
    )
    result.scene = [("box", np.array([1.5, 1.5, 0.0]), np.array([2.5, 2.0, 0.4]))]
    files = {p.name: p for p in write_report(result, tmp_path)}
    assert {"belief_map.png", "belief_slices.png", "search.gif"} <= set(files)
    assert "third_person.png" not in files  # not a simulated robot
    for name in ("belief_map.png", "belief_slices.png"):
        h, w = iio.imread(files[name]).shape[:2]
        assert w >= 900 and h >= 400, (name, w, h)
    frames = iio.imread(files["search.gif"], index=None)
    assert len(frames) == result.stats.steps + 1 == len(history.frames)  # the start + each step
    assert frames.shape[2] >= 700
    assert not np.array_equal(frames[0], frames[-1])


def test_coarse_level_reads_at_most_32_a_side():
    from genmos.local3d.grid import VoxelGrid

    class Local:
        octree_beliefs: dict = {}

        def __init__(self, size):
            self.grid = VoxelGrid((0, 0, 0), 0.1, size)

    assert [agentview.coarse_level(Local(n)) for n in (16, 32, 64, 128)] == [0, 0, 1, 2]
    assert agentview.coarse_level(object()) == 0  # no octree: a remote agent
