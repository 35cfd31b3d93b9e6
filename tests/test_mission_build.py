"""Mission -> LocalSearchConfig mapping, plugin checks, and a short run with the real local agent."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from mission_fakes import FakePlugin, ScriptedDriver

from genmos.geometry import Pose
from genmos.local3d.camera import FrustumCamera
from genmos.mission.build import (
    agent_config_from_dict,
    agent_config_from_yaml,
    agent_for,
    agent_spec_from_dict,
    agent_yaml,
    check_mission,
    local_config,
    resolve_paths,
)
from genmos.mission.schema import Mission, MissionError, load_mission, parse
from genmos.plugins import builtin
from genmos.plugins.manager import discover

FIXTURES = Path(__file__).parent / "fixtures" / "missions"


@pytest.fixture
def registry():
    ScriptedDriver.instances.clear()
    return discover(entry_points=False, plugins=[FakePlugin(), builtin])


def test_full_mission_maps_onto_local_search_config():
    c = agent_config_from_dict(load_mission(FIXTURES / "valid_full.yaml").model_dump())
    assert (c.octree_size, c.resolution, c.seed, c.occupancy_fill_height) == (16, 0.2, 7, True)
    assert c.region_box == ((0.0, 0.0, 0.0), (3.2, 3.2, 1.6)) and c.origin is None
    assert c.camera == FrustumCamera(fov=53, aspect=0.7, near=0.2, far=1.5)
    assert (c.detector.alpha, c.detector.beta) == (1e8, 0.2)
    vg = c.view_graph
    assert (vg.num_nodes, vg.num_candidates, vg.degree, vg.min_separation) == (8, 500, (2, 4), 0.5)
    assert (vg.resample_threshold, vg.height_range, vg.inflation, vg.score_level, vg.score_radius) == (
        0.3, (0.4, 1.0), 0.2, 1, 1.0,
    )  # fmt: skip
    p = c.planner
    assert (p.kind, p.num_sims, p.max_depth, p.exploration_const, p.discount, p.planning_time) == (
        "pouct", 100, 6, 500, 0.9, -1,
    )  # fmt: skip
    assert c.motion.speed == 0.5 and c.motion.turn_speed == pytest.approx(math.radians(45))
    assert c.find_angle_deg == 25
    cup, book = c.targets
    assert (cup.object_id, cup.size, cup.prior, cup.prior_params) == (
        "cup",
        (0.12, 0.12, 0.12),
        "occupancy",
        {},
    )
    assert book.prior == "groundtruth" and book.prior_params == {"position": [1.0, 2.0, 0.7]}


def test_defaults_match_the_dataclass_defaults():
    from genmos.local3d.config import LocalSearchConfig, TargetSpec

    c = agent_config_from_dict({"targets": [{"id": "cup"}]})
    d = LocalSearchConfig(targets=(TargetSpec("cup"),))
    assert c.view_graph == d.view_graph and c.planner == d.planner and c.detector == d.detector
    assert c.camera == d.camera and c.octree_size == d.octree_size and c.resolution == d.resolution
    assert (
        c.motion.turn_speed == pytest.approx(d.motion.turn_speed)
        and c.find_angle_deg == d.find_angle_deg
    )


def test_camera_and_area_can_come_from_the_robot():
    robot_camera = FrustumCamera(fov=45, aspect=1.5, near=0.1, far=3.0)
    cloud = np.array([[0.0, -1.0, 0.0], [2.0, 1.0, 1.5]])
    c = agent_config_from_dict(
        {"targets": [{"id": "a"}]}, camera=robot_camera, point_cloud=cloud, seed=9
    )
    assert (
        c.camera == robot_camera
        and c.region_box == ((0.0, -1.0, 0.0), (2.0, 1.0, 1.5))
        and c.seed == 9
    )
    explicit = agent_config_from_dict(
        {"targets": [{"id": "a"}], "search": {"camera": {"fov_deg": 70}}}, camera=robot_camera
    )
    assert explicit.camera.fov == 70  # the mission's camera wins


def test_hierarchical_mode_uses_the_local_octree_parameters():
    c = agent_config_from_dict(
        {
            "targets": [{"id": "a"}],
            "search": {
                "mode": "hierarchical",
                "hierarchical": {"local_octree_size": 16, "local_resolution": 0.2},
            },
        }
    )
    assert (c.octree_size, c.resolution) == (16, 0.2)


def test_bad_agent_config_raises_with_path():
    with pytest.raises(MissionError) as err:
        agent_config_from_dict(
            {"targets": [{"id": "a", "size": [1, 1, -1]}], "search": {"resolutoin": 0.1}}
        )
    assert err.value.errors == [
        "targets[0].size: expected 3 positive numbers in metres, got [1, 1, -1]",
        "search.resolutoin: unknown key; did you mean 'resolution'? allowed keys here: camera, detector_model, "
        "find_angle_deg, hierarchical, line_of_sight, mode, motion, occupancy_fill_height, octree_size, "
        "origin, planner, "
        "resolution, view_graph",
    ]
    with pytest.raises(MissionError, match="robot: required key is missing"):
        agent_config_from_dict(
            {"targets": [{"id": "a"}], "detector": {"plugin": "x"}}
        )  # a mission, incomplete


def test_yaml_round_trip_for_a_remote_server():
    spec = agent_spec_from_dict(
        {
            "targets": [{"id": "cup", "size": [0.1, 0.2, 0.3]}],
            "search": {"planner": {"kind": "greedy"}},
            "seed": 4,
        }
    )
    cam = FrustumCamera(fov=50, aspect=1.2, near=0.3, far=2.5)
    text = agent_yaml(spec, camera=cam)
    assert "robot" not in text
    a = agent_config_from_yaml(text.encode())
    b = agent_config_from_dict(spec.model_dump(), camera=cam)
    assert a == b and a.camera == cam and a.planner.kind == "greedy" and a.seed == 4
    with pytest.raises(MissionError, match="YAML syntax error"):
        agent_config_from_yaml(b"targets: [")


def test_check_mission_reports_plugins_and_params(registry, tmp_path):
    m = parse(
        {
            "robot": {"plugin": "spot"},
            "detector": {"plugin": "near"},
            "targets": [
                {"id": "a", "prior": "groundtruth"},
                {"id": "b", "prior": "magic"},
                {"id": "c", "prior": {"name": "from-file", "params": {"path": "nope.npy"}}},
                {"id": "d", "prior": {"name": "occupancy", "params": {"weight": 10}}},
            ],
            "area": {"point_cloud": "map.pcd"},
        },
        Mission,
    )
    problems = check_mission(resolve_paths(m, tmp_path), registry)
    assert problems[0] == (
        f"area.point_cloud: {(tmp_path / 'map.pcd').resolve()}: no such file; "
        "give a .npy/.pcd/.ply file, 'robot', 'none' or 'explore'"
    )
    assert problems[1].startswith(
        "robot.plugin: no robot driver named 'spot' is installed; installed robot drivers: scripted"
    )
    assert (
        problems[2]
        == "targets[0].prior.params: prior 'groundtruth': needs params.position: [x, y, z] (world, metres)"
    )
    assert problems[3].startswith(
        "targets[1].prior.name: no prior named 'magic' is installed; installed priors: from-file"
    )
    assert (
        problems[4].startswith("targets[2].prior.params: prior 'from-file': file '")
        and str(tmp_path) in problems[4]
    )
    assert len(problems) == 5


def test_plugin_priors_are_dispatched_per_target(registry, tmp_path):
    a, b = np.ones((4, 4, 4)), np.ones((4, 4, 4))
    a[0, 0, 0], b[3, 3, 3] = 9.0, 5.0
    np.save(tmp_path / "a.npy", a)
    np.save(tmp_path / "b.npy", b)
    m = parse(
        {
            "robot": {"plugin": "scripted"}, "detector": {"plugin": "near"},
            "targets": [
                {"id": "a", "prior": {"name": "from-file", "params": {"path": "a.npy"}}},
                {"id": "b", "prior": {"name": "from-file", "params": {"path": "b.npy"}}},
                {"id": "c", "prior": "occupancy"},
            ],
            "area": {"bounds": {"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]}},
            "search": {"octree_size": 4},
        },
        Mission,
    )  # fmt: skip
    m = resolve_paths(m, tmp_path)
    assert check_mission(m, registry) == []
    # one prior name, two targets, two files: each target's belief is its own file's
    agent = agent_for(m, local_config(m), None, Pose([0.2, 0.2, 0.3]), registry)
    for oid, values in (("a", a), ("b", b)):
        assert np.allclose(agent.octree_beliefs[oid].dense(0), values / values.sum())
    assert np.allclose(agent.octree_beliefs["c"].dense(0), 1 / 64)  # occupancy, empty map


def test_short_run_with_the_real_local_agent(registry, tmp_path):
    """The wiring end to end: the runner, make_agent, LocalSearchAgent, a plugin prior."""
    from genmos.mission.report import write_report
    from genmos.mission.runner import run_mission

    np.savez(tmp_path / "p.npz", points=[[1.0, 1.0, 0.5]], values=[50.0])
    m = parse(
        {
            "robot": {"plugin": "scripted", "params": {"move_s": 1.0}},
            "detector": {"plugin": "near"},
            "targets": [{"id": "cup", "prior": "occupancy"}, {"id": "book", "prior": {"name": "from-file", "params": {"path": "p.npz"}}}],
            "area": {"bounds": {"min": [0, 0, 0], "max": [3.2, 3.2, 1.6]}},
            "search": {"octree_size": 16, "resolution": 0.2, "planner": {"kind": "greedy"},
                       "view_graph": {"num_nodes": 6, "num_candidates": 200}},
            "budget": {"steps": 3},
        },
        Mission,
    )  # fmt: skip
    result = run_mission(resolve_paths(m, tmp_path), registry=registry, poll_s=0.01)
    assert result.stats.steps == 3 and "step budget" in result.message, result.message
    assert type(result.agent).__name__ == "LocalSearchAgent"
    assert set(result.stats.beliefs) == {"cup", "book"}
    assert ScriptedDriver.instances[0].closed == 1
    names = {p.name for p in write_report(result, tmp_path / "r")}
    assert names == {"report.json", "belief_map.png", "belief_slices.png"}


def test_hierarchical_mission_survives_a_dump_and_reload():
    m = load_mission(FIXTURES / "valid_hierarchical.yaml")
    again = parse(m.model_dump(), Mission)
    assert again == m
    c = agent_config_from_dict(m.model_dump())
    assert (c.octree_size, c.resolution) == (16, 0.15)


def test_hierarchical_section_maps_onto_hierarchical_config():
    config_mod = pytest.importorskip(
        "genmos.global2d.config", reason="the hierarchical search has not landed"
    )
    from genmos.mission.build import hierarchical_config, local_config
    from genmos.mission.schema import Hierarchical

    # the schema's defaults are the dataclass's
    spec = agent_spec_from_dict({"targets": [{"id": "cat"}], "search": {"mode": "hierarchical"}})
    mapped = hierarchical_config(spec, local_config(spec))
    default = config_mod.HierarchicalConfig(targets=mapped.targets, local=mapped.local)
    assert mapped == default
    assert set(Hierarchical.model_fields) - {"local_octree_size", "local_resolution"} <= {
        f.name for f in __import__("dataclasses").fields(config_mod.HierarchicalConfig)
    }
    # and every value set in a mission arrives
    m = load_mission(FIXTURES / "valid_hierarchical.yaml")
    h = hierarchical_config(m, local_config(m))
    assert h.cell_size == 0.25 and h.area_box == ((-5.0, -5.0, 0.0), (5.0, 5.0, 2.0))
    assert (h.local.octree_size, h.local.resolution) == (16, 0.15) and h.targets[
        0
    ].object_id == "cat"
