"""The mission's behaviours (py_trees) and the tree they make.

Every behaviour follows the py_trees idioms: a light ``__init__`` (names only), the blackboard
client in :meth:`setup`, the work started in :meth:`initialise` and polled in :meth:`update`,
which never blocks: a driver, detector or agent call runs in a :class:`Worker` thread, so the
tree keeps ticking (budget checks, the progress display, Ctrl-C) while the robot moves.

The mission's state lives on the blackboard under one namespace per run (see :data:`KEYS`).
A failure the mission cannot recover from (a driver that raises or hangs, a RobotError) is
written to ``fatal`` and the behaviour returns FAILURE, which ends the tree; an ordinary failed
or timed-out move is retried (``budget.move_retries``) and then observed from wherever the
camera is, so the agent re-plans.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Access, Status

from genmos import interrupt
from genmos.agent import FindAction, MoveAction, Observation, RegionRequest
from genmos.geometry import Box3D
from genmos.plugins.interfaces import CameraFrame, MoveResult
from genmos.spec import MAP_SOURCES
from genmos.types import Detection

# Blackboard keys (relative to the run's namespace) and what they hold.
KEYS = {
    "mission": "the validated Mission",
    "registry": "the PluginRegistry",
    "agent_factory": "callable(mission, registry, point_cloud, camera_pose, camera, seed) -> SearchAgent",
    "seed": "the seed in force (mission.seed or --seed)",
    "driver": "the RobotDriver",
    "detector": "the Detector",
    "agent": "the SearchAgent (None until created)",
    "wake": "threading.Event set whenever a worker finishes (the runner waits on it)",
    "point_cloud": "the map (N, 3) or None",
    "camera_pose": "the camera pose when the map was taken",
    "camera": "the FrustumCamera in use (mission's or the driver's)",
    "action": "the action being executed",
    "move_elapsed": "robot time spent on the current action's moves (s)",
    "frame": "the last CameraFrame",
    "detections": "the last frame's detections",
    "region": "(point cloud, camera pose) answering a RegionRequest",
    "stats": "RunStats: counters and clocks",
    "fatal": "message of an unrecoverable failure, or None",
    "trace": "the StepTrace fed with every step (genmos.mission.steplog)",
}


@dataclass
class RunStats:
    """Counters and clocks of a run; the time budget counts :attr:`used_s`."""

    steps: int = 0
    planning_s: float = 0.0  # wall time in agent.plan()
    update_s: float = 0.0  # wall time in agent.update()
    observe_s: float = 0.0  # wall time capturing frames and detecting
    move_s: float = 0.0  # robot time moving (MoveResult.elapsed_s, else the driver clock)
    moves: int = 0
    failed_moves: int = 0
    path: list[np.ndarray] = field(default_factory=list)  # camera positions, start first
    found_at: dict[str, float] = field(default_factory=dict)  # id -> used_s when declared found
    beliefs: dict[str, Any] = field(
        default_factory=dict
    )  # id -> BeliefSummary after the last update
    in_step: bool = False
    done: bool = False  # the agent reports every target found
    exhausted: bool = False  # the agent has nothing left to search (agent.exhausted)
    finish_reason: str | None = None
    events: list[str] = field(default_factory=list)  # retries and other notable things

    @property
    def used_s(self) -> float:
        return self.planning_s + self.update_s + self.observe_s + self.move_s

    @property
    def path_length_m(self) -> float:
        if len(self.path) < 2:
            return 0.0
        return float(np.linalg.norm(np.diff(np.asarray(self.path), axis=0), axis=1).sum())


class Worker:
    """One call in a daemon thread; any exception (KeyboardInterrupt included) is kept and
    re-raised by :meth:`result` in the caller's thread."""

    def __init__(self, fn: Callable[[], Any], wake: threading.Event | None = None):
        self._fn, self._wake = fn, wake
        self._value: Any = None
        self._error: BaseException | None = None
        self._done = threading.Event()
        self.started = time.monotonic()
        self._thread = threading.Thread(target=self._run, daemon=True, name="genmos-mission-worker")
        self._thread.start()

    def _run(self) -> None:
        try:
            self._value = self._fn()
        except BaseException as exc:  # noqa: BLE001 - handed to the tree's thread
            self._error = exc
        finally:
            self._done.set()
            if self._wake is not None:
                self._wake.set()

    @property
    def done(self) -> bool:
        return self._done.is_set()

    def result(self) -> Any:
        if self._error is not None:
            raise self._error
        return self._value

    def join(self, timeout: float) -> bool:
        return self._done.wait(timeout)


