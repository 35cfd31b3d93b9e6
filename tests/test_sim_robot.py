"""The simulated robot driver: time accounting, failing moves, frames, point clouds, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from fixture_helpers import connected

from genmos.geometry import Box3D, Pose, look_at, yaw_pitch_pose
from genmos.local3d.camera import FrustumCamera
from genmos.plugins.interfaces import MoveStatus, RobotError
from genmos.sim.robot import SimRobotDriver, rotation_angle


@pytest.fixture(scope="module")
def robot():
    yield from connected(SimRobotDriver({"world": "lobby", "distractors": 0}))


@pytest.fixture
def fresh():
    drivers = []

    def make(**params):
        d = SimRobotDriver({"world": "lobby", "distractors": 0, **params})
        d.connect()
        drivers.append(d)
        return d

    yield make
    for d in drivers:
        d.close()


# --- time accounting -------------------------------------------------------------------------------


def test_pure_turn_costs_angle_over_turn_speed(fresh):
    robot = fresh()
    pose = robot.camera_pose()
    t0 = robot.clock()
    yaw = np.pi / 2 + np.pi / 2  # start heading is north (90 deg); turn to west
    result = robot.move_to(yaw_pitch_pose(pose.position, yaw, np.radians(20.0)))
    assert result.ok, result.message
    assert result.elapsed_s == pytest.approx((np.pi / 2) / 0.87, rel=1e-6)
    assert robot.clock() - t0 == pytest.approx(result.elapsed_s)
    assert robot.moves[-1].walk_m == 0.0


def test_straight_walk_costs_distance_over_speed(fresh):
    # no arm reach: the base stands under the camera, so it walks the full distance
    robot = fresh(arm_reach=0.03, start=[2.425, 2.275, 1.0, 0.0, 0.0])
    pose = robot.camera_pose()
    target = Pose(pose.position + [0.9, 0.0, 0.0], pose.quaternion)  # 0.9 m east, same orientation
    result = robot.move_to(target)
    assert result.ok, result.message
    assert robot.moves[-1].walk_m == pytest.approx(0.9, abs=1e-9)
    assert result.elapsed_s == pytest.approx(0.9 / 1.0)
    assert robot.distance_walked == pytest.approx(0.9)


def test_walk_goes_around_furniture_and_time_adds_up(fresh):
    robot = fresh(arm_reach=0.03, start=[2.775, 0.475, 1.0, 90.0, 20.0])
    # to the west side of the table: the table (x 0.55-2.05, y 0.9-1.9) is in the way
    goal = yaw_pitch_pose((0.275, 2.425, 1.0), np.pi / 2, np.radians(20.0))
    result = robot.move_to(goal)
    assert result.ok, result.message
    rec = robot.moves[-1]
    straight = np.hypot(2.775 - 0.275, 2.425 - 0.475)
    assert rec.walk_m > straight + 0.1, "the path detours around the table"
    assert result.elapsed_s == pytest.approx(rec.walk_m / 1.0 + rec.turn_rad / 0.87)
    assert robot.clock() == pytest.approx(sum(m.elapsed_s for m in robot.moves))


def test_speeds_are_configurable(fresh):
    robot = fresh(linear_speed=0.5, angular_speed=0.5)
    pose = robot.camera_pose()
    result = robot.move_to(yaw_pitch_pose(pose.position, np.pi, np.radians(20.0)))
    assert result.elapsed_s == pytest.approx((np.pi / 2) / 0.5)


def test_arm_reach_saves_walking(robot):
    # the camera 0.6 m away: within reach, so the base need not move
    pose = robot.camera_pose()
    result = robot.move_to(Pose(pose.position + [0.6, 0.0, 0.0], pose.quaternion))
    assert result.ok and robot.moves[-1].walk_m == 0.0


# --- failures are reported, not raised -----------------------------------------------------------


@pytest.mark.parametrize(
    "eye, words",
    [
        ((2.5, 2.5, 1.6), "height"),
        ((2.5, 2.5, 0.1), "height"),
        ((5.5, 2.5, 1.0), "outside the room"),
        ((1.3, 1.4, 0.6), "table"),  # inside the table top
        ((1.4, 4.0, 0.35), "couch"),  # inside the couch seat
    ],
    ids=["too-high", "too-low", "outside", "in-table", "in-couch"],
)
def test_unreachable_viewpoints_fail_with_a_reason(robot, eye, words):
    before, t0, n = robot.camera_pose(), robot.clock(), len(robot.moves)
    result = robot.move_to(look_at(eye, (2.5, 2.5, 0.0)))
    assert result.status is MoveStatus.FAILED
    assert words in result.message
    assert result.elapsed_s == 0.0 and result.final_pose == before
    assert robot.camera_pose() == before and robot.clock() == t0 and len(robot.moves) == n


def test_beyond_arm_reach_fails(fresh):
    robot = fresh(arm_reach=0.3)
    before = robot.camera_pose()
    result = robot.move_to(
        look_at((1.3, 1.4, 1.0), (1.3, 1.4, 0.6))
    )  # over the middle of the table
    assert result.status is MoveStatus.FAILED and "no free floor" in result.message
    assert robot.camera_pose() == before


def test_enclosed_floor_has_no_path(fresh):
    # a corner closed off by a wall-to-wall obstacle is unreachable from the start
    from genmos.sim.navigation import FloorMap

    robot = fresh()
    lo, hi, _ = robot.world.obstacle_arrays()
    lo = np.vstack([lo, [[0.0, 3.0, 0.0]]])
    hi = np.vstack([hi, [[5.0, 3.05, 1.0]]])
    robot.floor = FloorMap(robot.world.scenario.area, lo, hi, 0.25, 0.7, 0.05)
    result = robot.move_to(look_at((3.0, 4.0, 1.0), (3.0, 4.5, 0.5)))
    assert result.status is MoveStatus.FAILED and "no path" in result.message
    assert robot.move_to(look_at((3.0, 3.5, 1.0), (3.0, 4.5, 0.5))).ok, (
        "the arm reaches over the wall"
    )


def test_timeout_is_reported_and_the_robot_stays(fresh):
    robot = fresh()
    before = robot.camera_pose()
    result = robot.move_to(look_at((0.5, 3.0, 1.0), (1.0, 4.0, 0.3)), timeout_s=0.5)
    assert result.status is MoveStatus.TIMEOUT and "timeout" in result.message
    assert robot.camera_pose() == before and robot.clock() == 0.0


def test_not_a_pose_is_reported(robot):
    result = robot.move_to("north")
    assert result.status is MoveStatus.FAILED and "Pose" in result.message


def test_calls_before_connect_raise_robot_error():
    d = SimRobotDriver()
    with pytest.raises(RobotError, match="connect"):
        d.capture()
    with pytest.raises(RobotError, match="connect"):
        d.move_to(Pose([1, 1, 1]))
    d.close()
    d.close()  # twice is fine


def test_bad_params_name_the_key():
    with pytest.raises(ValueError, match=r"params\.fov"):
        SimRobotDriver({"fov": 200})
    with pytest.raises(ValueError, match=r"params\.wheels"):
        SimRobotDriver({"wheels": 4})
    with pytest.raises(ValueError, match="world"):
        SimRobotDriver({"world": "moon"})
    with pytest.raises(ValueError, match="near"):
        SimRobotDriver({"near": 2.0, "far": 1.5})
    with pytest.raises(ValueError, match=r"params\.mapping\.yaws"):
        SimRobotDriver({"mapping": {"yaws": 0}})


def test_a_start_inside_furniture_fails_to_connect():
    d = SimRobotDriver({"start": [1.3, 1.4, 0.6, 0.0, 0.0]})
    with pytest.raises(RobotError, match="start"):
        d.connect()


# --- frames and clouds ------------------------------------------------------------------------------


def test_capture_frame_matches_the_camera_model(robot):
    assert robot.camera_model() == FrustumCamera(fov=53.0, aspect=320 / 240, near=0.2, far=1.5)
    frame = robot.capture()
    assert frame.rgb.shape == (240, 320, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == (240, 320) and frame.depth.dtype == np.float32
    valid = frame.depth > 0
    assert np.all((frame.depth[valid] >= 0.2) & (frame.depth[valid] <= 1.5))
    assert frame.extras["segmentation"].shape == (240, 320)
    assert set(frame.extras["targets"]) == {"cat", "mug", "duck"}
    assert frame.pose == robot.camera_pose() and frame.stamp == robot.clock()
    # K agrees with the frustum: the image edge is at the frustum's half-angle
    k = frame.intrinsics
    assert (320 - k[0, 2]) / k[0, 0] == pytest.approx(robot.camera_model().tan_h, rel=1e-6)


def test_depth_beyond_far_is_no_return(fresh):
    robot = fresh(start=[2.5, 2.5, 1.0, 0.0, 0.0])  # looking east at the wall 2.5 m away
    frame = robot.capture()
    walls = np.isin(
        frame.extras["segmentation"], [b for b, n in robot.world.labels.items() if n == "wall"]
    )
    assert walls.any() and np.all(frame.depth[walls] == 0.0)
    longer = fresh(start=[2.5, 2.5, 1.0, 0.0, 0.0], far=3.0).capture()
    assert np.all(np.abs(longer.depth[walls] - 2.5) < 0.01)


def test_region_point_cloud_is_cropped_and_on_the_furniture(robot):
    # the tall chair's box, seen by looking around from a base 1 m west of it
    robot.move_to(look_at((2.9, 2.7, 1.0), (3.9, 2.7, 0.6)))
    region = Box3D((3.9, 2.7, 0.65), (0.6, 0.6, 1.3))
    cloud = robot.point_cloud(region)
    assert len(cloud) > 200
    assert np.all((cloud >= region.min - 1e-9) & (cloud <= region.max + 1e-9))
    lo, hi, names = robot.world.obstacle_arrays()
    mine = [i for i, n in enumerate(names) if n in ("tall chair", "cat")]
    gap = np.min(
        [
            np.linalg.norm(np.maximum(np.maximum(lo[i] - cloud, cloud - hi[i]), 0), axis=1)
            for i in mine
        ],
        axis=0,
    )
    assert np.percentile(gap, 95) < 0.01  # downsampling averages points of a 2 cm voxel
    assert cloud[:, 2].min() > 0.005, "floor points are removed by default"


def test_whole_area_map_covers_the_furniture(robot):
    cloud = robot.point_cloud(None)
    assert len(cloud) > 10_000
    for name in ("couch", "table", "small table", "tall chair", "shelf"):
        lo, hi, names = robot.world.obstacle_arrays()
        idx = [i for i, n in enumerate(names) if n == name]
        near = np.zeros(len(cloud), dtype=bool)
        for i in idx:
            near |= np.all((cloud >= lo[i] - 0.02) & (cloud <= hi[i] + 0.02), axis=1)
        assert near.sum() > 50, f"the map misses the {name}"
    assert robot.point_cloud(None) is not robot.point_cloud(None)  # a copy each time


def test_ground_truth_is_the_target_centres(robot):
    gt = robot.ground_truth()
    assert set(gt) == {"cat", "mug", "duck"}
    cat = np.array(gt["cat"])
    assert np.allclose(cat[:2], [3.87, 2.7], atol=1e-6)  # on the tall chair (placement 0)
    assert 0.75 < cat[2] < 0.95


def test_rotation_angle():
    a = yaw_pitch_pose((0, 0, 1), 0.0, 0.0)
    b = yaw_pitch_pose((0, 0, 1), 1.0, 0.0)
    assert rotation_angle(a, b) == pytest.approx(1.0)
    assert rotation_angle(a, a) == pytest.approx(0.0, abs=1e-7)


# --- determinism ------------------------------------------------------------------------------------


def run_once(**params):
    d = SimRobotDriver({"world": "lobby", **params})
    d.connect()
    try:
        d.move_to(look_at((3.0, 2.2, 1.1), (3.9, 2.7, 0.8)))
        frame = d.capture()
        cloud = d.point_cloud(Box3D((3.9, 2.7, 0.65), (1.0, 1.0, 1.3)))
        return d.ground_truth(), frame, cloud, d.clock(), dict(d.world.labels)
    finally:
        d.close()


def test_same_seed_same_world_images_and_clouds():
    a, b = run_once(seed=3, target_placement="random"), run_once(seed=3, target_placement="random")
    assert a[0] == b[0] and a[3] == b[3] and a[4] == b[4]
    assert np.array_equal(a[1].rgb, b[1].rgb) and np.array_equal(a[1].depth, b[1].depth)
    assert np.array_equal(a[2], b[2])


def test_different_seeds_differ():
    placements = {
        tuple(sorted(run_once(seed=s, target_placement="random")[0].items())) for s in range(3)
    }
    assert len(placements) > 1
    labels = [
        sorted(n for n in run_once(seed=s)[4].values() if n.startswith("distractor"))
        for s in (0, 1)
    ]
    assert labels[0] != labels[1]
