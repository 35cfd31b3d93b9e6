"""Every GenMOS RPC against a real server on a loopback port, and the bad inputs of issue 7.

The server runs the echo agent (genmos.server.echo): deterministic and cheap, so these tests
exercise the protocol, the sessions and the error model, not the search.
"""

from __future__ import annotations

import re
import threading
import time

import grpc
import numpy as np
import pytest
from grpc_health.v1 import health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha import reflection_pb2, reflection_pb2_grpc

from genmos.agent import FindAction, MoveAction, Observation, RegionRequest
from genmos.client import GenMOSClient, GenMOSError
from genmos.geometry import Box3D, Pose
from genmos.proto import genmos_pb2 as pb
from genmos.proto import genmos_pb2_grpc as pb_grpc
from genmos.server.agents import EchoBuilder
from genmos.server.service import SERVICE_NAME, GenMOSServer
from genmos.types import Detection

POSE = Pose([0.5, 0.5, 1.0])
# inside the echo agent's area (its default region [0, 0, 0] .. [4, 4, 2] m): nothing is cropped
CLOUD = np.random.default_rng(0).random((200, 3)) * [4, 4, 2]


@pytest.fixture(scope="module")
def server():
    with GenMOSServer(port=0, agent="echo", max_workers=16) as s:
        yield s


@pytest.fixture()
def client(server):
    with GenMOSClient(server.address, timeout_s=10) as c:
        yield c


@pytest.fixture()
def robot(client, request):
    """A built echo agent for this test, reset afterwards."""
    rid = re.sub(r"[^A-Za-z0-9_]", "_", request.node.name)[:100]
    client.create_agent(rid, {"targets": ["cup", "book"], "seed": 7, "region_every": 0})
    client.update_search_region(rid, CLOUD, POSE)
    yield rid
    try:
        client.reset(rid)
    except GenMOSError:
        pass


def stub(server) -> tuple[grpc.Channel, pb_grpc.GenMOSStub]:
    ch = grpc.insecure_channel(server.address)
    return ch, pb_grpc.GenMOSStub(ch)


def assert_failed(excinfo, *words):
    msg = str(excinfo.value)
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"


# -- health, reflection -------------------------------------------------------------------


def test_health_serving(server):
    with grpc.insecure_channel(server.address) as ch:
        h = health_pb2_grpc.HealthStub(ch)
        for name in ("", SERVICE_NAME):
            reply = h.Check(health_pb2.HealthCheckRequest(service=name), timeout=5)
            assert reply.status == health_pb2.HealthCheckResponse.SERVING


def test_reflection_lists_the_service(server):
    with grpc.insecure_channel(server.address) as ch:
        r = reflection_pb2_grpc.ServerReflectionStub(ch)
        replies = list(
            r.ServerReflectionInfo(
                iter([reflection_pb2.ServerReflectionRequest(list_services="")]), timeout=5
            )
        )
        names = {s.name for s in replies[0].list_services_response.service}
        assert SERVICE_NAME in names and "grpc.health.v1.Health" in names


def test_binds_loopback_by_default():
    s = GenMOSServer(port=0, agent="echo")
    assert s.host == "127.0.0.1"


# -- every RPC, in the protocol's order ---------------------------------------------------