def describe_exception(exc: BaseException) -> str:
    text = str(exc)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


class MissionBehaviour(py_trees.behaviour.Behaviour):
    """A behaviour with a blackboard client on the run's namespace."""

    reads: tuple[str, ...] = ("mission", "stats")
    writes: tuple[str, ...] = ()

    def __init__(self, name: str, namespace: str):
        super().__init__(name)
        self.namespace = namespace

    def setup(self, **kwargs) -> None:
        self.bb = self.attach_blackboard_client(name=self.name, namespace=self.namespace)
        writes = set(self.writes) | {"fatal"}
        for key in set(self.reads) - writes:  # one access per key (write includes read)
            self.bb.register_key(key, Access.READ)
        for key in writes:
            self.bb.register_key(key, Access.WRITE)

    def fail(self, message: str) -> Status:
        """Record an unrecoverable failure and end the tree."""
        self.bb.fatal = message
        self.feedback_message = message
        return Status.FAILURE


class AsyncBehaviour(MissionBehaviour):
    """Starts :meth:`call` in a worker in ``initialise`` and polls it in ``update``.

    Subclasses give :meth:`call` (runs in the worker: no blackboard writes there) and
    :meth:`finish` (runs in the tree's thread with the call's result). A call that raises, or
    runs past :meth:`timeout_s`, is fatal; KeyboardInterrupt and SystemExit are re-raised.
    """

    what = "call"

    def initialise(self) -> None:
        self.worker = None
        if self.bb.fatal is not None:
            return  # the mission is ending: start no new call (update fails)
        self.feedback_message = f"{self.what}..."
        fn = self.prepare()
        self.worker = Worker(fn, self.bb.wake)

    def prepare(self) -> Callable[[], Any]:
        """Read what the call needs from the blackboard; return the call."""
        raise NotImplementedError

    def timeout_s(self) -> float:
        return float(self.bb.mission.robot.call_timeout_s)

    def finish(self, value: Any) -> Status:
        raise NotImplementedError

    def update(self) -> Status:
        if self.worker is None:
            return Status.FAILURE
        if not self.worker.done:
            waited = time.monotonic() - self.worker.started
            if waited > self.timeout_s():
                return self.fail(
                    f"{self.what} did not return within {self.timeout_s():g} s "
                    "(the robot may have lost its connection)"
                )
            return Status.RUNNING
        try:
            value = self.worker.result()
        except (KeyboardInterrupt, SystemExit):
            raise
        except Exception as exc:  # a plugin's or agent's failure: end the mission, report it
            return self.fail(f"{self.what} failed: {describe_exception(exc)}")
        return self.finish(value)

    def terminate(self, new_status: Status) -> None:
        # Preempted (budget ran out, Ctrl-C): a running call cannot be killed; the runner closes
        # the driver, which must make a pending move_to return.
        if (
            new_status is Status.INVALID
            and getattr(self, "worker", None) is not None
            and not self.worker.done
        ):
            self.feedback_message = f"{self.what} abandoned"


def _reads(*keys: str) -> tuple[str, ...]:
    return ("mission", "stats", "wake", "trace", *keys)


