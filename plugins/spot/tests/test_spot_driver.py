"""SpotDriver against the Spot stand-in: the real bosdyn-client over TLS on a loopback port."""

from __future__ import annotations

import importlib.metadata
import time

import numpy as np
import pytest
from genmos_spot import standin as st
from genmos_spot.driver import SpotDriver, depth_to_points
from genmos_spot.frames import angle_between, compose, inverse
from genmos_spot.testcert import make_test_certificates

from genmos.geometry import Box3D, Pose, look_at
from genmos.plugins.interfaces import MoveStatus, RobotError

VIEWPOINT = look_at([1.0, 0.5, 0.8], [2.0, 0.0, 0.3])  # the red box at x=2 from the side


@pytest.fixture
def robot():
    r = st.SpotStandin()
    r.start()
    yield r
    r.stop()


@pytest.fixture
def creds(monkeypatch):
    monkeypatch.setenv("BOSDYN_CLIENT_USERNAME", st.USERNAME)
    monkeypatch.setenv("BOSDYN_CLIENT_PASSWORD", st.PASSWORD)


def make_driver(robot, tmp_path, **extra) -> SpotDriver:
    ca = robot.certs.write_ca(tmp_path)
    return SpotDriver(
        {"driver": "spot", "hostname": "127.0.0.1", "port": robot.port, "cert": str(ca), **extra}
    )


@pytest.fixture
def driver(robot, creds, tmp_path):
    d = make_driver(robot, tmp_path)
    d.connect()
    yield d
    d.close()


def command_kinds(robot) -> list[str]:
    """What each accepted RobotCommand was, in order: stand, se2, arm, stop."""
    out = []
    for cid in sorted(robot._commands):
        kind, payload = robot._commands[cid]
        out.append(kind if kind == "stop" else "+".join(k for k, _ in payload))
    return out


def truth_camera(robot) -> Pose:
    return compose(compose(robot.odom_T_body(), robot.hand_in_body()), st.HAND_T_SENSOR)


# ---------------------------------------------------------------- connect
def test_connect_authenticates_syncs_time_takes_lease_and_stands(robot, driver):
    for rpc in (
        "GetAuthToken",
        "ListServiceEntries",
        "TimeSyncUpdate",
        "GetEstopSystemStatus",
        "AcquireLease",
        "PowerCommand",
    ):
        assert rpc in robot.requests, rpc
    assert robot.powered and robot.standing
    assert robot._lease is not None and robot._lease_owner.client_name.startswith("genmos-spot")
    assert robot.rejected == []
    # Robot time runs 1000 s ahead of local time; the driver's clock is the synced robot clock.
    assert abs(driver.clock() - (time.time() + robot.knobs.clock_skew_s)) < 0.5


def test_camera_pose_comes_from_the_frame_tree(robot, driver):
    pose = driver.camera_pose()
    truth = truth_camera(robot)
    np.testing.assert_allclose(pose.position, truth.position, atol=1e-6)
    assert angle_between(pose, truth) < 1e-6
    # Optical frame: the stowed hand camera looks forward (+x of the body, yaw 0).
    np.testing.assert_allclose(pose.rotation[:, 2], [1, 0, 0], atol=1e-9)
    cam = driver.camera_model()
    assert cam.aspect == pytest.approx(st.COLS / st.ROWS)
    assert cam.fov == pytest.approx(np.degrees(2 * np.arctan(st.ROWS / 2 / st.FY)))
    assert (cam.near, cam.far) == (0.2, 1.5)


def test_untrusted_certificate_is_refused(robot, creds, tmp_path):
    other_ca = make_test_certificates().write_ca(tmp_path)  # a CA the stand-in's cert is not from
    d = SpotDriver(
        {"hostname": "127.0.0.1", "port": robot.port, "cert": str(other_ca), "rpc_timeout": 2.0}
    )
    with pytest.raises(RobotError, match="could not connect"):
        d.connect()
    assert "GetAuthToken" not in robot.requests  # the TLS handshake failed before any call
    d.close()


def test_wrong_password_is_a_clear_error(robot, monkeypatch, tmp_path):
    monkeypatch.setenv("BOSDYN_CLIENT_USERNAME", st.USERNAME)
    monkeypatch.setenv("BOSDYN_CLIENT_PASSWORD", "wrong")
    with pytest.raises(RobotError, match="InvalidLogin"):
        make_driver(robot, tmp_path).connect()


def test_missing_credentials_name_the_variables(robot, monkeypatch, tmp_path):
    monkeypatch.delenv("BOSDYN_CLIENT_USERNAME", raising=False)
    monkeypatch.delenv("BOSDYN_CLIENT_PASSWORD", raising=False)
    with pytest.raises(ValueError, match="BOSDYN_CLIENT_USERNAME and BOSDYN_CLIENT_PASSWORD"):
        make_driver(robot, tmp_path).connect()


