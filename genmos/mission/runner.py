"""Run a mission: build its plugins and behaviour tree, tick it to the end, always close the robot.

:func:`run_mission` is what ``genmos run`` calls. It never raises for a robot, detector or agent
failure, nor for Ctrl-C: the outcome is a :class:`MissionResult` with a status (``success``: all
targets found, ``partial``: some found when the budget ran out, ``explored``: the agent had
nothing left to search (``agent.exhausted``: frontier exploration saw every reachable part of
the area) with a target unfound, ``failed``: none found, or the mission could not go on,
``false find``: the driver knows the truth and a target was declared found more than 0.2 m
from it, :mod:`genmos.judging`) and a message; the caller writes the report from it. With a
:class:`~genmos.mission.stopping.StopRequest` (``genmos run`` installs one), SIGINT, SIGTERM and
SIGHUP end the run the same way, between two ticks, with the driver closed.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Status

from genmos.agent import FoundObject
from genmos.judging import FIND_TOLERANCE_M, false_finds, find_error
from genmos.local3d import warmup
from genmos.mission import behaviours, build
from genmos.mission.behaviours import KEYS, RunStats, describe_exception
from genmos.mission.schema import Mission
from genmos.mission.steplog import StepObserver, StepTrace
from genmos.mission.stopping import StopRequest
from genmos.plugins.manager import PluginRegistry, default_registry

_RUN_IDS = itertools.count()
AgentFactory = Callable[
    ..., Any
]  # (mission, registry, point_cloud, camera_pose, camera, seed) -> SearchAgent


@dataclass
class MissionResult:
    """The outcome of a run (what the report is written from)."""

    mission: Mission
    status: str  # "success" | "partial" | "explored" | "failed" | "false find"
    message: str
    stats: RunStats
    found: dict[str, FoundObject] = field(default_factory=dict)
    ground_truth: dict[str, np.ndarray] | None = None
    agent: Any = None
    interrupted: bool = False
    wall_s: float = 0.0
    tree: py_trees.behaviour.Behaviour | None = None
    trace: StepTrace | None = None  # the step log's collector (failed moves, observer notes)
    versions: dict[str, Any] = field(default_factory=dict)  # genmos and the plugins in use
    mission_file: Any = None  # the mission file's path, when it came from one (set by the CLI)
    seed: int | None = None  # the seed in force (mission.seed or the override)
    scene: list | None = None  # (name, lo, hi) boxes of the scene, when the driver knows them


def close_agent(result: MissionResult) -> None:
    """Release the agent (a remote agent frees its server session); call after the report."""
    close = getattr(result.agent, "close", None)
    if callable(close):
        try:
            close()
        except Exception as exc:  # the run is over: a failed release is only worth a note
            result.message += f"; agent close() failed: {describe_exception(exc)}"


class Progress:
    """Receives a snapshot after every tick (see :func:`snapshot`); the default shows nothing."""

    def start(self, mission: Mission, tree: py_trees.behaviour.Behaviour) -> None:
        pass

    def update(self, snap: dict[str, Any]) -> None:
        pass

    def stop(self) -> None:
        pass


def snapshot(
    mission: Mission, stats: RunStats, tree: py_trees.trees.BehaviourTree, wall_s: float
) -> dict[str, Any]:
    tip = tree.tip()
    return {
        "step": stats.steps,
        "max_steps": mission.budget.steps,
        "used_s": stats.used_s,
        "time_budget_s": mission.budget.time_s,
        "wall_s": wall_s,
        "found": sorted(stats.found_at),
        "targets": [t.id for t in mission.targets],
        "beliefs": dict(stats.beliefs),
        "activity": "" if tip is None else f"{tip.name}: {tip.feedback_message}".rstrip(": "),
        "failed_moves": stats.failed_moves,
        "planning_s": stats.planning_s,
    }


def run_mission(
    mission: Mission,
    *,
    registry: PluginRegistry | None = None,
    seed: int | None = None,
    agent_factory: AgentFactory | None = None,
    progress: Progress | None = None,
    poll_s: float = 0.05,
    stop: StopRequest | None = None,
    observers: Sequence[StepObserver] = (),
) -> MissionResult:
    """Run ``mission`` to the end (see the module docstring).

    ``seed`` overrides mission.seed; ``agent_factory`` (default :func:`genmos.mission.build.make_agent`)
    is called as ``factory(mission, registry, point_cloud, camera_pose, camera, seed)``;
    ``observers`` receive every step as it ends (:mod:`genmos.mission.steplog`) and are closed
    on every exit.
    ``stop``: polled between ticks; once requested the run ends as interrupted (a request before
    the start creates no plugin).
    """
    registry = registry or default_registry()
    agent_factory = agent_factory or build.make_agent
    progress = progress or Progress()
    stats = RunStats()
    trace = StepTrace(observers, mission.search.mode)
    seed = mission.seed if seed is None else int(seed)
    t_start = time.monotonic()
    versions = run_versions(mission, registry)
    driver = detector = None
    if stop is not None and stop.requested:
        trace.close()
        return MissionResult(
            mission, "failed", f"interrupted by {stop.describe()} before the start", stats,
            interrupted=True, trace=trace, versions=versions, seed=seed,
        )  # fmt: skip
    if mission.server is None and agent_factory is build.make_agent:
        # genmos's agent runs here: its kernels are made ready before any plugin exists (a
        # Ctrl-C during a first compile then has no robot to release) and before the clock
        try:
            warm_s = warmup.warm_up()
        except KeyboardInterrupt:
            trace.close()
            return MissionResult(
                mission, "failed", "interrupted (Ctrl-C) before the start", stats,
                interrupted=True, trace=trace, versions=versions, seed=seed,
            )  # fmt: skip
        except Exception as exc:  # the search compiles them itself then, inside its first step
            stats.events.append(f"kernel warm-up failed: {describe_exception(exc)}")
        else:
            if warm_s > 5.0:
                stats.events.append(f"compiled the line-of-sight kernels in {warm_s:.1f} s")
    try:
        driver = registry.robot_driver(mission.robot.plugin, mission.robot.params)
        detector = registry.detector(mission.detector.plugin, mission.detector.params)
    except Exception as exc:  # bad plugin name or params: nothing to run
        if driver is not None:
            _close(driver, [])
        trace.close()
        return MissionResult(
            mission, "failed", f"could not create the plugins: {describe_exception(exc)}", stats,
            trace=trace, versions=versions, seed=seed,
        )  # fmt: skip

    ns = f"/genmos/run{next(_RUN_IDS)}"
    board = py_trees.blackboard.Client(name="mission runner", namespace=ns)
    for key in KEYS:
        board.register_key(key, py_trees.common.Access.WRITE)
    wake = threading.Event()
    values = {
        "mission": mission, "registry": registry, "agent_factory": agent_factory, "seed": seed,
        "driver": driver, "detector": detector, "agent": None, "wake": wake, "point_cloud": None,
        "camera_pose": None, "camera": None, "action": None, "move_elapsed": 0.0, "frame": None,
        "detections": [], "region": None, "stats": stats, "fatal": None, "trace": trace,
    }  # fmt: skip
    for key, value in values.items():
        board.set(key, value)

    root = behaviours.build_tree(ns, mission.budget.move_retries, mission.look_first)
    tree = py_trees.trees.BehaviourTree(root)
    interrupted, crash = False, None
    notes: list[str] = []
    ground_truth = None
    try:
        tree.setup(timeout=15.0)
        progress.start(mission, root)
        while True:
            wake.clear()
            tree.tick()
            progress.update(snapshot(mission, stats, tree, time.monotonic() - t_start))
            if root.status is not Status.RUNNING:
                break
            if stop is not None and stop.requested:
                interrupted = True
                break
            if _worker_running(root):
                wake.wait(poll_s)
    except KeyboardInterrupt:
        interrupted = True
    except Exception as exc:  # a bug or a plugin raising in the tree's thread: fail cleanly
        crash = f"unexpected error: {describe_exception(exc)}"
    finally:
        try:
            root.stop(Status.INVALID)  # preempt whatever runs (terminate() hooks)
        except Exception as exc:
            notes.append(f"stopping the tree: {describe_exception(exc)}")
        call_s = float(mission.robot.call_timeout_s)
        ground_truth = _ground_truth(driver, notes, call_s)
        scene = _scene_boxes(driver, notes, call_s)
        trace.close(stats.used_s, ground_truth)  # a step cut short is logged; observers close
        _close(driver, notes, call_s)
        try:
            tree.shutdown()
        except Exception as exc:
            notes.append(f"tree shutdown: {describe_exception(exc)}")
        progress.stop()

    agent = board.get("agent")
    fatal = board.get("fatal")
    found = _found(agent, notes)
    for oid in found:
        stats.found_at.setdefault(oid, stats.used_s)
    n_found, n_all = len(found), len(mission.targets)
    if interrupted:
        how = f"by {stop.describe()}" if stop is not None and stop.requested else "(Ctrl-C)"
        status, message = "failed", f"interrupted {how} with {n_found} of {n_all} targets found"
    elif crash or fatal:
        status, message = "failed", f"{crash or fatal} ({n_found} of {n_all} targets found)"
    elif stats.finish_reason == "all targets found" or (n_all and n_found == n_all):
        status, message = "success", f"all {n_all} targets found"
    elif stats.finish_reason == behaviours.EXPLORED:
        status, message = "explored", f"{stats.finish_reason}; {n_found} of {n_all} targets found"
    elif stats.finish_reason:
        status = "partial" if n_found else "failed"
        message = f"{stats.finish_reason} with {n_found} of {n_all} targets found"
    else:
        status, message = "failed", f"the mission tree ended with {root.status.value} and no reason"
    wrong = false_finds(found, ground_truth)
    if wrong and status in ("success", "partial", "explored"):
        far = ", ".join(
            f"{oid} {find_error(found[oid].position, ground_truth[oid]):.2f} m" for oid in wrong
        )
        status = "false find"
        message = (
            f"false find: declared found more than {FIND_TOLERANCE_M} m from the truth ({far}); "
            + message
        )
    stats.events.extend(trace.notes)
    if notes:
        message += "; " + "; ".join(notes)
    # py_trees' blackboard is process-global: release this run's clients and values (driver,
    # agent...) so that many runs in one process (benchmarks) do not pile up.
    for node in root.iterate():
        for client in node.blackboards:
            client.unregister(clear=True)
    board.unregister(clear=True)
    return MissionResult(
        mission, status, message, stats, found, ground_truth, agent, interrupted,
        time.monotonic() - t_start, root, trace, versions, seed=seed, scene=scene,
    )  # fmt: skip


def run_versions(mission: Mission, registry: PluginRegistry) -> dict[str, Any]:
    """genmos' version and, for the robot and detector plugins, their distribution and version."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        out: dict[str, Any] = {"genmos": version("genmos")}
    except PackageNotFoundError:
        out = {"genmos": "unknown"}
    for kind, name in (("robot", mission.robot.plugin), ("detector", mission.detector.plugin)):
        try:
            src = registry.get(kind, name).source
            out[kind] = {"plugin": name, "distribution": src.distribution, "version": src.version}
        except Exception:  # an unknown plugin: the run fails and says why
            out[kind] = {"plugin": name, "distribution": "", "version": ""}
    return out