class _SetUp(AsyncBehaviour):
    """A set-up call whose result is not used: it succeeds once the call returns."""

    def finish(self, value) -> Status:
        return Status.SUCCESS


class ConnectRobot(_SetUp):
    reads = _reads("driver")
    what = "robot connect()"

    def prepare(self):
        return self.bb.driver.connect


class SetupDetector(_SetUp):
    reads = _reads("detector")
    what = "detector setup()"

    def prepare(self):
        return self.bb.detector.setup


class AcquireMap(AsyncBehaviour):
    """The map (driver.point_cloud of the area, or a file), the camera pose and camera model."""

    reads = _reads("driver")
    writes = ("point_cloud", "camera_pose", "camera")
    what = "robot point_cloud() of the area"

    def prepare(self):
        mission, driver = self.bb.mission, self.bb.driver
        plugin, source = mission.robot.plugin, mission.area.point_cloud
        if source not in MAP_SOURCES:
            self.what = "reading area.point_cloud"  # its errors name the file, not the robot

        def call():
            from genmos.mission import clouds

            if source == "robot":
                b = mission.area.bounds
                box = (
                    None
                    if b is None
                    else Box3D((np.add(b.min, b.max)) / 2, np.subtract(b.max, b.min))
                )
                cloud = clouds.from_driver(driver.point_cloud(box), plugin, require_points=True)
            elif source in ("none", "explore"):  # explore: the frames bring the map
                cloud = None
            else:
                cloud = clouds.from_file(source)
            camera = None
            if mission.search.camera is None:
                camera = clouds.checked_camera(driver.camera_model(), plugin)
            return cloud, clouds.checked_pose(driver.camera_pose(), plugin), camera

        return call

    def finish(self, value) -> Status:
        cloud, pose, camera = value
        self.bb.point_cloud, self.bb.camera_pose, self.bb.camera = cloud, pose, camera
        self.bb.stats.path.append(np.array(pose.position, dtype=float))
        n = 0 if cloud is None else len(cloud)
        self.feedback_message = f"{n} points"
        return Status.SUCCESS


class CreateAgent(AsyncBehaviour):
    reads = _reads("registry", "agent_factory", "point_cloud", "camera_pose", "camera", "seed")
    writes = ("agent",)
    what = "creating the search agent"

    def timeout_s(self) -> float:
        return float("inf")  # compute, not robot: bounded by the budget's clock instead

    def prepare(self):
        bb = self.bb
        args = (bb.mission, bb.registry, bb.point_cloud, bb.camera_pose, bb.camera, bb.seed)
        factory = bb.agent_factory

        def call():
            agent = factory(*args)
            t0 = time.perf_counter()  # an agent may have nothing to search from the start
            exhausted = not agent.done and bool(getattr(agent, "exhausted", False))
            return agent, exhausted, time.perf_counter() - t0

        return call

    def finish(self, value) -> Status:
        agent, exhausted, exhausted_s = value
        self.bb.agent = agent
        self.bb.stats.exhausted = exhausted
        self.bb.stats.planning_s += exhausted_s
        self.bb.trace.started(self.bb.mission, agent, self.bb.point_cloud, self.bb.camera)
        return Status.SUCCESS


class Healthy(MissionBehaviour):
    """FAILURE once an unrecoverable failure is recorded; guards the search loop on every tick
    (py_trees' "eternal guard" as a sequence without memory), so a retry never re-runs after it."""

    reads = ("mission", "stats", "fatal")

    def update(self) -> Status:
        return Status.SUCCESS if self.bb.fatal is None else Status.FAILURE


EXPLORED = "explored: nothing left to search (every reachable part of the area was seen)"