def test_estopped_robot_refuses_to_connect(robot, creds, tmp_path):
    robot.knobs.estopped = True
    with pytest.raises(RobotError, match="e-stopped"):
        make_driver(robot, tmp_path).connect()
    assert robot._lease is None  # never took the lease


def test_lease_held_by_the_tablet(robot, creds, tmp_path):
    robot.steal_lease("tablet")
    with pytest.raises(RobotError, match="lease: take"):
        make_driver(robot, tmp_path).connect()
    d = make_driver(robot, tmp_path, lease="take")
    d.connect()
    assert robot._lease_owner.client_name.startswith("genmos-spot")
    d.close()


def test_close_returns_the_lease_and_is_idempotent(robot, driver):
    driver.close()
    driver.close()
    assert robot._lease is None
    with pytest.raises(RobotError, match="not connected"):
        driver.camera_pose()


def test_bad_config_names_the_field():
    with pytest.raises(ValueError, match=r"robot\.port"):
        SpotDriver({"hostname": "x", "port": 0})
    with pytest.raises(ValueError, match=r"robot\.hostnme"):
        SpotDriver({"hostnme": "x"})
    with pytest.raises(ValueError, match="hand_height"):
        SpotDriver({"hostname": "x", "hand_height": [1.0, 0.5]})


# ---------------------------------------------------------------- move
def test_move_reaches_a_6dof_viewpoint_with_body_and_arm(robot, driver):
    res = driver.move_to(VIEWPOINT, timeout_s=20)
    assert res.status is MoveStatus.SUCCESS, res.message
    truth = truth_camera(robot)
    assert np.linalg.norm(truth.position - VIEWPOINT.position) < 1e-6
    assert angle_between(truth, VIEWPOINT) < 1e-6
    # The body walked (SE2) to stand behind the hand, facing the look direction.
    x, y, yaw = robot.body_state()
    hand = compose(robot.odom_T_body(), robot.hand_in_body())
    heading = np.array([np.cos(yaw), np.sin(yaw)])
    np.testing.assert_allclose(hand.position[:2] - [x, y], 0.6 * heading, atol=1e-6)
    assert np.dot(VIEWPOINT.rotation[:2, 2], heading) > 0
    assert robot.rejected == []


def test_trajectory_without_time_sync_would_expire(robot, driver):
    """The stand-in's robot clock is skewed: the driver's success above relies on time sync."""
    from bosdyn.client.robot_command import ExpiredError, RobotCommandBuilder

    cmd = RobotCommandBuilder.synchro_se2_trajectory_point_command(1.0, 0.0, 0.0, frame_name="odom")
    cmd.synchronized_command.mobility_command.se2_trajectory_request.end_time.FromSeconds(
        int(time.time()) + 10
    )
    with pytest.raises(ExpiredError):
        driver._command.robot_command(cmd)


def test_move_in_the_vision_frame_with_a_world_offset(robot, creds, tmp_path):
    offset = Pose([10.0, -2.0, 0.0], [0, 0, np.sin(0.2), np.cos(0.2)])
    d = make_driver(robot, tmp_path, world_frame="vision", world_from_frame=offset.as_list())
    d.connect()
    try:
        world_T_odom = compose(offset, st.VISION_T_ODOM)
        vp = compose(world_T_odom, VIEWPOINT)  # the same physical viewpoint, in this world
        res = d.move_to(vp, timeout_s=20)
        assert res.ok, res.message
        truth = compose(world_T_odom, truth_camera(robot))
        assert np.linalg.norm(truth.position - vp.position) < 1e-6
        np.testing.assert_allclose(d.camera_pose().position, vp.position, atol=1e-6)
    finally:
        d.close()


def test_unreachable_height_fails_without_moving(robot, driver):
    before = robot.body_state()
    res = driver.move_to(look_at([1.0, 0.0, 2.5], [2.0, 0.0, 0.0]), timeout_s=5)
    assert res.status is MoveStatus.FAILED and "hand_height" in res.message
    np.testing.assert_allclose(robot.body_state(), before)
    assert "RobotCommand" not in robot.requests[robot.requests.index("PowerCommand") + 2 :]


def test_arm_that_cannot_reach_reports_failure_and_stops(robot, driver, monkeypatch):
    monkeypatch.setattr(st, "ARM_REACH", 0.05)
    res = driver.move_to(VIEWPOINT, timeout_s=10)
    assert res.status is MoveStatus.FAILED and "could not reach" in res.message
    assert command_kinds(robot)[-3:] == ["se2", "arm", "stop"]


