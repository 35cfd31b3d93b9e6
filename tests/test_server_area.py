"""Remote mode: clouds cropped to the area (and the count said), viewpoints inside the area,
the camera the agent plans with said in CreateAgent's reply."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from genmos.bench.room import furniture
from genmos.geometry import Box3D, Pose
from genmos.proto import convert
from genmos.proto import genmos_pb2 as pb
from genmos.proto import genmos_pb2_grpc as pb_grpc
from genmos.scene import boxes_points
from genmos.server.agents import GenmosBuilder
from genmos.server.area import configured_area, crop
from genmos.server.service import GenMOSServer

# The whole 4 x 4 m room as a robot would send it; the search is of its 2 x 2.4 m middle part,
# and the 3.2 m octree also holds furniture outside that part.
ROOM_CLOUD = boxes_points(furniture(), spacing=0.05)
BOUNDS = {"min": [1.0, 0.8, 0.0], "max": [3.0, 3.2, 2.0]}
LO, HI = np.array(BOUNDS["min"]), np.array(BOUNDS["max"])
START = Pose([2.0, 2.0, 1.0])
CAMERA = {"fov_deg": 55.0, "aspect": 1.3, "near": 0.2, "far": 2.5}


def config(camera: dict | None = CAMERA, bounds: dict | None = BOUNDS) -> dict:
    """A small local search; the random planner goes to any node of the view graph, so a
    graph node outside the area shows in a few steps."""
    search = {
        "mode": "local",
        "octree_size": 32,
        "resolution": 0.1,
        "occupancy_fill_height": True,
        "view_graph": {"num_nodes": 12, "num_candidates": 300, "height_range": [0.4, 1.2]},
        "planner": {"kind": "random"},
    }
    if camera is not None:
        search["camera"] = camera
    d = {"seed": 3, "targets": [{"id": "cat", "size": [0.2, 0.2, 0.2]}], "search": search}
    if bounds is not None:
        d["area"] = {"bounds": bounds}
    return d


@pytest.fixture(scope="module")
def server():
    with GenMOSServer(port=0, agent="genmos", max_workers=8) as s:
        yield s


@pytest.fixture()
def stub(server):
    import grpc

    with grpc.insecure_channel(server.address) as ch:
        yield pb_grpc.GenMOSStub(ch)


def create(stub, rid: str, cfg: dict) -> pb.CreateAgentReply:
    reply = stub.CreateAgent(
        pb.CreateAgentRequest(robot_id=rid, config=yaml.safe_dump(cfg).encode()), timeout=30
    )
    assert reply.status == pb.SUCCESSFUL, reply.message
    return reply


def send_cloud(stub, rid: str, cloud: np.ndarray, **kw) -> pb.UpdateSearchRegionReply:
    return stub.UpdateSearchRegion(
        pb.UpdateSearchRegionRequest(
            robot_id=rid,
            camera_pose=convert.pose_to_pb(START),
            point_cloud=pb.PointCloud(xyz=np.asarray(cloud, "<f4").tobytes()),
            **kw,
        ),
        timeout=60,
    )


def inside_count(points: np.ndarray, lo, hi) -> int:
    return sum(1 for p in points if all(lo[i] <= p[i] <= hi[i] for i in range(3)))


def test_crop_against_a_brute_force_count():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1, 4, (500, 3))
    pts[:3] = [LO, HI, [LO[0], HI[1], 1.0]]  # the faces count as inside
    box = Box3D((LO + HI) / 2, HI - LO)
    kept, dropped = crop(pts, box)
    expected = inside_count(pts, LO, HI)
    assert len(kept) == expected and dropped == len(pts) - expected
    assert np.all((kept >= LO) & (kept <= HI))
    assert crop(None, box) == (None, 0) and crop(pts, None)[1] == 0


def test_the_whole_room_cloud_is_cropped_and_the_reply_says_how_much(stub):
    create(stub, "crop-1", config())
    reply = send_cloud(stub, "crop-1", ROOM_CLOUD)
    assert reply.status == pb.SUCCESSFUL, reply.message
    f32 = ROOM_CLOUD.astype("<f4").astype(float)  # the server sees float32 points
    expected = inside_count(f32, LO, HI)
    assert 0 < expected < len(ROOM_CLOUD)
    assert reply.num_points == expected
    assert reply.points_dropped == len(ROOM_CLOUD) - expected
    assert f"{reply.points_dropped} points outside the search area dropped" in reply.message
    area = convert.box3d_from_pb(reply.area, "area")
    np.testing.assert_allclose(area.min, LO)
    np.testing.assert_allclose(area.max, HI)

    # a later map piece is cropped to the same area
    obs = stub.ProcessObservation(
        pb.ProcessObservationRequest(
            robot_id="crop-1",
            camera_pose=convert.pose_to_pb(START),
            point_cloud=pb.PointCloud(xyz=np.array([[2, 2, 0.5], [5, 5, 0.5]], "<f4").tobytes()),
        ),
        timeout=60,
    )
    assert obs.status == pb.SUCCESSFUL, obs.message
    assert obs.points_dropped == 1 and "1 points outside" in obs.message
    stub.Reset(pb.ResetRequest(robot_id="crop-1"), timeout=10)


def test_a_cloud_wholly_outside_the_area_is_refused_with_a_frame_hint(stub):
    create(stub, "crop-2", config())
    reply = send_cloud(stub, "crop-2", ROOM_CLOUD + [10.0, 0.0, 0.0])  # another frame
    assert reply.status == pb.FAILED
    assert "none of the" in reply.message and "world-frame" in reply.message
    # nothing was built: a correct cloud still builds the agent
    assert send_cloud(stub, "crop-2", ROOM_CLOUD).status == pb.SUCCESSFUL
    stub.Reset(pb.ResetRequest(robot_id="crop-2"), timeout=10)


def test_without_bounds_the_area_is_the_first_clouds_box(stub):
    create(stub, "crop-3", config(bounds=None))
    reply = send_cloud(stub, "crop-3", ROOM_CLOUD)
    assert reply.status == pb.SUCCESSFUL and reply.points_dropped == 0
    assert "no area.bounds" in reply.message
    area = convert.box3d_from_pb(reply.area, "area")
    f32 = ROOM_CLOUD.astype("<f4").astype(float)
    np.testing.assert_allclose(area.min, f32.min(axis=0), atol=1e-6)
    stub.Reset(pb.ResetRequest(robot_id="crop-3"), timeout=10)


def test_region_box_overrides_the_bounds_for_the_crop(stub):
    create(stub, "crop-4", config())
    box = Box3D([2.0, 2.0, 1.0], [1.0, 1.0, 2.0])
    reply = send_cloud(stub, "crop-4", ROOM_CLOUD, region_box=convert.box3d_to_pb(box))
    assert reply.status == pb.SUCCESSFUL, reply.message
    f32 = ROOM_CLOUD.astype("<f4").astype(float)
    assert reply.num_points == inside_count(f32, box.min, box.max)
    stub.Reset(pb.ResetRequest(robot_id="crop-4"), timeout=10)


def viewpoints(agent, steps: int) -> list[np.ndarray]:
    from genmos.agent import MoveAction, Observation

    out = []
    for _ in range(steps):
        action = agent.plan()
        pose = action.viewpoint if isinstance(action, MoveAction) else agent.camera_pose
        out.append(pose.position)
        agent.update(Observation(camera_pose=pose, action_id=action.action_id, elapsed_s=1.0))
    return out


def outside_footprint(points, tol: float = 0.1) -> list[np.ndarray]:
    """Points whose (x, y) is more than ``tol`` outside the area: the region holds the voxels
    whose centre is in the box, so a viewpoint may be up to one voxel (0.1 m) beyond it."""
    return [p for p in points if not np.all((p[:2] >= LO[:2] - tol) & (p[:2] <= HI[:2] + tol))]


def test_viewpoints_stay_in_the_area_because_the_cloud_is_cropped():
    """Why the crop: with occupancy_fill_height, furniture outside the bounds adds the space
    below it to the search region, and the planner goes there. Cropped, it does not."""
    builder = GenmosBuilder()
    parsed = builder.parse(config())
    uncropped = builder.build(parsed, ROOM_CLOUD, START, None)
    assert outside_footprint(uncropped.grid.center(np.argwhere(uncropped.region), 0))
    assert outside_footprint(viewpoints(uncropped, 12)), "the uncropped cloud keeps to the area"

    cropped, dropped = crop(ROOM_CLOUD, configured_area(parsed))
    assert dropped > 0
    agent = builder.build(parsed, cropped, START, None)
    assert not outside_footprint(agent.grid.center(np.argwhere(agent.region), 0))
    assert not outside_footprint(viewpoints(agent, 12))


def test_the_servers_plans_stay_in_the_area(stub):
    create(stub, "view-1", config())
    assert send_cloud(stub, "view-1", ROOM_CLOUD).status == pb.SUCCESSFUL
    seen = []
    pose = START
    for _ in range(12):
        plan = stub.PlanAction(pb.PlanActionRequest(robot_id="view-1"), timeout=60)
        assert plan.status == pb.SUCCESSFUL, plan.message
        if plan.WhichOneof("action") == "move":
            pose = convert.pose_from_pb(plan.move.viewpoint, "viewpoint")
            seen.append(pose.position)
        stub.ProcessObservation(
            pb.ProcessObservationRequest(
                robot_id="view-1",
                camera_pose=convert.pose_to_pb(pose),
                action_id=plan.action_id,
                elapsed_s=1.0,
            ),
            timeout=60,
        )
    assert len(seen) >= 6 and not outside_footprint(seen)
    stub.Reset(pb.ResetRequest(robot_id="view-1"), timeout=10)


def test_create_agent_says_which_camera_it_plans_with(stub):
    given = create(stub, "cam-1", config())
    assert not given.camera_default
    assert (given.camera.fov_deg, given.camera.aspect, given.camera.near, given.camera.far) == (
        55.0,
        1.3,
        0.2,
        2.5,
    )
    assert "default camera" not in given.message

    from genmos.local3d.camera import FrustumCamera

    d = FrustumCamera()
    default = create(stub, "cam-2", config(camera=None))
    assert default.camera_default
    assert (default.camera.fov_deg, default.camera.aspect) == (d.fov, d.aspect)
    assert (default.camera.near, default.camera.far) == (d.near, d.far)
    assert "no search.camera" in default.message and "default camera" in default.message
    for rid in ("cam-1", "cam-2"):
        stub.Reset(pb.ResetRequest(robot_id=rid), timeout=10)


def test_the_area_of_each_agent_kind():
    from genmos.server.agents import EchoBuilder

    echo = EchoBuilder().parse({"targets": ["a"], "region": [[0, 0, 0], [1, 2, 3]]})
    box = configured_area(echo)
    np.testing.assert_allclose(box.min, [0, 0, 0])
    np.testing.assert_allclose(box.max, [1, 2, 3])
    real = GenmosBuilder().parse(config())
    np.testing.assert_allclose(configured_area(real).min, LO)
    assert configured_area(GenmosBuilder().parse(config(bounds=None))) is None
    override = Box3D([0, 0, 1], [2, 2, 2])
    assert configured_area(real, override) is override


def test_a_camera_pose_far_outside_the_area_is_refused_at_the_door(stub):
    create(stub, "far-pose", config())
    far = Pose([2.0, 2.0 + 3e3, 1.0])  # 3 km away: kilometres sent as metres, or another frame
    reply = stub.UpdateSearchRegion(
        pb.UpdateSearchRegionRequest(
            robot_id="far-pose",
            camera_pose=convert.pose_to_pb(far),
            point_cloud=pb.PointCloud(xyz=np.asarray(ROOM_CLOUD, "<f4").tobytes()),
        ),
        timeout=60,
    )
    assert reply.status == pb.FAILED
    assert "camera_pose.position" in reply.message and "outside the search area" in reply.message
    assert send_cloud(stub, "far-pose", ROOM_CLOUD).status == pb.SUCCESSFUL  # nothing was broken
    near = Pose([2.0, 2.0 + 9.0, 1.0])  # beyond the walls but within the margin: accepted
    obs = stub.ProcessObservation(
        pb.ProcessObservationRequest(robot_id="far-pose", camera_pose=convert.pose_to_pb(near)),
        timeout=60,
    )
    assert obs.status == pb.SUCCESSFUL, obs.message
    obs = stub.ProcessObservation(
        pb.ProcessObservationRequest(robot_id="far-pose", camera_pose=convert.pose_to_pb(far)),
        timeout=60,
    )
    assert obs.status == pb.FAILED and "outside the search area" in obs.message