class SearchFinished(MissionBehaviour):
    """SUCCESS when every target is found, the agent has nothing left to search
    (``agent.exhausted`` after an update: :data:`EXPLORED`) or the budget is spent (checked on
    every tick, so a running step is preempted as soon as the time budget runs out)."""

    reads = ("mission", "stats")

    def update(self) -> Status:
        stats, budget = self.bb.stats, self.bb.mission.budget
        if stats.done:
            stats.finish_reason = "all targets found"
        elif stats.exhausted:
            stats.finish_reason = EXPLORED
        elif stats.used_s >= budget.time_s:
            stats.finish_reason = f"time budget of {budget.time_s:g} s used up"
        elif stats.steps >= budget.steps and not stats.in_step:
            stats.finish_reason = f"step budget of {budget.steps} steps used up"
        else:
            return Status.FAILURE
        self.feedback_message = stats.finish_reason
        return Status.SUCCESS


class Plan(AsyncBehaviour):
    reads = _reads("agent")
    writes = ("action", "move_elapsed")
    what = "agent plan()"

    def timeout_s(self) -> float:
        return float("inf")

    def prepare(self):
        agent = self.bb.agent
        stats = self.bb.stats
        stats.in_step = True
        # The time budget left is the plan's deadline: the planner stops there with its best
        # action (SearchFinished then ends the search); a preempted plan is cancelled.
        self.token = token = interrupt.CancelToken.after(
            self.bb.mission.budget.time_s - stats.used_s
        )

        def call():
            t0 = time.perf_counter()
            with interrupt.scope(token):
                action = agent.plan()
            return action, time.perf_counter() - t0

        return call

    def terminate(self, new_status: Status) -> None:
        token = getattr(self, "token", None)
        if new_status is Status.INVALID and token is not None:
            token.cancel("the mission stopped")
        super().terminate(new_status)

    def finish(self, value) -> Status:
        action, dt = value
        stats = self.bb.stats
        stats.planning_s += dt
        stats.steps += 1
        if not isinstance(action, MoveAction | FindAction | RegionRequest):
            return self.fail(f"agent plan() returned {type(action).__name__}, not an action")
        self.bb.action, self.bb.move_elapsed = action, 0.0
        self.bb.trace.planned(stats.steps, action, dt, stats.used_s)
        self.feedback_message = f"{action.name} {action.action_id}"
        return Status.SUCCESS


class IsAction(MissionBehaviour):
    """SUCCESS if the planned action is of ``kind``."""

    reads = ("mission", "stats", "action")

    def __init__(self, name: str, namespace: str, kind: type):
        super().__init__(name, namespace)
        self.kind = kind

    def update(self) -> Status:
        return Status.SUCCESS if isinstance(self.bb.action, self.kind) else Status.FAILURE


class MoveCamera(AsyncBehaviour):
    """driver.move_to(viewpoint); FAILURE (to retry) on a failed or timed-out move."""

    reads = _reads("driver", "action")
    writes = ("move_elapsed",)
    what = "robot move_to()"

    def timeout_s(self) -> float:
        m = self.bb.mission
        return float(
            m.budget.move_timeout_s + m.robot.call_timeout_s
        )  # the driver's own timeout first

    def prepare(self):
        driver, viewpoint = self.bb.driver, self.bb.action.viewpoint
        timeout = float(self.bb.mission.budget.move_timeout_s)

        def call():
            start = driver.clock()
            result = driver.move_to(viewpoint, timeout_s=timeout)
            return result, driver.clock() - start

        return call

    def finish(self, value) -> Status:
        result, clock_s = value
        if not isinstance(result, MoveResult):
            return self.fail(f"robot move_to() returned {type(result).__name__}, not a MoveResult")
        elapsed = result.elapsed_s if result.elapsed_s > 0 else max(float(clock_s), 0.0)
        stats = self.bb.stats
        stats.move_s += elapsed
        stats.moves += 1
        self.bb.move_elapsed = self.bb.move_elapsed + elapsed
        self.bb.trace.moved(result, elapsed)
        if result.ok:
            self.feedback_message = f"moved in {elapsed:.2f} s"
            return Status.SUCCESS
        stats.failed_moves += 1
        note = f"move {self.bb.action.action_id} {result.status.value}: {result.message or 'no reason given'}"
        stats.events.append(note)
        self.feedback_message = note
        return Status.FAILURE


