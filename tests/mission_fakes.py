"""A scripted robot, a detector and a search agent for the mission-runner tests (all instant)."""

from __future__ import annotations

import threading

import numpy as np

from genmos.agent import (
    BeliefSummary,
    FindAction,
    FoundObject,
    MoveAction,
    Observation,
    RegionRequest,
)
from genmos.geometry import Box3D, Pose, look_at
from genmos.local3d.camera import FrustumCamera
from genmos.mission.runner import run_mission
from genmos.mission.schema import Mission, parse
from genmos.plugins import hookimpl
from genmos.plugins.interfaces import (
    CameraFrame,
    Detector,
    MoveResult,
    MoveStatus,
    RobotDriver,
    RobotError,
)
from genmos.plugins.manager import PluginRegistry, discover
from genmos.types import Detection, UpdateReport

CUP = np.array([2.0, 1.0, 0.5])
START = np.array([0.0, 0.0, 1.0])
VIEWS = [
    np.array([1.0, 0.0, 1.0]),
    np.array([1.0, 2.0, 1.0]),
    np.array([2.0, 0.2, 1.0]),
]  # the last sees the cup


class ScriptedDriver(RobotDriver):
    """A robot whose moves follow ``params["moves"]``: ok | fail | timeout | raise | robot_error |
    interrupt | hang; once the script is used up every move succeeds. ``capture`` can fail too
    (``params["capture"]``: ok | raise | hang at the given call number). Each move takes
    ``params["move_s"]`` of simulated robot time."""

    instances: list[ScriptedDriver] = []

    def __init__(self, params: dict):
        self.moves = list(params.get("moves", []))
        self.capture_script = dict(params.get("capture", {}))
        self.move_s = float(params.get("move_s", 2.0))
        self.pose = look_at(START, CUP)
        self.now = 0.0
        self.calls: list[str] = []
        self.closed = 0
        self.connected = False
        self.released = threading.Event()
        ScriptedDriver.instances.append(self)

    def connect(self):
        self.calls.append("connect")
        self.connected = True

    def camera_pose(self) -> Pose:
        return self.pose

    def camera_model(self) -> FrustumCamera:
        return FrustumCamera(fov=50.0, aspect=1.3, near=0.2, far=2.5)

    def point_cloud(self, region: Box3D | None = None) -> np.ndarray:
        self.calls.append(
            "point_cloud" if region is None else f"point_cloud {region.center.tolist()}"
        )
        return np.array([[2.0, 1.0, 0.4], [2.1, 1.0, 0.4], [0.5, 0.5, 0.0]])

    def clock(self) -> float:
        return self.now

    def move_to(self, viewpoint: Pose, timeout_s: float = 60.0) -> MoveResult:
        outcome = self.moves.pop(0) if self.moves else "ok"
        self.calls.append(f"move {outcome}")
        if outcome == "raise":
            raise RuntimeError("motor fault")
        if outcome == "robot_error":
            raise RobotError("lost connection to the robot")
        if outcome == "interrupt":
            raise KeyboardInterrupt
        if outcome == "hang":
            self.released.wait(10.0)  # returns once close() is called
            return MoveResult(MoveStatus.FAILED, "aborted by close()")
        self.now += self.move_s
        if outcome == "fail":
            return MoveResult(MoveStatus.FAILED, "path blocked", elapsed_s=0.5)
        if outcome == "timeout":
            return MoveResult(MoveStatus.TIMEOUT, "took too long", elapsed_s=1.0)
        self.pose = viewpoint
        return MoveResult(MoveStatus.SUCCESS, elapsed_s=self.move_s, final_pose=viewpoint)

    def capture(self) -> CameraFrame:
        n = sum(c == "capture" for c in self.calls) + 1
        self.calls.append("capture")
        what = self.capture_script.get(n, "ok")
        if what == "raise":
            raise RobotError("camera disconnected")
        if what == "hang":
            self.released.wait(10.0)
        return CameraFrame(None, None, np.eye(3), self.pose, stamp=self.now)

    def ground_truth(self) -> dict:
        return {"cup": CUP + np.array([0.03, 0.0, 0.04])}

    def close(self):
        self.closed += 1
        self.released.set()


class NearDetector(Detector):
    """Sees the cup when the camera is within 0.5 m of the last view (at ``params["at"]``, a
    false detection, if given)."""

    def __init__(self, params: dict):
        self.setups = 0
        self.at = np.asarray((params or {}).get("at", CUP), dtype=float)

    def setup(self):
        self.setups += 1

    def detect(self, frame: CameraFrame) -> list[Detection]:
        if np.linalg.norm(frame.pose.position - VIEWS[-1]) < 0.5:
            return [Detection("cup", Box3D(self.at, (0.1, 0.1, 0.1)))]
        return []


class FakePlugin:
    @hookimpl
    def genmos_robot_drivers(self):
        return {"scripted": ScriptedDriver}

    @hookimpl
    def genmos_detectors(self):
        return {"near": NearDetector}


