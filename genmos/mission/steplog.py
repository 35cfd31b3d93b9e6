"""The step log of a mission: what each step planned, how its moves went, what it saw and where
every belief peaks afterwards, handed to the run's observers as it happens.

The behaviours feed one :class:`StepTrace` (blackboard key ``trace``) with small calls
(:meth:`~StepTrace.planned`, :meth:`~StepTrace.moved`, :meth:`~StepTrace.captured`,
:meth:`~StepTrace.detected`, :meth:`~StepTrace.region`, :meth:`~StepTrace.updated`); at the
end of every step it builds one plain-JSON record (:func:`step_record`) and gives it, with the
raw objects of the step (:class:`StepData`), to every :class:`StepObserver`. An observer that
raises is dropped with a note in the run's events: watching a search never stops it.

:class:`StepLog` is the observer that writes ``steps.jsonl``: one JSON object a line, flushed as
each step ends, so a killed run keeps the steps it made. Its fields::

    step, level ("global" | "local"), time_s (the search clock after the step), complete,
    action {kind: move|find|region, id, viewpoint {position, quaternion} | box {center, size}},
    moves [{status, reason, elapsed_s}] (one per attempt), camera {position, quaternion},
    detections [{object, score, box {center, size} | null}],
    beliefs {id: {peak_position, peak_prob, found}}, found [ids], planning_s, update_s,
    verdicts {id: {position, error_m, verdict: found | false find}},
    exhausted (the agent has nothing left to search after this step: the run ends *explored*)

``verdicts`` judges the targets declared found at that step against the truth
(:mod:`genmos.judging`); the truth is known only when the run ends (``driver.ground_truth()``,
simulators), so the log is rewritten then, atomically, with them filled in (``{}`` until then,
and for ever without a truth).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Protocol

import numpy as np

from genmos.agent import FindAction, MoveAction, RegionRequest
from genmos.fileio import atomic_write_text
from genmos.judging import find_error, judge_find

STEP_FIELDS = (
    "step", "level", "time_s", "complete", "action", "moves", "camera", "detections", "beliefs",
    "found", "planning_s", "update_s", "verdicts", "exhausted",
)  # fmt: skip


@dataclass
class StepData:
    """The raw objects of one step (what a recording draws); ``record`` is its JSON line."""

    record: dict[str, Any]
    action: Any = None
    frame: Any = None  # the CameraFrame of the step (None for a region step)
    detections: list = field(default_factory=list)
    region_cloud: np.ndarray | None = None
    agent: Any = None
    found: dict = field(default_factory=dict)  # id -> FoundObject after the step


class StepObserver(Protocol):
    """Receives the run's start (the map and the agent) and every step as it ends."""

    def start(self, mission: Any, agent: Any, point_cloud: np.ndarray | None, camera: Any) -> None:
        """Called once the agent exists (before the first step)."""

    def step(self, data: StepData) -> None:
        """Called at the end of every step (and once for a step cut short by the run's end)."""

    def close(self) -> None:
        """The run is over (called on every exit)."""


def _r(v: float, nd: int = 4) -> float | None:
    v = float(v)
    return round(v, nd) if math.isfinite(v) else None


def _vec(a, nd: int = 4) -> list[float | None]:
    return [_r(x, nd) for x in np.asarray(a, dtype=float).reshape(-1)]


def pose_dict(pose) -> dict[str, list] | None:
    if pose is None:
        return None
    return {"position": _vec(pose.position), "quaternion": _vec(pose.quaternion, 6)}


def box_dict(box) -> dict[str, list] | None:
    if box is None:
        return None
    return {"center": _vec(box.center), "size": _vec(box.size)}


def action_dict(action) -> dict[str, Any]:
    if isinstance(action, MoveAction):
        return {"kind": "move", "id": action.action_id, "viewpoint": pose_dict(action.viewpoint)}
    if isinstance(action, RegionRequest):
        return {"kind": "region", "id": action.action_id, "box": box_dict(action.box)}
    if isinstance(action, FindAction):
        return {"kind": "find", "id": action.action_id}
    return {"kind": type(action).__name__, "id": str(getattr(action, "action_id", ""))}


def detection_dict(d) -> dict[str, Any]:
    return {"object": d.object_id, "score": _r(d.score), "box": box_dict(d.box)}


def belief_dict(beliefs: dict) -> dict[str, dict]:
    return {
        oid: {
            "peak_position": _vec(b.peak_position),
            "peak_prob": _r(b.peak_prob, 6),
            "found": bool(b.found),
        }
        for oid, b in sorted(beliefs.items())
    }


def action_level(agent, action, mode: str) -> str:
    """``global`` or ``local``: the agent says it (``last_stats["level"]``, the hierarchical
    search); a local search is all local; a remote hierarchical agent's global actions are the
    ones whose id starts with ``g`` (the id scheme of :class:`HierarchicalSearch`)."""
    stats = getattr(agent, "last_stats", None)
    if isinstance(stats, dict) and stats.get("level") in ("global", "local"):
        return stats["level"]
    if mode != "hierarchical":
        return "local"
    if isinstance(action, RegionRequest):
        return "global"
    return "global" if str(getattr(action, "action_id", "")).startswith("g") else "local"


