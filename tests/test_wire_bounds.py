"""Extreme values refused at the door (genmos.proto.convert) with INVALID-style messages naming
the field: poses with a huge or NaN quaternion, positions at 1e300, far points and boxes; and a
server that refused them keeps planning."""

from __future__ import annotations

import math

import grpc
import numpy as np
import pytest

from genmos.client import GenMOSClient
from genmos.geometry import Pose
from genmos.proto import convert
from genmos.proto import genmos_pb2 as pb
from genmos.proto import genmos_pb2_grpc as pb_grpc
from genmos.server.service import GenMOSServer

NAN, INF = math.nan, math.inf


def pose(p=(0.0, 0.0, 1.0), q=(0.0, 0.0, 0.0, 1.0)) -> pb.Pose:
    return pb.Pose(
        position=pb.Vec3(x=p[0], y=p[1], z=p[2]),
        rotation=pb.Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]),
    )


@pytest.mark.parametrize(
    "msg, words",
    [
        (pose(q=(1e308, 1e308, 0, 0)), ["rotation", "norm"]),
        (pose(q=(NAN, 0, 0, 1)), ["rotation", "finite"]),
        (pose(q=(INF, 0, 0, 1)), ["rotation"]),
        (pose(q=(0, 0, 0, 0)), ["rotation"]),
        (pose(q=(1e-9, 0, 0, 0)), ["rotation"]),
        (pose(p=(1e300, 0, 0)), ["position", "100000 m"]),
        (pose(p=(0, -2e5, 0)), ["position", "100000 m"]),
        (pose(p=(NAN, 0, 0)), ["position", "finite"]),
        (pose(p=(0, 0, INF)), ["position", "finite"]),
    ],
)
def test_extreme_poses_are_refused_naming_the_field(msg, words):
    with pytest.raises(convert.WireError) as e:
        convert.pose_from_pb(msg, "camera_pose")
    text = str(e.value)
    assert text.startswith("camera_pose: ")
    for w in words:
        assert w in text, text
    assert len(text) < 400


def test_ordinary_poses_pass_and_are_normalised():
    p = convert.pose_from_pb(pose(p=(99_999.0, -3.0, 1.0), q=(0, 0, 2.0, 0)))
    assert np.allclose(p.position, [99_999.0, -3.0, 1.0])
    assert np.isclose(np.linalg.norm(p.quaternion), 1.0)


def test_far_points_and_boxes_are_refused():
    pts = np.array([[0, 0, 0], [3e38, 0, 0], [1, 2, 3]], dtype=np.float32)
    with pytest.raises(convert.WireError, match=r"point_cloud.xyz: 1 of 3 points .* index 1"):
        convert.points_from_bytes(pts.tobytes())
    box = pb.Box3D(center=pb.Vec3(x=1e300), size=pb.Vec3(x=1, y=1, z=1))
    with pytest.raises(convert.WireError, match=r"region_box: center"):
        convert.box3d_from_pb(box, "region_box")
    col = pb.Box2D(x_min=0, x_max=1e200, y_min=0, y_max=1)
    with pytest.raises(convert.WireError, match=r"box2d: corners"):
        convert.box2d_to_column(col, "box2d")


def test_the_server_refuses_them_and_keeps_planning():
    with GenMOSServer(port=0, agent="echo", max_workers=8) as server:
        with GenMOSClient(server.address, timeout_s=10) as c:
            c.create_agent("far", {"targets": ["cup"]})
            c.update_search_region("far", None, Pose([0.5, 0.5, 1.0]))

            with grpc.insecure_channel(server.address) as ch:
                stub = pb_grpc.GenMOSStub(ch)
                for bad in (pose(q=(1e308, 1e308, 0, 0)), pose(p=(1e300, 1e300, 0))):
                    req = pb.ProcessObservationRequest(robot_id="far", camera_pose=bad)
                    reply = stub.ProcessObservation(req, timeout=5)
                    assert reply.status == pb.FAILED and "camera_pose" in reply.message
            assert c.plan_action("far").action is not None