# ---------------------------------------------------------------- images
def test_capture_rgb_depth_and_world_point_cloud(robot, driver):
    assert driver.move_to(VIEWPOINT, timeout_s=20).ok
    frame = driver.capture()
    assert frame.rgb.shape == (st.ROWS, st.COLS, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == (st.ROWS, st.COLS) and frame.depth.dtype == np.float32
    np.testing.assert_allclose(frame.pose.position, VIEWPOINT.position, atol=1e-6)
    # The centre pixel looks at the red box's side; its depth is along the optical axis.
    red = np.all(frame.rgb == (200, 40, 40), axis=-1)
    assert red[st.ROWS // 2, st.COLS // 2]
    pts = depth_to_points(frame.depth, frame.intrinsics, frame.pose)
    box = Box3D([2.0, 0.0, 0.25], [0.5, 0.5, 0.5])
    on_box = np.all((pts >= box.min - 2e-3) & (pts <= box.max + 2e-3), axis=1)
    on_floor = np.abs(pts[:, 2]) < 2e-3
    assert on_box.sum() > 100 and on_floor.sum() > 100
    assert np.mean(on_box | on_floor) > 0.999  # every return is on a surface of the scene


def test_point_cloud_accumulates_and_crops(robot, driver):
    full = driver.point_cloud()
    assert len(full) > 500
    region = Box3D([2.0, 0.0, 0.25], [0.6, 0.6, 0.6])
    crop = driver.point_cloud(region)
    assert 0 < len(crop) < len(full)
    assert np.all((crop >= region.min) & (crop <= region.max))
    # Thinned to one point per 2 cm voxel, so the same view adds nothing new.
    assert len(driver.point_cloud()) == len(full)


def test_jpeg_colour_images_decode(robot, driver):
    from bosdyn.api import image_pb2
    from bosdyn.client.image import build_image_request
    from genmos_spot.driver import decode_rgb

    (resp,) = driver._images.get_image([build_image_request(st.COLOR_SOURCE, quality_percent=95)])
    assert resp.shot.image.format == image_pb2.Image.FORMAT_JPEG
    raw = driver.capture().rgb
    assert np.mean(np.abs(decode_rgb(resp).astype(int) - raw)) < 8


# ---------------------------------------------------------------- failures
def test_lost_lease_stops_the_mission(robot, driver):
    robot.steal_lease("tablet")
    with pytest.raises(RobotError, match="lost the body lease"):
        driver.move_to(VIEWPOINT, timeout_s=10)
    assert robot._lease_owner.client_name == "tablet"
    np.testing.assert_allclose(robot.body_state(), [0, 0, 0])  # nothing moved
    driver.close()  # safe after the failure, and does not return the tablet's lease
    assert robot._lease is not None and robot._lease_owner.client_name == "tablet"


def test_command_that_times_out_is_stopped(robot, driver):
    robot.knobs.stall_body = True
    t0 = time.monotonic()
    res = driver.move_to(VIEWPOINT, timeout_s=1.0)
    assert res.status is MoveStatus.TIMEOUT and "stopped the robot" in res.message
    assert 0.9 < time.monotonic() - t0 < 8.0  # generous: CI machines are shared
    assert command_kinds(robot)[-2:] == ["se2", "stop"]
    np.testing.assert_allclose(robot.body_state(), [0, 0, 0])
    assert res.final_pose is not None


def test_rpc_that_times_out_reports_timeout(robot, creds, tmp_path):
    d = make_driver(robot, tmp_path, rpc_timeout=0.5)
    d.connect()
    try:
        robot.knobs.rpc_delay_s["RobotCommandFeedback"] = 1.5
        res = d.move_to(VIEWPOINT, timeout_s=10)
        assert res.status is MoveStatus.TIMEOUT and "did not answer" in res.message
    finally:
        robot.knobs.rpc_delay_s.clear()
        d.close()


def test_registered_in_the_genmos_entry_point_group():
    eps = {ep.name: ep for ep in importlib.metadata.entry_points(group="genmos")}
    assert eps["spot"].value == "genmos_spot.plugin"
    factories = eps["spot"].load().genmos_robot_drivers()
    assert isinstance(factories["spot"]({"hostname": "127.0.0.1"}), SpotDriver)


def test_frames_inverse_roundtrip():
    p = Pose([1, 2, 3], [0.1, 0.2, 0.3, 0.9])
    ident = compose(p, inverse(p))
    np.testing.assert_allclose(ident.position, 0, atol=1e-12)
    assert angle_between(ident, Pose([0, 0, 0])) < 1e-9
