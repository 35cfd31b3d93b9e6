"""MovoDriver (roslibpy) against the MOVO stand-in behind a loopback rosbridge-protocol server."""

from __future__ import annotations

import base64
import importlib.metadata
import socket
import time

import numpy as np
import pytest
from genmos_movo import standin as st
from genmos_movo.driver import MovoDriver, TfBuffer, decode_image, decode_pointcloud2

from genmos.geometry import Box3D, Pose, look_at
from genmos.plugins.interfaces import MoveStatus, RobotError

VIEWPOINT = look_at([1.5, 0.3, 1.3], [2.5, 0.0, 0.3])  # the green box at x=2.5, from above


@pytest.fixture
def movo():
    s = st.MovoStandin()
    s.start()
    yield s
    s.stop()


@pytest.fixture
def driver(movo):
    d = MovoDriver({"driver": "movo", "host": "127.0.0.1", "port": movo.port})
    d.connect()
    yield d
    d.close()


def sent(movo, topic: str) -> list[dict]:
    return [m for m in movo.log if m.get("op") == "publish" and m["topic"] == topic]


def test_connect_reads_camera_pose_from_tf(movo, driver):
    pos, rot = movo.camera_in_map()
    pose = driver.camera_pose()
    np.testing.assert_allclose(pose.position, pos, atol=1e-6)
    np.testing.assert_allclose(pose.rotation, rot, atol=1e-6)
    np.testing.assert_allclose(pose.rotation[:, 2], [1, 0, 0], atol=1e-9)  # looks ahead, optical
    cam = driver.camera_model()
    assert cam.aspect == pytest.approx(st.COLS / st.ROWS)
    assert cam.fov == pytest.approx(np.degrees(2 * np.arctan(st.ROWS / 2 / st.FY)))
    subs = {m["topic"] for m in movo.log if m.get("op") == "subscribe"}
    assert {"/tf", "/tf_static", "/movo_camera/sd/points", "/move_base/status"} <= subs
    assert driver.joint_positions()["linear_joint"] == pytest.approx(0.1)


def test_no_rosbridge_is_a_clear_error():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # nothing listens here once closed
    d = MovoDriver({"host": "127.0.0.1", "port": port, "connect_timeout": 1.0})
    t0 = time.monotonic()
    with pytest.raises(RobotError, match="cannot reach rosbridge"):
        d.connect()
    assert time.monotonic() - t0 < 10
    assert d.ros.factory.continueTrying == 0  # no endless reconnect attempts left behind
    d.close()


def test_move_drives_base_then_torso_and_head(movo, driver):
    res = driver.move_to(VIEWPOINT, timeout_s=20)
    assert res.status is MoveStatus.SUCCESS, res.message
    pos, rot = movo.camera_in_map()
    np.testing.assert_allclose(pos, VIEWPOINT.position, atol=1e-6)
    assert np.dot(rot[:, 2], VIEWPOINT.rotation[:, 2]) > np.cos(np.radians(0.01))
    goal = sent(movo, "/move_base/goal")[-1]["msg"]["goal"]["target_pose"]
    assert goal["header"]["frame_id"] == "map"
    torso = sent(movo, st.MovoStandin.TORSO + "/goal")[-1]["msg"]["goal"]["trajectory"]
    head = sent(movo, st.MovoStandin.HEAD + "/goal")[-1]["msg"]["goal"]["trajectory"]
    assert torso["joint_names"] == ["linear_joint"] and head["joint_names"] == [
        "pan_joint",
        "tilt_joint",
    ]
    assert movo.joints["tilt_joint"] > 0.5  # looking down at the box
    # Base first, then head and torso.
    order = [
        m["topic"] for m in movo.log if m.get("op") == "publish" and m["topic"].endswith("/goal")
    ]
    assert order[0] == "/move_base/goal"


def test_move_with_a_world_offset(movo):
    offset = Pose([5.0, 1.0, 0.0], [0, 0, np.sin(0.3), np.cos(0.3)])
    d = MovoDriver({"host": "127.0.0.1", "port": movo.port, "world_from_frame": offset.as_list()})
    d.connect()
    try:
        vp = Pose(offset.transform(VIEWPOINT.position[None])[0], _q(offset, VIEWPOINT))
        assert d.move_to(vp, timeout_s=20).ok
        np.testing.assert_allclose(d.camera_pose().position, vp.position, atol=1e-6)
        np.testing.assert_allclose(movo.camera_in_map()[0], VIEWPOINT.position, atol=1e-6)
    finally:
        d.close()


def _q(a: Pose, b: Pose):
    from scipy.spatial.transform import Rotation

    return (Rotation.from_quat(a.quaternion) * Rotation.from_quat(b.quaternion)).as_quat()


def test_unreachable_viewpoints_fail_before_moving(movo, driver):
    res = driver.move_to(look_at([1.0, 0.0, 2.5], [2.0, 0.0, 2.0]), timeout_s=5)
    assert res.status is MoveStatus.FAILED and "torso_range" in res.message
    res = driver.move_to(look_at([1.0, 0.0, 1.3], [1.05, 0.0, 0.0]), timeout_s=5)
    assert res.status is MoveStatus.FAILED and "tilt_range" in res.message
    assert sent(movo, "/move_base/goal") == []


