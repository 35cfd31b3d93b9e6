"""RemoteSearchAgent: the SearchAgent facade over gRPC, and seeded searches driven end to end
through a real server (the echo agent, then the real LocalSearchAgent from a mission config)."""

from __future__ import annotations

import numpy as np
import pytest

from genmos.agent import FindAction, MoveAction, Observation, RegionRequest, SearchAgent
from genmos.client import (
    GenMOSClient,
    GenMOSError,
    RemoteSearchAgent,
    default_robot_id,
    remote_agent,
)
from genmos.geometry import Box3D, Pose, look_at
from genmos.local3d.camera import FrustumCamera
from genmos.server.bench import local16_mission
from genmos.server.echo import EchoAgent, EchoConfig
from genmos.server.service import GenMOSServer
from genmos.types import Detection

POSE = Pose([0.5, 0.5, 1.0])


@pytest.fixture(scope="module")
def echo_server():
    with GenMOSServer(port=0, agent="echo", max_workers=8) as s:
        yield s


def test_remote_agent_is_a_search_agent_and_matches_its_in_process_twin(echo_server):
    config = {"targets": ["cup", "book"], "seed": 5, "region_every": 4}
    local = EchoAgent(EchoConfig.from_dict(config), None, POSE)
    with RemoteSearchAgent(echo_server.address, "twin", config, None, POSE) as remote:
        assert isinstance(remote, SearchAgent)
        for k in range(12):
            a, b = local.plan(), remote.plan()
            assert type(a) is type(b) and a.action_id == b.action_id
            if isinstance(a, MoveAction):
                np.testing.assert_allclose(a.viewpoint.position, b.viewpoint.position)
            dets = [Detection("book", Box3D([1.2, 2.0, 0.4], [0.1, 0.1, 0.1]))] if k == 2 else []
            pc = np.ones((3, 3)) if isinstance(a, RegionRequest) else None
            ra = local.update(Observation(POSE, dets, point_cloud=pc, action_id=a.action_id))
            rb = remote.update(Observation(POSE, dets, point_cloud=pc, action_id=b.action_id))
            assert ra.labelled == rb.labelled and ra.visible == rb.visible
        assert remote.found() == local.found() and set(remote.found()) == {"book"}
        assert remote.done == local.done is False
        for oid in ("cup", "book"):
            for level in (0, 2):
                ca, pa = local.object_belief(oid, level)
                cb, pb_ = remote.object_belief(oid, level)
                np.testing.assert_allclose(cb, ca, atol=1e-6)  # centres travel as float32
                np.testing.assert_array_equal(pb_, pa)  # probabilities as float64
        sa, sb = local.beliefs(), remote.beliefs()
        assert sa.keys() == sb.keys()
        for oid in sa:
            assert sa[oid].peak_prob == sb[oid].peak_prob and sa[oid].found == sb[oid].found
    with GenMOSClient(echo_server.address) as c:  # close() freed the server-side session
        assert c.creation_status("twin").status == "FAILED"


def test_remote_agent_errors_are_genmos_errors(echo_server):
    with pytest.raises(GenMOSError, match="config.targets"):
        RemoteSearchAgent(echo_server.address, "bad", {"seed": 1}, None, POSE)
    with RemoteSearchAgent(echo_server.address, "twice", {"targets": ["cup"]}, None, POSE) as agent:
        agent.plan()
        with pytest.raises(GenMOSError, match="not been reported finished"):
            agent.plan()
        with pytest.raises(GenMOSError, match="already has an agent"):
            RemoteSearchAgent(echo_server.address, "twice", {"targets": ["cup"]}, None, POSE)
        replaced = RemoteSearchAgent(
            echo_server.address, "twice", {"targets": ["mug"]}, None, POSE, replace=True
        )
        assert set(replaced.beliefs()) == {"mug"}
        replaced.close()


def test_remote_agent_seam_and_default_ids(echo_server):
    ids = {default_robot_id() for _ in range(3)}
    assert len(ids) == 3
    agent = remote_agent(echo_server.address, "targets: [cup]\n", None, POSE)
    try:
        assert isinstance(agent.plan(), MoveAction)
    finally:
        agent.close()
    with pytest.raises(GenMOSError) as e:
        GenMOSClient("127.0.0.1:1", timeout_s=2).wait_ready(0.5)
    assert "no GenMOS server" in str(e.value)


# -- the real local search, from a mission-style config, through gRPC ---------------------