class Capture(AsyncBehaviour):
    reads = _reads("driver")
    writes = ("frame",)
    what = "robot capture()"

    def prepare(self):
        driver = self.bb.driver

        def call():
            t0 = time.perf_counter()
            return driver.capture(), time.perf_counter() - t0

        return call

    def finish(self, value) -> Status:
        frame, dt = value
        self.bb.stats.observe_s += dt
        if not isinstance(frame, CameraFrame):
            return self.fail(f"robot capture() returned {type(frame).__name__}, not a CameraFrame")
        self.bb.frame = frame
        self.bb.trace.captured(frame)
        return Status.SUCCESS


class Detect(AsyncBehaviour):
    reads = _reads("detector", "frame")
    writes = ("detections",)
    what = "detector detect()"

    def prepare(self):
        detector, frame = self.bb.detector, self.bb.frame

        def call():
            t0 = time.perf_counter()
            return detector.detect(frame), time.perf_counter() - t0

        return call

    def finish(self, value) -> Status:
        detections, dt = value
        self.bb.stats.observe_s += dt
        if not isinstance(detections, list | tuple) or not all(
            isinstance(d, Detection) for d in detections
        ):
            return self.fail("detector detect() must return a list of genmos Detection objects")
        self.bb.detections = list(detections)
        self.bb.trace.detected(self.bb.detections)
        self.feedback_message = ", ".join(d.object_id for d in detections) or "nothing seen"
        return Status.SUCCESS


class _AgentUpdate(AsyncBehaviour):
    """Shared ending of a step: agent.update(observation), then bookkeeping."""

    reads = _reads("agent", "action")
    what = "agent update()"

    def timeout_s(self) -> float:
        return float("inf")

    def observation(self) -> Observation:
        raise NotImplementedError

    def prepare(self):
        agent, obs = self.bb.agent, self.observation()

        def call():
            t0 = time.perf_counter()
            agent.update(obs)
            dt = time.perf_counter() - t0
            done = bool(agent.done)
            # whether anything is left to search is the next plan's work: its time is planning
            t1 = time.perf_counter()
            exhausted = not done and bool(getattr(agent, "exhausted", False))
            return dt, agent.found(), agent.beliefs(), done, exhausted, time.perf_counter() - t1

        return call

    def finish(self, value) -> Status:
        dt, found, beliefs, done, exhausted, exhausted_s = value
        stats = self.bb.stats
        stats.update_s += dt
        stats.planning_s += exhausted_s
        for oid in found:
            stats.found_at.setdefault(oid, stats.used_s)
        stats.beliefs, stats.done, stats.in_step = beliefs, done, False
        stats.exhausted = exhausted
        self.bb.trace.updated(dt, found, beliefs, stats.used_s, exhausted)
        return Status.SUCCESS


class UpdateFromFrame(_AgentUpdate):
    reads = _reads("agent", "action", "frame", "detections", "move_elapsed")

    def observation(self) -> Observation:
        from genmos.mission import clouds

        frame = self.bb.frame
        explore = self.bb.mission.area.point_cloud == "explore"
        return Observation(
            camera_pose=frame.pose,
            detections=list(self.bb.detections),
            point_cloud=clouds.from_frame(frame) if explore else None,
            action_id=self.bb.action.action_id,
            elapsed_s=float(self.bb.move_elapsed),
        )

    def finish(self, value) -> Status:
        self.bb.stats.path.append(np.array(self.bb.frame.pose.position, dtype=float))
        return super().finish(value)


class UpdateFromFirstLook(UpdateFromFrame):
    """The start pose's frame (mission ``look_first``): an observation with no action."""

    reads = _reads("agent", "frame", "detections")

    def observation(self) -> Observation:
        return Observation(camera_pose=self.bb.frame.pose, detections=list(self.bb.detections))