class FakeAgent:
    """Visits VIEWS in turn; takes Find after a frame with an unfound target in it. With
    ``region_first`` it first asks for a region point cloud (as a hierarchical Stay would)."""

    def __init__(self, targets: list[str], region_first: bool = False, never_find: bool = False):
        self.targets = targets
        self.region_first = region_first
        self.never_find = never_find
        self._found: dict[str, FoundObject] = {}
        self.pending = None
        self.seen: list[str] = []
        self.observations: list[Observation] = []
        self.k = 0
        self.t = 0.0

    def plan(self):
        if self.pending is not None:
            raise RuntimeError("last action not reported")
        self.k += 1
        if self.region_first and self.k == 1:
            self.pending = RegionRequest(f"{self.k}-region", Box3D((2, 1, 1), (3.2, 3.2, 2.0)))
        elif self.seen and not self.never_find:
            self.pending = FindAction(f"{self.k}-find")
        else:
            view = VIEWS[(self.k - 1) % len(VIEWS)]
            self.pending = MoveAction(f"{self.k}-move", look_at(view, CUP))
        return self.pending

    def update(self, observation: Observation) -> UpdateReport:
        assert observation.action_id == self.pending.action_id
        self.observations.append(observation)
        self.t += observation.elapsed_s
        self.seen = [d.object_id for d in observation.detections if d.object_id not in self._found]
        if isinstance(self.pending, FindAction):
            for d in observation.detections:
                self._found[d.object_id] = FoundObject(d.object_id, tuple(d.box.center), self.t)
            self.seen = []
        self.pending = None
        return UpdateReport()

    def found(self):
        return dict(self._found)

    def beliefs(self):
        return {t: BeliefSummary(t, tuple(CUP), 0.5, t in self._found) for t in self.targets}

    def object_belief(self, object_id: str, level: int = 0):
        axes = np.arange(0.05, 3.2, 0.1)
        xs, ys, zs = np.meshgrid(axes, axes, axes[:8], indexing="ij")
        centres = np.stack([xs.ravel(), ys.ravel(), zs.ravel()], axis=1)
        p = np.exp(-np.sum((centres - CUP) ** 2, axis=1) / 0.2)
        return centres, p / p.sum()

    def view_graph_positions(self):
        return np.array(VIEWS)

    @property
    def done(self) -> bool:
        return len(self._found) == len(self.targets)

    def close(self):  # as a remote agent frees its server session
        self.closed = getattr(self, "closed", 0) + 1


def fake_mission(name: str, robot_params=None, budget=None, targets=("cup",), **extra) -> Mission:
    """A mission for the fakes: the scripted robot, the near detector, ``targets`` in a
    3 x 3 x 1.5 m area, 100 s and 20 steps (``budget`` overrides them); ``extra`` top keys."""
    data = {
        "name": name,
        "robot": {"plugin": "scripted", "params": robot_params or {}, "call_timeout_s": 0.5},
        "detector": {"plugin": "near"},
        "targets": [{"id": t} for t in targets],
        "area": {"bounds": {"min": [0, 0, 0], "max": [3, 3, 1.5]}},
        "budget": {"time_s": 100, "steps": 20, **(budget or {})},
        **extra,
    }
    return parse(data, Mission)


def closed_room(spacing: float = 0.03) -> np.ndarray:
    """The points of a closed 3 x 3 m room (walls 1.2 m high all round) with a table: one a
    frontier search explores completely."""
    from genmos.scene import boxes_points

    t, h = 0.1, 1.2
    walls = [
        ((-t, -t, 0.0), (3 + t, 0.0, h)),
        ((-t, 3.0, 0.0), (3 + t, 3 + t, h)),
        ((-t, 0.0, 0.0), (0.0, 3.0, h)),
        ((3.0, 0.0, 0.0), (3 + t, 3.0, h)),
        ((1.8, 1.8, 0.0), (2.4, 2.4, 0.7)),  # a table
    ]
    return boxes_points(walls, spacing)


def fake_registry(*more) -> PluginRegistry:
    """The fakes' plugins (and ``more``, e.g. the built-in priors), no installed ones; forgets
    the scripted drivers made before."""
    ScriptedDriver.instances.clear()
    return discover(entry_points=False, plugins=[FakePlugin(), *more])


def run_fake_agent(m: Mission, registry, observers=(), **agent_kwargs):
    """Runs ``m`` with a :class:`FakeAgent` (``agent_kwargs``) and the ``observers``."""

    def factory(mission, registry, point_cloud, camera_pose, camera, seed):
        return FakeAgent([t.id for t in mission.targets], **agent_kwargs)

    return run_mission(
        m, registry=registry, agent_factory=factory, poll_s=0.01, observers=observers
    )


def fake_cli(monkeypatch) -> list[FakeAgent]:
    """``genmos run`` / ``validate`` through the CLI on the fakes: the default registry is the
    fakes' (with the built-in priors) and every agent built is a :class:`FakeAgent`, appended to
    the list returned."""
    from genmos.mission import build
    from genmos.plugins import builtin, manager

    registry = fake_registry(builtin)
    monkeypatch.setattr(manager, "default_registry", lambda: registry)
    agents = []

    def make_agent(m, r, pc, pose, cam, seed):
        agents.append(FakeAgent([t.id for t in m.targets]))
        return agents[-1]

    monkeypatch.setattr(build, "make_agent", make_agent)
    return agents