def floor(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Points on the grid ``xs`` x ``ys`` at z = 0. Points travel as float32: they are rounded
    here so the in-process twin sees the very same cloud."""
    grid = np.stack(np.meshgrid(xs, ys, [0.0], indexing="ij"), -1).reshape(-1, 3)
    return grid.astype(np.float32).astype(np.float64)


CAMERA = FrustumCamera(60.0, 1.0, 0.2, 2.0)
TARGET = np.array([1.3, 2.1, 0.4])
FLOOR = floor(np.linspace(0, 3.2, 17), np.linspace(0, 3.2, 17))


def local_mission(planner: dict) -> dict:
    """The server benches' 16^3 mission (seed 3) with this test's camera and ``planner``."""
    mission = local16_mission(3)
    mission["search"]["camera"] = {
        "fov_deg": CAMERA.fov,
        "aspect": CAMERA.aspect,
        "near": CAMERA.near,
        "far": CAMERA.far,
    }
    mission["search"]["planner"] = planner
    return mission


def detect(pose: Pose) -> list[Detection]:
    """The test world: one cup, seen whenever it is inside the frustum (the room is empty)."""
    if CAMERA.in_frustum(pose, TARGET[None])[0]:
        return [Detection("cup", Box3D(TARGET, [0.12] * 3))]
    return []


def run_search(
    agent, pose: Pose, max_steps: int = 40, seen=detect, region=None
) -> list[tuple[str, str]]:
    """Plan and report (``seen(pose)`` detects) until done; the (kind, id) of each action. A
    RegionRequest goes to ``region(action, pose)``; without it, none may come."""
    agent.update(Observation(pose, seen(pose)))
    trace = []
    while not agent.done and len(trace) < max_steps:
        action = agent.plan()
        trace.append((type(action).__name__, action.action_id))
        if isinstance(action, RegionRequest):
            assert region is not None, action
            region(action, pose)
            continue
        if isinstance(action, MoveAction):
            pose = action.viewpoint
        agent.update(Observation(pose, seen(pose), action_id=action.action_id, elapsed_s=0.5))
    return trace


@pytest.fixture(scope="module")
def genmos_server():
    pytest.importorskip("genmos.mission.build")
    pytest.importorskip("genmos.local3d.agent")
    with GenMOSServer(port=0, agent="genmos", max_workers=8) as s:
        yield s


@pytest.mark.parametrize(
    "planner", [{"kind": "greedy"}, {"kind": "pouct", "num_sims": 30, "max_depth": 4}]
)
def test_seeded_local_search_through_grpc_finds_the_target(genmos_server, planner):
    from genmos.local3d.agent import LocalSearchAgent
    from genmos.mission.build import agent_config_from_dict

    mission = local_mission(planner)
    start = look_at([0.2, 0.2, 1.0], [1.6, 1.6, 0.5])
    local = LocalSearchAgent(agent_config_from_dict(mission), FLOOR, start)
    expected = run_search(local, start)
    assert local.done, "the in-process search should find the cup"

    with RemoteSearchAgent(
        genmos_server.address, f"local-{planner['kind']}", mission, FLOOR, start
    ) as remote:
        trace = run_search(remote, start)
        assert remote.done and trace == expected  # same seed, same search, over the wire
        found = remote.found()["cup"]
        assert np.linalg.norm(np.asarray(found.position) - TARGET) < 0.2
        assert trace[-1][0] == FindAction.__name__
        centres, probs = remote.object_belief("cup", level=1)
        assert centres.shape == (len(probs), 3) and abs(probs.sum() - 1) < 1e-6
        with pytest.raises(GenMOSError, match=r"level: expected 0\.\.4"):
            remote.object_belief("cup", level=5)
        with pytest.raises(GenMOSError, match="nothing to plan"):
            remote.plan()


def test_mission_config_errors_name_the_field(genmos_server):
    bad = local_mission({"kind": "greedy"})
    bad["targets"][0]["size"] = [0.1, 0]
    with GenMOSClient(genmos_server.address) as c:
        with pytest.raises(GenMOSError, match=r"targets\[0\]\.size"):
            c.create_agent("bad-mission", bad)
        bad = local_mission({"kind": "greedy"})
        bad["search"]["octree_size"] = 12
        with pytest.raises(GenMOSError, match="octree_size"):
            c.create_agent("bad-mission", bad)


def test_create_planner_before_build_is_used(genmos_server):
    mission = local_mission({"kind": "pouct", "num_sims": 30, "max_depth": 4})
    start = look_at([0.2, 0.2, 1.0], [1.6, 1.6, 0.5])
    with RemoteSearchAgent(
        genmos_server.address, "planner-swap", mission, FLOOR, start, planner={"kind": "greedy"}
    ) as remote:
        from genmos.local3d.agent import LocalSearchAgent
        from genmos.mission.build import agent_config_from_dict

        local = LocalSearchAgent(
            agent_config_from_dict(local_mission({"kind": "greedy"})), FLOOR, start
        )
        assert run_search(remote, start) == run_search(local, start)


def test_mission_runner_remote_mode_builds_a_remote_agent(genmos_server):
    build = pytest.importorskip("genmos.mission.build")
    schema = pytest.importorskip("genmos.mission.schema")
    data = local_mission({"kind": "greedy"})
    data.update(robot={"plugin": "sim"}, detector={"plugin": "sim"}, server=genmos_server.address)
    mission = schema.parse(data, schema.Mission)
    start = look_at([0.2, 0.2, 1.0], [1.6, 1.6, 0.5])
    agent = build.make_agent(mission, None, FLOOR, start, CAMERA)
    try:
        assert isinstance(agent, RemoteSearchAgent)
        run_search(agent, start)
        assert agent.done
    finally:
        agent.close()


# -- the hierarchical search (2D + 3D), whose RegionRequests travel to the client -----------

BIG_TARGET = np.array([5.2, 3.9, 0.3])
BIG_FLOOR = floor(np.arange(0, 8.01, 0.2), np.arange(0, 6.01, 0.2))


def hierarchical_mission() -> dict:
    return {
        "targets": [{"id": "cat", "size": [0.2, 0.2, 0.2]}],
        "search": {
            "mode": "hierarchical",
            "camera": {
                "fov_deg": CAMERA.fov,
                "aspect": CAMERA.aspect,
                "near": CAMERA.near,
                "far": CAMERA.far,
            },
            "planner": {"kind": "greedy"},
            "view_graph": {"num_candidates": 200, "height_range": [0.3, 1.2]},
            "hierarchical": {
                "local_octree_size": 16,
                "local_resolution": 0.2,
                "planner": {"kind": "greedy"},
            },
        },
        "area": {"bounds": {"min": [0, 0, 0], "max": [8, 6, 1.6]}, "point_cloud": "none"},
        "seed": 4,
    }


def run_hierarchical(agent, pose: Pose, answer, max_steps: int = 120) -> list[tuple[str, str]]:
    def seen(p: Pose) -> list[Detection]:
        if CAMERA.in_frustum(p, BIG_TARGET[None])[0]:
            return [Detection("cat", Box3D(BIG_TARGET, [0.2] * 3))]
        return []

    def region(action: RegionRequest, pose: Pose) -> None:
        inside = np.all((BIG_FLOOR >= action.box.min) & (BIG_FLOOR <= action.box.max), axis=1)
        answer(action, BIG_FLOOR[inside], pose)

    return run_search(agent, pose, max_steps, seen, region)


def test_hierarchical_search_through_grpc_finds_the_target(genmos_server):
    pytest.importorskip("genmos.global2d.hierarchy")
    from genmos.server.agents import GenmosBuilder

    mission = hierarchical_mission()
    start = look_at([0.5, 0.5, 1.0], [2.0, 2.0, 0.5])
    builder = GenmosBuilder()
    twin = builder.build(builder.parse(mission), BIG_FLOOR, start, None)  # what the server builds

    def answer_in_process(action, points, pose):
        twin.update(Observation(pose, point_cloud=points, action_id=action.action_id))

    expected = run_hierarchical(twin, start, answer_in_process)
    assert twin.done

    with GenMOSClient(genmos_server.address) as c:
        remote = RemoteSearchAgent(c, "hier", mission, BIG_FLOOR, start)
        stream = c.listen("hier")
        events = []
        import threading

        reader = threading.Thread(target=lambda: events.extend(stream), daemon=True)
        reader.start()
        trace = run_hierarchical(
            remote, start, lambda a, pts, pose: remote.answer_region(a.action_id, pts, pose)
        )
        assert remote.done and trace == expected
        assert np.linalg.norm(np.asarray(remote.found()["cat"].position) - BIG_TARGET) < 0.3
        remote.close()
        reader.join(5)
    regions = [a for kind, a in trace if kind == "RegionRequest"]
    assert [e.action_id for e in events if e.kind == "region_request"] == regions