class FetchRegion(AsyncBehaviour):
    """Answer a RegionRequest: driver.point_cloud(box) and the camera pose."""

    reads = _reads("driver", "action")
    writes = ("region",)
    what = "robot point_cloud() of a region"

    def prepare(self):
        driver, box = self.bb.driver, self.bb.action.box
        plugin = self.bb.mission.robot.plugin

        def call():
            from genmos.mission import clouds

            points = clouds.from_driver(driver.point_cloud(box), plugin, "point_cloud(region)")
            return points, clouds.checked_pose(driver.camera_pose(), plugin)

        return call

    def finish(self, value) -> Status:
        self.bb.region = value
        self.bb.trace.region(*value)
        self.feedback_message = f"{len(value[0])} points"
        return Status.SUCCESS


class UpdateFromRegion(_AgentUpdate):
    reads = _reads("agent", "action", "region")

    def observation(self) -> Observation:
        cloud, pose = self.bb.region
        return Observation(camera_pose=pose, point_cloud=cloud, action_id=self.bb.action.action_id)


# --- the tree -----------------------------------------------------------------------------------


def _look(ns: str, label: str) -> list[py_trees.behaviour.Behaviour]:
    return [
        Capture(f"capture ({label})", ns),
        Detect(f"detect ({label})", ns),
        UpdateFromFrame(f"update ({label})", ns),
    ]


def build_tree(
    ns: str, move_retries: int, look_first: bool = False
) -> py_trees.behaviour.Behaviour:
    """The mission tree::

    mission (sequence)
      connect robot, set up detector, acquire map, create agent
      [look first: capture -> detect -> update, with no action (mission look_first)]
      while healthy (guard re-checked every tick: no fatal error?)
      search (selector, re-checked every tick)
        finished?  all found / time budget / step budget
        step (sequence, repeated)
          plan
          act and observe (selector on the action)
            move: retry(move_to) -> capture -> detect -> update
            find: capture -> detect -> update
            stay (enter local 3D search): region point cloud -> update
    """
    Seq, Sel = py_trees.composites.Sequence, py_trees.composites.Selector
    dec = py_trees.decorators
    move = dec.FailureIsSuccess(
        "keep going if the move fails",
        dec.Retry(
            f"retry move (up to {move_retries}x)", MoveCamera("move camera", ns), move_retries + 1
        ),
    )
    act = Sel(
        "act and observe",
        memory=True,
        children=[
            Seq(
                "move",
                memory=True,
                children=[IsAction("move?", ns, MoveAction), move, *_look(ns, "move")],
            ),
            Seq(
                "find",
                memory=True,
                children=[IsAction("find?", ns, FindAction), *_look(ns, "find")],
            ),
            Seq(
                "stay: enter local 3D search",
                memory=True,
                children=[
                    IsAction("region request?", ns, RegionRequest),
                    FetchRegion("fetch region point cloud", ns),
                    UpdateFromRegion("update (region)", ns),
                ],
            ),
        ],
    )
    step = Seq("step", memory=True, children=[Plan("plan", ns), act])
    search = Sel(
        "search",
        memory=False,
        children=[SearchFinished("finished?", ns), dec.SuccessIsRunning("repeat step", step)],
    )
    return Seq(
        "mission",
        memory=True,
        children=[
            ConnectRobot("connect robot", ns),
            SetupDetector("set up detector", ns),
            AcquireMap("acquire map", ns),
            CreateAgent("create agent", ns),
            *(
                [
                    Capture("capture (first look)", ns),
                    Detect("detect (first look)", ns),
                    UpdateFromFirstLook("update (first look)", ns),
                ]
                if look_first
                else []
            ),
            Seq("while healthy", memory=False, children=[Healthy("no fatal error?", ns), search]),
        ],
    )