def test_full_session_every_rpc(client):
    rid = "every-rpc"
    assert "UpdateSearchRegion" in client.create_agent(
        rid, {"targets": ["cup"], "seed": 1, "region_every": 2}
    )
    st = client.creation_status(rid)
    assert st.status == "PENDING" and "UpdateSearchRegion" in st.message
    assert "planner set" in client.create_planner(rid, {"kind": "greedy", "num_sims": 5})

    events = []
    stream = client.listen(rid)
    reader = threading.Thread(target=lambda: events.extend(stream), daemon=True)
    reader.start()

    assert client.update_search_region(rid, CLOUD, POSE) == len(CLOUD)
    assert client.creation_status(rid).status == "SUCCESSFUL"

    plan = client.plan_action(rid)
    assert (
        isinstance(plan.action, MoveAction) and plan.action.action_id and plan.planning_time_s >= 0
    )
    det = Detection("cup", Box3D([1.0, 1.0, 1.0], [0.2, 0.2, 0.2]))
    res = client.process_observation(
        rid, Observation(POSE, [det], action_id=plan.action.action_id, elapsed_s=1.5)
    )
    assert res.report.labelled == {"cup": 1} and not res.done

    plan = client.plan_action(rid)  # the echo agent Finds after a detection
    assert isinstance(plan.action, FindAction)
    res = client.process_observation(rid, Observation(POSE, [], action_id=plan.action.action_id))
    assert res.done and set(res.found) == {"cup"}
    np.testing.assert_allclose(res.found["cup"].position, [1.0, 1.0, 1.0])

    plan = client.plan_action(rid)  # region_every=2: the 4th plan is a RegionRequest... or a move
    while not isinstance(plan.action, RegionRequest):
        client.process_observation(rid, Observation(POSE, [], action_id=plan.action.action_id))
        plan = client.plan_action(rid)
    assert client.update_search_region(rid, CLOUD[:10], POSE, action_id=plan.action.action_id) == 10

    beliefs = client.object_beliefs(rid, level=1)
    b = beliefs["cup"]
    assert b.level == 1 and b.voxel_size > 0 and b.found
    assert b.centres.shape == (64, 3) and b.probs.shape == (64,)
    assert abs(b.probs.sum() - 1) < 1e-9
    summary = client.object_beliefs(rid, summary_only=True)["cup"]
    assert summary.centres.shape == (0, 3) and summary.peak_prob > 0

    rb = client.robot_belief(rid)
    assert rb.done and rb.pending_action_id is None and rb.camera_pose == POSE

    assert "greedy" in client.create_planner(rid, "kind: greedy")
    assert "reset" in client.reset(rid)
    reader.join(5)
    assert not reader.is_alive(), "Reset must end the robot's stream"
    kinds = [e.kind for e in events]
    assert kinds[0] == "listening" and kinds[-1] == "reset"
    assert "found" in kinds and "region_request" in kinds
    rr = next(e for e in events if e.kind == "region_request")
    assert rr.action_id == plan.action.action_id
    np.testing.assert_array_equal(rr.box.center, plan.action.box.center)
    np.testing.assert_array_equal(rr.box.size, plan.action.box.size)
    assert [e.seq for e in events] == list(range(1, len(events) + 1))
    st = client.creation_status(rid)
    assert st.status == "FAILED" and "unknown" in st.message and "CreateAgent" in st.message


def test_plan_refused_until_last_action_reported(client, robot):
    first = client.plan_action(robot).action
    with pytest.raises(GenMOSError) as e:
        client.plan_action(robot)
    assert_failed(e, first.action_id, "not been reported finished", "ProcessObservation")
    # partial feedback keeps the action pending
    client.process_observation(
        robot, Observation(POSE, action_id=first.action_id, action_finished=False)
    )
    assert client.robot_belief(robot).pending_action_id == first.action_id
    with pytest.raises(GenMOSError):
        client.plan_action(robot)
    client.process_observation(robot, Observation(POSE, action_id=first.action_id))
    assert client.plan_action(robot).action.action_id != first.action_id


def test_mismatched_action_id_fails_and_keeps_state(client, robot):
    a = client.plan_action(robot).action
    with pytest.raises(GenMOSError) as e:
        client.process_observation(robot, Observation(POSE, action_id="nope"))
    assert_failed(e, "'nope'", "does not match", a.action_id)
    assert client.robot_belief(robot).pending_action_id == a.action_id
    client.process_observation(robot, Observation(POSE, action_id=a.action_id))
    with pytest.raises(GenMOSError) as e:  # nothing pending now
        client.process_observation(robot, Observation(POSE, action_id=a.action_id))
    assert_failed(e, "no planned action is pending")