class StepTrace:
    """Collects one step at a time from the behaviours and hands it to the observers."""

    def __init__(self, observers=(), mode: str = "local"):
        self.observers: list[StepObserver] = list(observers)
        self.mode = mode
        self.notes: list[str] = []
        self.failed_moves: list[dict[str, Any]] = []
        self._open: dict[str, Any] | None = None
        self._raw: StepData | None = None
        self._agent = None
        self.point_cloud: np.ndarray | None = None  # the map the agent was made from
        self.steps_logged = 0

    # --- from the behaviours -------------------------------------------------------------------

    def started(self, mission, agent, point_cloud, camera) -> None:
        self._agent = agent
        self.point_cloud = None if point_cloud is None else np.asarray(point_cloud, dtype=float)
        self._each("start", mission, agent, point_cloud, camera)

    def planned(self, step: int, action, planning_s: float, time_s: float) -> None:
        if self._open is not None:  # the last step never reached its update: log it as it is
            self._emit(complete=False)
        level = action_level(self._agent, action, self.mode)
        self._open = {
            "step": int(step), "level": level, "time_s": _r(time_s), "complete": True,
            "action": action_dict(action), "moves": [], "camera": None, "detections": [],
            "beliefs": {}, "found": [], "planning_s": _r(planning_s, 6), "update_s": 0.0,
            "verdicts": {}, "exhausted": False,
        }  # fmt: skip
        self._raw = StepData(self._open, action=action, agent=self._agent)

    def moved(self, result, elapsed_s: float) -> None:
        if self._open is None:
            return
        move = {
            "status": result.status.value,
            "reason": result.message or "",
            "elapsed_s": _r(elapsed_s),
        }
        self._open["moves"].append(move)
        if not result.ok:
            self.failed_moves.append(
                {"step": self._open["step"], "action_id": self._open["action"]["id"], **move}
            )

    def captured(self, frame) -> None:
        if self._open is not None:
            self._open["camera"] = pose_dict(frame.pose)
            self._raw.frame = frame

    def detected(self, detections) -> None:
        if self._open is not None:
            self._open["detections"] = [detection_dict(d) for d in detections]
            self._raw.detections = list(detections)

    def region(self, cloud, pose) -> None:
        if self._open is not None:
            self._open["camera"] = pose_dict(pose)
            self._raw.region_cloud = cloud

    def updated(
        self, update_s: float, found, beliefs, time_s: float, exhausted: bool = False
    ) -> None:
        if self._open is None:
            return
        self._open.update(
            update_s=_r(update_s, 6),
            beliefs=belief_dict(beliefs),
            found=sorted(found),
            time_s=_r(time_s),
            exhausted=bool(exhausted),
        )
        self._raw.found = dict(found) if isinstance(found, dict) else {}
        self._emit(complete=True)

    def close(self, time_s: float | None = None, ground_truth: dict | None = None) -> None:
        """The run is over: log a step cut short, tell the observers that have an ``end``
        method the true target positions (when the driver knows them), then close them."""
        if self._open is not None:
            if time_s is not None:
                self._open["time_s"] = _r(time_s)
            self._emit(complete=False)
        self._each("end", ground_truth, optional=True)
        self._each("close")

    # --- inside ---------------------------------------------------------------------------------

    def _emit(self, complete: bool) -> None:
        record, raw = self._open, self._raw
        self._open = self._raw = None
        record["complete"] = complete
        self.steps_logged += 1
        self._each("step", raw)

    def _each(self, method: str, *args, optional: bool = False) -> None:
        for obs in list(self.observers):
            if optional and not callable(getattr(obs, method, None)):
                continue
            try:
                getattr(obs, method)(*args)
            except Exception as exc:  # watching must never stop the search
                self.observers.remove(obs)
                self.notes.append(
                    f"{type(obs).__name__}.{method}() failed ({type(exc).__name__}: {exc}); "
                    "it records nothing more"
                )
                try:
                    if method != "close":
                        obs.close()
                except Exception:
                    pass


class StepLog:
    """Writes ``steps.jsonl`` (see the module docstring), one flushed line a step."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[str] | None = self.path.open("w", encoding="utf-8")
        self._lines = 0
        self._declared: dict[str, tuple[int, tuple]] = {}  # id -> (line, position) when found

    def start(self, mission, agent, point_cloud, camera) -> None:
        pass

    def step(self, data: StepData) -> None:
        if self._file is None:
            return
        for oid, f in data.found.items():
            if oid not in self._declared and hasattr(f, "position"):
                self._declared[oid] = (self._lines, tuple(f.position))
        self._file.write(json.dumps(data.record, separators=(",", ":")) + "\n")
        self._file.flush()
        self._lines += 1

    def end(self, ground_truth) -> None:
        """Judge every Find against the truth and rewrite the log with the verdicts."""
        if not ground_truth or not self._declared or self._file is None:
            return
        self._file.close()
        self._file = None
        lines = self.path.read_text(encoding="utf-8").splitlines()
        for oid, (line, position) in self._declared.items():
            if oid not in ground_truth or line >= len(lines):
                continue
            record = json.loads(lines[line])
            record.setdefault("verdicts", {})[oid] = {
                "position": _vec(position),
                "error_m": _r(find_error(position, ground_truth[oid])),
                "verdict": judge_find(position, ground_truth[oid]),
            }
            lines[line] = json.dumps(record, separators=(",", ":"))
        atomic_write_text(self.path, "".join(line + "\n" for line in lines))

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def read_steps(path: str | Path) -> list[dict[str, Any]]:
    """The records of a ``steps.jsonl`` (a last line cut by a kill is skipped)."""
    out = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out