def _worker_running(root: py_trees.behaviour.Behaviour) -> bool:
    """Whether a running behaviour waits for a worker (else tick again at once)."""
    for node in root.iterate():
        worker = getattr(node, "worker", None)
        if node.status is Status.RUNNING and worker is not None and not worker.done:
            return True
    return False


def _bounded(fn: Callable[[], Any], timeout_s: float, what: str, notes: list[str]) -> Any:
    """``fn()`` in a worker thread, given up after ``timeout_s`` (noted): a driver call that hangs
    at the end of a run must not keep the report from being written."""
    worker = behaviours.Worker(fn)
    if not worker.join(timeout_s):
        notes.append(f"driver {what} did not return within {timeout_s:g} s")
        return None
    return worker.result()


def _ground_truth(
    driver, notes: list[str], timeout_s: float = 120.0
) -> dict[str, np.ndarray] | None:
    """``driver.ground_truth()`` if the driver knows where the targets are (simulators)."""
    fn = getattr(driver, "ground_truth", None)
    if not callable(fn):
        return None
    try:
        truth = _bounded(fn, timeout_s, "ground_truth()", notes)
        if truth is None:
            return None
        return {str(k): np.asarray(v, dtype=float).reshape(3) for k, v in dict(truth).items()}
    except Exception as exc:
        notes.append(f"driver ground_truth() failed: {describe_exception(exc)}")
        return None


def _scene_boxes(driver, notes: list[str], timeout_s: float = 120.0) -> list | None:
    """``driver.scene_boxes()``: (name, min xyz, max xyz) of the scene's objects, if the driver
    knows them (simulators); the report's floor plan draws them."""
    fn = getattr(driver, "scene_boxes", None)
    if not callable(fn):
        return None
    try:
        return [
            (str(name), np.asarray(lo, float).reshape(3), np.asarray(hi, float).reshape(3))
            for name, lo, hi in _bounded(fn, timeout_s, "scene_boxes()", notes) or []
        ]
    except Exception as exc:
        notes.append(f"driver scene_boxes() failed: {describe_exception(exc)}")
        return None


def _close(driver, notes: list[str], timeout_s: float = 120.0) -> None:
    try:
        _bounded(driver.close, timeout_s, "close()", notes)
    except Exception as exc:
        notes.append(f"driver close() failed: {describe_exception(exc)}")


def _found(agent, notes: list[str]) -> dict[str, FoundObject]:
    if agent is None:
        return {}
    try:
        return dict(agent.found())
    except Exception as exc:
        notes.append(f"agent found() failed: {describe_exception(exc)}")
        return {}