def test_unsolicited_frame_is_accepted(client, robot):
    res = client.process_observation(robot, Observation(POSE, [Detection("book")]))
    assert res.report.labelled["book"] == 1


def test_unknown_object_detection_is_reported_not_fatal(client, robot):
    res = client.process_observation(robot, Observation(POSE, [Detection("sofa")]))
    assert res.report.ignored and "not a target" in res.report.ignored[0][1]


def test_box2d_detection_labels_a_column(server, robot):
    ch, s = stub(server)
    with ch:
        req = pb.ProcessObservationRequest(
            robot_id=robot, camera_pose=pb.Pose(rotation=pb.Quaternion(w=1))
        )
        req.detections.add(object_id="cup", box_2d=pb.Box2D(x_min=1, y_min=1, x_max=1.5, y_max=1.5))
        reply = s.ProcessObservation(req, timeout=5)
        assert reply.status == pb.SUCCESSFUL, reply.message
        bad = pb.ProcessObservationRequest(
            robot_id=robot, camera_pose=pb.Pose(rotation=pb.Quaternion(w=1))
        )
        bad.detections.add(object_id="cup", box_2d=pb.Box2D(x_min=2, y_min=1, x_max=1, y_max=1.5))
        reply = s.ProcessObservation(bad, timeout=5)
        assert reply.status == pb.FAILED and "detections[0].box_2d" in reply.message


# -- bad input: each a FAILED status with a message, the server and other robots keep going --


@pytest.mark.parametrize(
    "config, words",
    [
        (b"targets: [cup\n", ["invalid YAML", "line"]),
        (b"- just\n- a list\n", ["expected a YAML mapping"]),
        (b"\xff\xfe\x00", ["not UTF-8"]),
        (b"targets: [cup]\nsed: 3\n", ["unknown keys", "sed"]),
        (b"seed: 3\n", ["config.targets"]),
        (b"targets: [cup]\ngrid: 6\n", ["config.grid", "power of two"]),
        (b"!!python/object/apply:os.system ['true']\n", ["invalid YAML"]),
    ],
)
def test_malformed_config(client, robot, config, words):
    with pytest.raises(GenMOSError) as e:
        client.create_agent("bad-config", config)
    assert_failed(e, "CreateAgent", *words)
    st = client.creation_status("bad-config")  # nothing was registered
    assert st.status == "FAILED" and "unknown" in st.message
    assert client.plan_action(robot).action  # another robot is untouched


def test_nan_points_are_refused_before_the_agent_sees_them(server, client, robot):
    ch, s = stub(server)
    with ch:
        s.CreateAgent(
            pb.CreateAgentRequest(robot_id="nan-robot", config=b"targets: [cup]"), timeout=5
        )
        pts = CLOUD.astype(np.float32).copy()
        pts[3, 1] = np.nan
        pts[9, 0] = np.inf
        req = pb.UpdateSearchRegionRequest(
            robot_id="nan-robot",
            camera_pose=pb.Pose(rotation=pb.Quaternion(w=1)),
            point_cloud=pb.PointCloud(xyz=pts.tobytes()),
        )
        reply = s.UpdateSearchRegion(req, timeout=5)
        assert reply.status == pb.FAILED
        assert (
            "point_cloud.xyz" in reply.message
            and "2 of 200" in reply.message
            and "index 3" in reply.message
        )
        assert client.creation_status("nan-robot").status == "PENDING"  # not built, not failed
        req.point_cloud.xyz = pts.tobytes()[:-4]
        reply = s.UpdateSearchRegion(req, timeout=5)
        assert reply.status == pb.FAILED and "12 bytes" in reply.message
        # the same in ProcessObservation, on a built agent
        obs = pb.ProcessObservationRequest(
            robot_id=robot,
            camera_pose=pb.Pose(rotation=pb.Quaternion(w=1)),
            point_cloud=pb.PointCloud(xyz=pts.tobytes()),
        )
        reply = s.ProcessObservation(obs, timeout=5)
        assert reply.status == pb.FAILED and "not finite" in reply.message
    client.reset("nan-robot")
    assert client.plan_action(robot).action