def test_move_base_abort_is_reported(movo, driver):
    movo.knobs.abort_base = True
    res = driver.move_to(VIEWPOINT, timeout_s=10)
    assert res.status is MoveStatus.FAILED
    assert "base goal ABORTED" in res.message and "valid plan" in res.message
    assert sent(movo, st.MovoStandin.HEAD + "/goal") == []


def test_goal_that_times_out_is_cancelled(movo, driver):
    movo.knobs.stall_base = True
    t0 = time.monotonic()
    res = driver.move_to(VIEWPOINT, timeout_s=1.0)
    assert res.status is MoveStatus.TIMEOUT and "cancelled" in res.message
    assert 0.9 < time.monotonic() - t0 < 8.0  # generous: CI machines are shared
    deadline = time.monotonic() + 2
    while not movo.cancels and time.monotonic() < deadline:
        time.sleep(0.02)
    assert movo.cancels and movo.cancels[0][0] == "/move_base"
    gid = sent(movo, "/move_base/goal")[-1]["msg"]["goal_id"]["id"]
    assert movo.goals["/move_base"][gid].status == st.PREEMPTED


def test_capture_and_point_cloud(movo, driver):
    assert driver.move_to(VIEWPOINT, timeout_s=20).ok
    frame = driver.capture()
    assert frame.rgb.shape == (st.ROWS, st.COLS, 3) and frame.depth.dtype == np.float32
    np.testing.assert_allclose(frame.pose.position, VIEWPOINT.position, atol=1e-6)
    assert np.all(frame.rgb[st.ROWS // 2, st.COLS // 2] == (40, 160, 40))  # the box, centred
    cloud = driver.point_cloud()
    box = Box3D([2.5, 0.0, 0.3], [0.6, 0.6, 0.6])
    on_box = np.all((cloud >= box.min - 1e-3) & (cloud <= box.max + 1e-3), axis=1)
    on_floor = np.abs(cloud[:, 2]) < 1e-3
    assert on_box.sum() > 50 and on_floor.sum() > 50 and np.all(on_box | on_floor)
    crop = driver.point_cloud(Box3D([2.5, 0.0, 0.3], [0.7, 0.7, 0.7]))
    assert 0 < len(crop) < len(cloud)


def test_lost_connection_raises(movo, driver):
    movo.stop()
    time.sleep(0.3)
    with pytest.raises(RobotError, match="lost the rosbridge connection|no fresh message"):
        driver.capture()
    driver.close()
    driver.close()


def test_tf_buffer_joins_branches_and_names_missing_frames():
    tf = TfBuffer()
    tf.add(
        {
            "transforms": [
                st.tf_msg("map", "odom", [1, 0, 0], st.yaw_quat(np.pi / 2), 0.0),
                st.tf_msg("odom", "base", [1, 0, 0], [0, 0, 0, 1], 0.0),
                st.tf_msg("map", "dock", [0, 2, 0], [0, 0, 0, 1], 0.0),
            ]
        }
    )
    dock_T_base, _ = tf.lookup("dock", "base")
    np.testing.assert_allclose(dock_T_base.position, [1, -1, 0], atol=1e-12)
    with pytest.raises(RobotError, match="no tf path"):
        tf.lookup("map", "nowhere")


def test_decoders_handle_padding_lists_and_encodings():
    pts = np.array(
        [[1, 2, 3, 0], [np.nan, 0, 0, 0], [4, 5, 6, 0]], dtype=">f4"
    )  # padded, big-endian
    msg = {
        "height": 1,
        "width": 3,
        "is_bigendian": True,
        "point_step": 16,
        "row_step": 48,
        "fields": [
            {"name": n, "offset": 4 * i, "datatype": 7, "count": 1} for i, n in enumerate("xyz")
        ],
        "data": list(pts.tobytes()),
    }
    np.testing.assert_allclose(decode_pointcloud2(msg), [[1, 2, 3], [4, 5, 6]])
    mm = np.array([[1000, 2500]], "<u2")
    depth = decode_image(
        {
            "encoding": "16UC1",
            "height": 1,
            "width": 2,
            "step": 4,
            "data": base64.b64encode(mm.tobytes()).decode(),
        }
    )
    np.testing.assert_allclose(depth, [[1.0, 2.5]])
    bgr = np.array([[[1, 2, 3]]], np.uint8)
    rgb = decode_image(
        {
            "encoding": "bgr8",
            "height": 1,
            "width": 1,
            "step": 4,
            "data": base64.b64encode(bgr.tobytes() + b"\0").decode(),
        }
    )
    assert rgb.tolist() == [[[3, 2, 1]]]
    with pytest.raises(RobotError, match="encoding 'yuv422'"):
        decode_image({"encoding": "yuv422", "height": 1, "width": 1, "step": 2, "data": ""})


def test_bad_config_names_the_field():
    with pytest.raises(ValueError, match=r"robot\.host"):
        MovoDriver({"port": 9090})
    with pytest.raises(ValueError, match="torso_range"):
        MovoDriver({"host": "x", "torso_range": [0.5, 0.1]})


def test_registered_in_the_genmos_entry_point_group():
    eps = {ep.name: ep for ep in importlib.metadata.entry_points(group="genmos")}
    assert eps["movo"].value == "genmos_movo.plugin"
    assert isinstance(eps["movo"].load().genmos_robot_drivers()["movo"]({"host": "h"}), MovoDriver)
