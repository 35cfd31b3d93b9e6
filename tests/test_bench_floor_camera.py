"""``genmos bench floor --camera-far / --camera-fov`` (#15): the camera's range and field of
view reach the world (detector, coverage, explore frames) and both planners at every level,
the detector's map holds every view that could see the cat, and bad values are clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_bench_floor_frames import two_rooms
from test_frontier import make_floor

from genmos.agent import MoveAction, Observation
from genmos.bench import floor as bench_floor
from genmos.bench import hier
from genmos.cli import build_parser, main
from genmos.geometry import look_at


# ----------------------------------------------------------------------------- the camera
def test_the_default_camera_is_the_hand_camera():
    assert bench_floor.floor_camera() == hier.CAMERA
    assert bench_floor.floor_camera(1.5, 53.0) == hier.CAMERA
    # the hand camera's detector map stays today's: 128 voxels of 0.05 m (a 6.4 m cube)
    assert bench_floor.detector_cells(hier.CAMERA) == 128


def test_the_camera_takes_the_range_and_field_of_view_and_keeps_the_rest():
    cam = bench_floor.floor_camera(3.0, 70.0)
    assert (cam.far, cam.fov) == (3.0, 70.0)
    assert (cam.near, cam.aspect) == (hier.CAMERA.near, hier.CAMERA.aspect)


@pytest.mark.parametrize(
    "far, fov", [(1.5, 53.0), (3.0, 53.0), (4.0, 53.0), (2.0, 20.0), (4.0, 80.0)]
)
def test_the_detector_map_holds_every_pose_that_could_see_the_cat(far, fov):
    # brute force: the cat at each far-plane corner of the frustum (the farthest a seen point
    # can be) of a camera looking every way; the camera and the segment to the cat lie inside
    # the map around the cat (so every line of sight is tested on the map)
    cam = bench_floor.floor_camera(far, fov)
    n = bench_floor.detector_cells(cam)
    half = n * bench_floor.DETECTOR_VOXEL_M / 2
    rng = np.random.default_rng(0)
    cat = np.array([0.0, 0.0, 0.051])
    for _ in range(50):
        pose = look_at(rng.uniform(-1, 1, 3) + [0, 0, 1.0], rng.uniform(-1, 1, 3))
        corners = cam.corners(pose)[4:]  # the far plane's
        for c in corners:
            eye = pose.position - c + cat  # the camera where the cat sits at this corner
            assert np.all(np.abs(eye[:2] - cat[:2]) < half - 0.05)
        assert np.linalg.norm(corners - pose.position, axis=1).max() <= (
            bench_floor.camera_reach(cam) + 1e-9
        )
    assert n & (n - 1) == 0 and n <= 256


def test_the_world_sizes_its_detector_map_for_the_camera():
    world = two_rooms(seed=0)
    assert world.grid.size == 128 and world.camera == hier.CAMERA
    far = bench_floor.floor_camera(4.0, 80.0)
    floor = make_floor(8.0, 4.0, door_x=4.0)
    world = bench_floor.FloorWorld(
        floor, np.array([6.5, 3.0, 0.051]), "spot", np.random.default_rng(0), camera=far
    )
    assert world.camera is far and world.grid.size == bench_floor.detector_cells(far) == 256


def plain_view(far: float):
    """A world with the cat on the floor of an empty 8 x 4 m room and a camera 2.5 m from it,
    at 1 m height, looking straight at it."""
    cat = np.array([5.0, 2.0, 0.051])
    dx = np.sqrt(2.5**2 - (1.0 - cat[2]) ** 2)
    pose = look_at([cat[0] - dx, cat[1], 1.0], cat)
    floor = make_floor(8.0, 4.0)
    cam = bench_floor.floor_camera(far)
    world = bench_floor.FloorWorld(floor, cat, "spot", np.random.default_rng(1), camera=cam)
    return world, pose


def test_a_cat_at_2_5_m_in_plain_view_is_detected_with_far_3_not_with_1_5():
    near, pose = plain_view(1.5)
    far, _ = plain_view(3.0)
    assert np.linalg.norm(pose.position - far.target) == pytest.approx(2.5)
    assert not near.camera.sees(pose, near.grid, near.occupancy, near.target[None])[0]
    assert far.camera.sees(pose, far.grid, far.occupancy, far.target[None])[0]
    hits_near = sum(bool(near.detect(pose)) for _ in range(40))
    hits_far = sum(bool(far.detect(pose)) for _ in range(40))
    assert hits_near == 0
    assert hits_far >= 34  # it misses 5% of the time: 38 expected, 34 or fewer p < 0.01


def test_a_longer_camera_covers_more_floor_and_its_frames_show_more_points():
    near, pose = plain_view(1.5)
    far, _ = plain_view(3.0)
    # coverage counts the start's frame already; the same pose's frame adds more with far 3
    assert far.covered_m2 > near.covered_m2
    a, b = near.frame_points(pose), far.frame_points(pose)
    assert len(b) > len(a) > 0
    assert np.linalg.norm(a[:, :2] - pose.position[:2], axis=1).max() <= 1.5
    assert np.linalg.norm(b[:, :2] - pose.position[:2], axis=1).max() > 2.0


# ----------------------------------------------------------------------------- both planners
@pytest.mark.parametrize("planner", ["pouct", "frontier"])
def test_the_camera_reaches_both_planners(planner):
    world = two_rooms(seed=2)
    cam = bench_floor.floor_camera(3.0, 60.0)
    agent = bench_floor.make_agent(planner, world.floor, 2, camera=cam)
    assert agent.camera == cam and agent.config.local.camera == cam
    default = bench_floor.make_agent(planner, world.floor, 2)
    assert default.camera == hier.CAMERA
    if planner == "pouct":
        # the local searches it starts take it too
        pose = world.floor.start
        for _ in range(6):
            action = agent.plan()
            if isinstance(action, MoveAction):
                pose = action.viewpoint
            agent.update(Observation(pose, [], action_id=action.action_id))
            if agent.local_agents:
                break
        assert agent.local_agents
        assert all(a.camera == cam for a in agent.local_agents.values())


def test_run_trial_gives_the_same_camera_to_the_world_and_the_agent(monkeypatch):
    seen = {}

    def fake_search(world, agent, budget, max_steps, frame_every_s):
        seen["world"], seen["agent"] = world.camera, agent.camera
        return {"success": False}

    floor = make_floor(8.0, 4.0, door_x=4.0)
    floor.spots.append(("spot", np.array([6.5, 3.0, 0.0])))
    monkeypatch.setattr(bench_floor, "floor_for_trial", lambda area, seed: floor)
    monkeypatch.setattr(bench_floor, "search", fake_search)
    r = bench_floor.run_trial(100, "frontier", "prior", 0, camera_far=2.5, camera_fov=60.0)
    assert seen["world"] == seen["agent"] == bench_floor.floor_camera(2.5, 60.0)
    assert (r["camera_far"], r["camera_fov"]) == (2.5, 60.0)
    r = bench_floor.run_trial(100, "pouct", "prior", 0)
    assert seen["world"] == seen["agent"] == hier.CAMERA
    assert (r["camera_far"], r["camera_fov"]) == (1.5, 53.0)


def test_a_seeded_search_with_a_longer_camera_is_deterministic():
    cam = bench_floor.floor_camera(3.0)
    runs = []
    for _ in range(2):
        world = two_rooms(seed=3)
        world = bench_floor.FloorWorld(
            world.floor, world.target, "spot", np.random.default_rng(3), camera=cam
        )
        agent = bench_floor.make_agent("pouct", world.floor, 3, camera=cam)
        runs.append(bench_floor.search(world, agent, 600.0, 5, poses=True, frame_every_s=1.0))
    a, b = runs
    assert len(a["poses"]) >= 2
    assert a["steps"] == b["steps"] and a["poses"] == b["poses"]
    assert a["length_m"] == b["length_m"] and a["area_covered_m2"] == b["area_covered_m2"]


# ----------------------------------------------------------------------------- the command
@pytest.mark.parametrize("text", ["0.2", "0.1", "-1", "nan", "inf", "4.5", "x"])
def test_camera_far_errors_name_the_option(text, capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(["bench", "floor", "--camera-far", text])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--camera-far" in err and "expected metres in (0.2, 4]" in err
    assert "Traceback" not in err


@pytest.mark.parametrize("text", ["10", "90", "nan", "y"])
def test_camera_fov_errors_name_the_option(text, capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["bench", "floor", "--camera-fov", text])
    err = capsys.readouterr().err
    assert "--camera-fov" in err and "expected vertical degrees in [20, 80]" in err


def test_the_api_rejects_bad_cameras_before_any_trial():
    with pytest.raises(ValueError, match="--camera-far"):
        bench_floor.run(camera_far=float("nan"), trials=0)
    with pytest.raises(ValueError, match="--camera-far"):
        bench_floor.run_trial(100, "pouct", "prior", 0, camera_far=0.2)
    with pytest.raises(ValueError, match="--camera-fov"):
        bench_floor.run(camera_fov=100.0, trials=0)


def test_the_options_parse_and_default_to_the_hand_camera():
    args = build_parser().parse_args(["bench", "floor"])
    assert args.camera_far is None and args.camera_fov is None
    args = build_parser().parse_args(["bench", "floor", "--camera-far", "3", "--camera-fov", "60"])
    assert (args.camera_far, args.camera_fov) == (3.0, 60.0)


def test_the_bench_records_and_shows_the_camera_and_the_frame_period(tmp_path, capsys):
    out = tmp_path / "floor.json"
    argv = ["bench", "floor", "--area", "50", "--trials", "1", "--planner", "frontier"]
    assert main([*argv, "--camera-far", "2.5", "--frame-every", "1.5", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    (row,) = result["rows"]
    (trial,) = result["per_trial"]
    assert trial["error"] is None
    assert row["camera_far"] == trial["camera_far"] == 2.5
    assert row["camera_fov"] == trial["camera_fov"] == 53.0
    assert row["frame_every_s"] == trial["frame_every_s"] == 1.5
    shown = " ".join(capsys.readouterr().out.split())
    assert "camera 53 deg 0.2-2.5 m" in shown
    assert "a frame every 1.5 s of a move" in shown