def test_bad_poses(server, robot):
    ch, s = stub(server)
    with ch:
        reply = s.ProcessObservation(pb.ProcessObservationRequest(robot_id=robot), timeout=5)
        assert reply.status == pb.FAILED and "camera_pose: required" in reply.message
        zero_q = pb.ProcessObservationRequest(robot_id=robot, camera_pose=pb.Pose())
        reply = s.ProcessObservation(zero_q, timeout=5)
        assert (
            reply.status == pb.FAILED
            and "camera_pose" in reply.message
            and "quaternion" in reply.message
        )
        nan_p = pb.ProcessObservationRequest(
            robot_id=robot,
            camera_pose=pb.Pose(position=pb.Vec3(x=float("nan")), rotation=pb.Quaternion(w=1)),
        )
        reply = s.ProcessObservation(nan_p, timeout=5)
        assert reply.status == pb.FAILED and "position" in reply.message
        neg = pb.ProcessObservationRequest(
            robot_id=robot, camera_pose=pb.Pose(rotation=pb.Quaternion(w=1)), elapsed_s=-1
        )
        reply = s.ProcessObservation(neg, timeout=5)
        assert reply.status == pb.FAILED and "elapsed_s" in reply.message


@pytest.mark.parametrize(
    "rpc, request_cls",
    [
        ("GetAgentCreationStatus", pb.GetAgentCreationStatusRequest),
        ("UpdateSearchRegion", pb.UpdateSearchRegionRequest),
        ("ProcessObservation", pb.ProcessObservationRequest),
        ("GetObjectBeliefs", pb.GetObjectBeliefsRequest),
        ("GetRobotBelief", pb.GetRobotBeliefRequest),
        ("CreatePlanner", pb.CreatePlannerRequest),
        ("PlanAction", pb.PlanActionRequest),
        ("Reset", pb.ResetRequest),
    ],
)
def test_unknown_robot_id(server, rpc, request_cls):
    ch, s = stub(server)
    with ch:
        reply = getattr(s, rpc)(request_cls(robot_id="ghost"), timeout=5)
        assert reply.status == pb.FAILED and reply.robot_id == "ghost"
        assert "'ghost' is unknown" in reply.message and "CreateAgent" in reply.message
        reply = getattr(s, rpc)(request_cls(robot_id=""), timeout=5)
        assert reply.status == pb.FAILED and "robot_id: required" in reply.message


def test_bad_robot_ids(client):
    for rid in ("has space", "x" * 129, "tab\there"):
        with pytest.raises(GenMOSError) as e:
            client.create_agent(rid, {"targets": ["cup"]})
        assert_failed(e, "robot_id")


def test_create_agent_twice(client, robot):
    with pytest.raises(GenMOSError) as e:
        client.create_agent(robot, {"targets": ["cup"]})
    assert_failed(e, "already has an agent", "Reset")
    client.create_agent("pending-twice", {"targets": ["cup"]})
    client.create_agent("pending-twice", {"targets": ["mug"]})  # a pending config may be replaced
    client.update_search_region("pending-twice", None, POSE)
    assert set(client.object_beliefs("pending-twice", summary_only=True)) == {"mug"}
    client.reset("pending-twice")


def test_bad_planner_config(client, robot):
    for cfg, words in (
        ({"kind": "astar"}, ["planner.kind", "pouct"]),
        ({"num_sims": 0}, ["planner.num_sims"]),
        ({"depth": 3}, ["planner.depth", "unknown key", "max_depth"]),
        ("[1, 2]", ["expected a YAML mapping"]),
    ):
        with pytest.raises(GenMOSError) as e:
            client.create_planner(robot, cfg)
        assert_failed(e, "CreatePlanner", *words)


