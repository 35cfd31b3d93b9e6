"""A robot program written only from docs/protocol.md's "Drive it from your own robot".

It uses nothing of genmos but the generated gRPC stubs: its own world (a room with a table and a
cup, next to another room it sends too), its own quaternion maths, and a detector that reports
the cup when the cup is in the camera model's frustum as the section defines it. It must find
the cup, with the server cropping the neighbour's points and planning inside the area.
"""

from __future__ import annotations

import grpc
import numpy as np
import pytest

from genmos.proto import genmos_pb2 as pb
from genmos.proto import genmos_pb2_grpc as pb_grpc

CUP = np.array([2.2, 1.1, 0.81])  # on the table top (0.75 m)
CUP_SIZE = 0.1
AREA = {"min": [0.0, 0.0, 0.0], "max": [3.0, 3.0, 2.0]}
FOV, ASPECT, NEAR, FAR = 55.0, 1.33, 0.2, 2.5

CONFIG = f"""
seed: 1
targets: [{{id: cup, size: [{CUP_SIZE}, {CUP_SIZE}, 0.12]}}]
area: {{bounds: {{min: {AREA["min"]}, max: {AREA["max"]}}}}}
search:
  octree_size: 16
  resolution: 0.2
  camera: {{fov_deg: {FOV}, aspect: {ASPECT}, near: {NEAR}, far: {FAR}}}
  view_graph: {{height_range: [0.5, 1.5]}}
  planner: {{kind: greedy}}
"""


def box_points(lo, hi, step=0.05) -> np.ndarray:
    """Points on the surface of an axis-aligned box."""
    axes = [np.arange(a, b + 1e-9, step) for a, b in zip(lo, hi)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    on_face = np.zeros(len(grid), bool)
    for i in range(3):
        on_face |= np.isclose(grid[:, i], lo[i]) | np.isclose(grid[:, i], hi[i])
    return grid[on_face]


def world_cloud() -> np.ndarray:
    """This room's floor and table, the cup, and the room next door (x 3.5-6 m)."""
    parts = [
        box_points([0, 0, 0], [3, 3, 0.02]),  # floor
        box_points([1.6, 0.6, 0.7], [2.6, 1.6, 0.75]),  # table top
        box_points(CUP - CUP_SIZE / 2, CUP + CUP_SIZE / 2, 0.02),
        box_points([3.5, 0, 0], [6, 3, 0.02]),  # next door: floor, a sofa and a cupboard
        box_points([4, 0.5, 0], [5.5, 1.4, 0.8]),
        box_points([4.5, 2, 0], [5.5, 2.8, 1.8]),
    ]
    return np.concatenate(parts)


def rotation(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def in_view(t, q, p) -> bool:
    """The section's camera model: q = R^T (p - t), within near/far and the two half-angles."""
    c = rotation(q).T @ (np.asarray(p) - np.asarray(t))
    tan_v = np.tan(np.radians(FOV) / 2)
    return NEAR <= c[2] <= FAR and abs(c[1]) <= c[2] * tan_v and abs(c[0]) <= c[2] * tan_v * ASPECT


def looking_at(t, target) -> tuple[np.ndarray, np.ndarray]:
    """An optical-frame pose at t whose +z points at target (+y down), as (t, quaternion)."""
    z = np.asarray(target, float) - t
    z /= np.linalg.norm(z)
    x = np.cross(z, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.stack([x, y, z], axis=1)
    w = np.sqrt(max(1e-12, 1 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    q = np.array([(m[2, 1] - m[1, 2]) / (4 * w), (m[0, 2] - m[2, 0]) / (4 * w)])
    q = np.append(q, [(m[1, 0] - m[0, 1]) / (4 * w), w])
    return np.asarray(t, float), q / np.linalg.norm(q)


def pose_msg(t, q) -> pb.Pose:
    return pb.Pose(
        position=pb.Vec3(x=t[0], y=t[1], z=t[2]),
        rotation=pb.Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]),
    )


@pytest.fixture(scope="module")
def address():
    from genmos.server.service import GenMOSServer  # the server under test; the client is ours

    with GenMOSServer(port=0, agent="genmos", max_workers=4) as server:
        yield server.address


def test_a_robot_written_from_the_docs_finds_the_cup(address):
    robot = "docs-robot"
    cloud = world_cloud()
    t, q = looking_at(np.array([0.6, 2.4, 1.2]), [1.5, 2.4, 0.6])  # looking away from the cup
    with grpc.insecure_channel(address) as channel:
        gm = pb_grpc.GenMOSStub(channel)
        r = gm.CreateAgent(
            pb.CreateAgentRequest(robot_id=robot, config=CONFIG.encode()), timeout=30
        )
        assert r.status == pb.SUCCESSFUL, r.message
        assert not r.camera_default and r.camera.fov_deg == FOV

        r = gm.UpdateSearchRegion(
            pb.UpdateSearchRegionRequest(
                robot_id=robot,
                camera_pose=pose_msg(t, q),
                point_cloud=pb.PointCloud(xyz=cloud.astype("<f4").tobytes()),
            ),
            timeout=60,
        )
        assert r.status == pb.SUCCESSFUL, r.message
        sent = cloud.astype("<f4")
        lo, hi = np.array(AREA["min"], "<f4"), np.array(AREA["max"], "<f4")
        outside = int((~np.all((sent >= lo) & (sent <= hi), axis=1)).sum())
        assert outside == int((cloud[:, 0] > 3.0 + 1e-6).sum())  # the room next door, exactly
        assert r.points_dropped == outside and r.num_points == len(cloud) - outside

        found, viewpoints, steps = None, [], 0
        for _ in range(40):
            plan = gm.PlanAction(pb.PlanActionRequest(robot_id=robot), timeout=60)
            assert plan.status == pb.SUCCESSFUL, plan.message
            if plan.WhichOneof("action") == "move":
                v = plan.move.viewpoint
                t = np.array([v.position.x, v.position.y, v.position.z])
                q = np.array([v.rotation.x, v.rotation.y, v.rotation.z, v.rotation.w])
                viewpoints.append(t)
            detections = []
            if in_view(t, q, CUP):
                box = pb.Box3D(
                    center=pb.Vec3(x=CUP[0], y=CUP[1], z=CUP[2]),
                    size=pb.Vec3(x=CUP_SIZE, y=CUP_SIZE, z=CUP_SIZE),
                )
                detections.append(pb.Detection(object_id="cup", score=0.9, box_3d=box))
            o = gm.ProcessObservation(
                pb.ProcessObservationRequest(
                    robot_id=robot,
                    camera_pose=pose_msg(t, q),
                    detections=detections,
                    action_id=plan.action_id,
                    elapsed_s=2.0,
                ),
                timeout=60,
            )
            assert o.status == pb.SUCCESSFUL, o.message
            steps += 1
            if o.done:
                (found,) = o.found
                break
        gm.Reset(pb.ResetRequest(robot_id=robot), timeout=10)

    assert found is not None, f"the cup was not found in 40 steps ({len(viewpoints)} moves)"
    assert found.object_id == "cup"
    position = np.array([found.position.x, found.position.y, found.position.z])
    assert np.linalg.norm(position - CUP) < 0.2
    for v in viewpoints:  # inside the area, within one 0.2 m voxel
        assert np.all(v[:2] >= lo[:2] - 0.2) and np.all(v[:2] <= hi[:2] + 0.2), v