def test_belief_request_errors(client, robot):
    with pytest.raises(GenMOSError) as e:
        client.object_beliefs(robot, ["sofa"])
    assert_failed(e, "object_ids", "sofa", "cup")
    with pytest.raises(GenMOSError) as e:
        client.object_beliefs(robot, level=9)  # grid 8 has levels 0..3
    assert_failed(e, "level", "0..3")
    assert client.object_beliefs(robot, level=3)["cup"].centres.shape == (1, 3)


def test_calls_before_the_agent_is_built(client):
    client.create_agent("unbuilt", {"targets": ["cup"]})
    for call in (lambda: client.plan_action("unbuilt"), lambda: client.object_beliefs("unbuilt")):
        with pytest.raises(GenMOSError) as e:
            call()
        assert_failed(e, "no agent yet", "UpdateSearchRegion")
    with pytest.raises(GenMOSError) as e:
        client.update_search_region("unbuilt", None, POSE, action_id="x")
    assert_failed(e, "action_id", "must be empty")
    client.reset("unbuilt")


def test_region_box_only_when_building(client, robot):
    with pytest.raises(GenMOSError) as e:
        client.update_search_region(robot, CLOUD, POSE, region_box=Box3D([1, 1, 1], [1, 1, 1]))
    assert_failed(e, "region_box", "Reset")


class _Exploding:
    """An agent whose every call fails, to show failures stay inside one session."""

    def plan(self):
        raise ZeroDivisionError("boom in plan")

    def update(self, observation):
        raise MemoryError("boom in update")

    def found(self):
        return {}

    def beliefs(self):
        raise AttributeError("boom in beliefs")

    def object_belief(self, object_id, level=0):
        raise AttributeError("boom")

    done = False


class _FlakyBuilder(EchoBuilder):
    def build(self, parsed, point_cloud, camera_pose, region_box):
        if parsed.targets == ("explode",):
            return _Exploding()
        if point_cloud is None:
            raise ValueError("this builder needs a point cloud")
        return super().build(parsed, point_cloud, camera_pose, region_box)


def test_agent_failures_become_failed_statuses():
    with (
        GenMOSServer(port=0, agent=_FlakyBuilder(), max_workers=4) as server,
        GenMOSClient(server.address) as c,
    ):
        c.create_agent("x", {"targets": ["explode"]})
        c.update_search_region("x", None, POSE)
        for call, word in (
            (lambda: c.plan_action("x"), "ZeroDivisionError: boom in plan"),
            (lambda: c.process_observation("x", Observation(POSE)), "MemoryError: boom in update"),
            (lambda: c.object_beliefs("x"), "AttributeError: boom in beliefs"),
        ):
            with pytest.raises(GenMOSError) as e:
                call()
            assert_failed(e, word)
        # a build that fails: FAILED creation status with the reason, and a retry works
        c.create_agent("y", {"targets": ["cup"]})
        with pytest.raises(GenMOSError) as e:
            c.update_search_region("y", None, POSE)
        assert_failed(e, "building the agent failed", "needs a point cloud")
        st = c.creation_status("y")
        assert st.status == "FAILED" and "needs a point cloud" in st.message
        with pytest.raises(GenMOSError) as e:
            c.plan_action("y")
        assert_failed(e, "creation failed")
        c.update_search_region("y", CLOUD, POSE)
        assert c.creation_status("y").status == "SUCCESSFUL"
        assert c.plan_action("y").action
        assert server.service.in_flight == 0


def test_oversized_message_is_refused_and_others_continue():
    limit = 1 << 20
    with GenMOSServer(port=0, agent="echo", max_message_bytes=limit, max_workers=4) as server:
        with GenMOSClient(server.address, max_message_bytes=8 * limit) as c:
            c.create_agent("big", {"targets": ["cup"]})
            c.create_agent("small", {"targets": ["cup"]})
            c.update_search_region("small", CLOUD, POSE)
            huge = np.zeros((limit // 12 + 1000, 3))
            with pytest.raises(GenMOSError) as e:
                c.update_search_region("big", huge, POSE)
            assert e.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED
            assert c.creation_status("big").status == "PENDING"
            assert c.plan_action("small").action
            c.update_search_region("big", huge[:1000], POSE)
            assert c.creation_status("big").status == "SUCCESSFUL"


def test_client_refuses_bad_arrays_before_sending(client, robot):
    with pytest.raises(ValueError, match="point_cloud: expected an \\(N, 3\\)"):
        client.update_search_region(robot, np.zeros((4, 2)), POSE)
    with pytest.raises(ValueError, match="level"):
        client.object_beliefs(robot, level=-1)


# -- ListenServer ---------------------------------------------------------------------------


def test_listen_unknown_robot_gets_one_failed_message(client):
    events = list(client.listen("nobody"))
    assert len(events) == 1 and events[0].kind == "failed" and "CreateAgent" in events[0].message


def test_listen_cap_per_robot(server, client, robot):
    streams = [client.listen(robot) for _ in range(server.registry.max_listeners_per_robot)]
    firsts = [next(iter(s)) for s in streams]
    assert all(e.kind == "listening" for e in firsts)
    extra = list(client.listen(robot))
    assert len(extra) == 1 and extra[0].kind == "failed" and "already has" in extra[0].message
    for s in streams:
        s.cancel()
    deadline = time.monotonic() + 5
    while server.service.streams and time.monotonic() < deadline:
        time.sleep(0.01)
    assert server.service.streams == 0 and server.registry.listeners == 0


def test_stream_cancel_mid_stream_leaves_the_session_working(server, client, robot):
    stream = client.listen(robot)
    it = iter(stream)
    assert next(it).kind == "listening"
    stream.cancel()
    assert list(it) == []  # ends quietly on the client
    deadline = time.monotonic() + 5
    while server.service.streams and time.monotonic() < deadline:
        time.sleep(0.01)
    assert server.service.streams == 0
    assert client.plan_action(robot).action  # the robot's session is unaffected


def test_stop_ends_streams_quickly():
    server = GenMOSServer(port=0, agent="echo", max_workers=4)
    server.start()
    c = GenMOSClient(server.address)
    c.create_agent("r", {"targets": ["cup"]})
    stream = c.listen("r")
    got = []
    t = threading.Thread(target=lambda: got.extend(stream))
    t.start()
    time.sleep(0.2)
    t0 = time.monotonic()
    server.stop(grace=1.0)
    t.join(3)
    assert not t.is_alive() and time.monotonic() - t0 < 2.5
    assert got[-1].kind == "reset" and "stopping" in got[-1].message
    c.close()


def test_planner_config_takes_every_option_with_its_type():
    """CreatePlanner checks its mapping with the mission schema's planner section, strictly:
    a value of the wrong type is refused, not coerced."""
    from genmos.server.agents import planner_from_dict

    cfg = planner_from_dict(
        {"turn_in_place": False, "implicit_look": "target", "seconds_per_step": None}
    )
    assert (cfg.turn_in_place, cfg.implicit_look, cfg.seconds_per_step) == (False, "target", None)
    assert planner_from_dict({"seconds_per_step": 3}).seconds_per_step == 3.0
    assert planner_from_dict({"planner": {"num_sims": 7}}).num_sims == 7
    for bad, words in (
        ({"seconds_per_step": 0}, "planner.seconds_per_step"),
        ({"turn_in_place": 1}, "planner.turn_in_place: .*valid boolean"),
        ({"turn_in_place": "yes"}, "planner.turn_in_place"),
        ({"implicit_look": "peak"}, "planner.implicit_look"),
        ({"max_depth": True}, "planner.max_depth: .*valid integer"),
        ({"num_sims": "3"}, "planner.num_sims"),
        ({"exploration_const": float("inf")}, "planner.exploration_const: .*finite"),
        ({"planning_time": float("nan")}, "planner.planning_time"),
    ):
        with pytest.raises(ValueError, match=words):
            planner_from_dict(bad)
