"""The report folder of a run: ``report.json`` and the pictures.

``report.json``::

    {"status": "success" | "partial" | "explored" | "failed" | "false find", "message": "...",
     "found": [{"id": .., "position": [x, y, z], "time_s": .., "error_m": .., "verdict": ..}],
     "path_length_m": .., "planning_s": .., "total_s": .., "steps": ..,
     "targets": [{"id": .., "found": bool, "position": [..] | null, "time_s": .. | null,
                  "error_m": .., "verdict": .., "truth": [..],
                  "belief_peak": {"position": [..], "prob": ..}}],
     "failed_moves": [{"step": .., "action_id": .., "status": .., "reason": .., "elapsed_s": ..}],
     "mission": {"name": .., "file": path | null, "sha256": hex | null, "seed": ..},
     "versions": {"genmos": .., "robot": {plugin, distribution, version}, "detector": {..}}}

``error_m`` and ``verdict`` (``found``, or ``false find`` when the Find is more than 0.2 m from
the truth: :mod:`genmos.judging`; the status is then ``false find``, never ``success``) are there
when the driver knows the ground truth (``driver.ground_truth()``);
``time_s`` is the search time (the budget's clock) when the target was declared found;
``total_s`` is planning + belief updates + observing + robot moves, as the paper counts it.

``report.json`` is written first and atomically; the pictures follow (see :func:`write_report`).

Pictures (written only when there is an agent to draw; see :mod:`genmos.mission.pictures`):
``belief_map.png`` (the floor plan: belief summed over height, obstacles, the path numbered by
step, view nodes, found and true positions), ``belief_slices.png`` (the layers holding the most
belief), ``search.gif`` (belief and camera step by step, when the run kept a
:class:`~genmos.mission.pictures.BeliefHistory`) and, in simulation, ``third_person.png``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from genmos.fileio import atomic_write_text
from genmos.judging import find_error, judge_find
from genmos.mission.runner import MissionResult


def report_dict(result: MissionResult) -> dict[str, Any]:
    found = []
    for oid, f in sorted(
        result.found.items(), key=lambda kv: result.stats.found_at.get(kv[0], math.inf)
    ):
        entry = {
            "id": oid,
            "position": [round(float(v), 4) for v in f.position],
            "time_s": round(float(result.stats.found_at.get(oid, f.time_s)), 4),
        }
        if result.ground_truth and oid in result.ground_truth:
            entry["error_m"] = round(find_error(f.position, result.ground_truth[oid]), 4)
            entry["verdict"] = judge_find(f.position, result.ground_truth[oid])
        found.append(entry)
    s = result.stats
    return {
        "status": result.status,
        "message": result.message,
        "found": found,
        "path_length_m": round(s.path_length_m, 4),
        "planning_s": round(s.planning_s, 4),
        "total_s": round(s.used_s, 4),
        "steps": s.steps,
        "targets": target_results(result, found),
        "failed_moves": list(result.trace.failed_moves) if result.trace is not None else [],
        "mission": mission_source(result),
        "versions": dict(result.versions),
    }


def target_results(result: MissionResult, found: list[dict]) -> list[dict[str, Any]]:
    """Every target of the mission: found or not, where and when, its truth and belief peak."""
    by_id = {f["id"]: f for f in found}
    out = []
    for t in result.mission.targets:
        f = by_id.get(t.id, {})
        entry: dict[str, Any] = {
            "id": t.id,
            "found": t.id in by_id,
            "position": f.get("position"),
            "time_s": f.get("time_s"),
        }
        if "error_m" in f:
            entry["error_m"] = f["error_m"]
            entry["verdict"] = f["verdict"]
        if result.ground_truth and t.id in result.ground_truth:
            entry["truth"] = [round(float(v), 4) for v in result.ground_truth[t.id]]
        b = result.stats.beliefs.get(t.id)
        if b is not None:
            entry["belief_peak"] = {
                "position": [round(float(v), 4) for v in b.peak_position],
                "prob": round(float(b.peak_prob), 6),
            }
        out.append(entry)
    return out


def mission_source(result: MissionResult) -> dict[str, Any]:
    """The mission's name and seed, and its file with the file's sha256 (what was run, exactly)."""
    import hashlib

    path = result.mission_file
    digest = None
    if path is not None:
        try:
            digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
        except OSError:
            digest = None
    return {
        "name": result.mission.name,
        "file": None if path is None else str(path),
        "sha256": digest,
        "seed": result.mission.seed if result.seed is None else result.seed,
    }


def write_report(
    result: MissionResult, out_dir: str | Path, *, draw: Callable[[], bool] | None = None
) -> list[Path]:
    """Write the report folder; returns the files written.

    ``report.json`` comes first, atomically (:func:`genmos.fileio.atomic_write_text`), so that
    nothing that happens while the pictures are drawn can lose it; it is rewritten (atomically
    too) only to add notes about pictures. A picture is drawn while ``draw()`` is true (the
    caller's "no stop requested since"); pictures that cannot be drawn (no agent, an agent
    without 3D beliefs) are skipped, never failing the report. A KeyboardInterrupt while a
    picture is drawn is noted in the report, then re-raised."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data = report_dict(result)
    path = out / "report.json"
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")
    written = [path]
    pictures: list[tuple[str, Any]] = [
        ("belief_map.png", plot_belief_map),
        ("belief_slices.png", plot_belief_slices),
    ]
    if _history(result) is not None:  # the run kept each step's belief
        pictures.append(("search.gif", plot_animation))
    if result.mission.robot.plugin == "sim":
        pictures.append(("third_person.png", plot_third_person))
    notes = []
    interrupted = None
    if result.agent is not None:
        for name, plot in pictures:
            if interrupted is not None or (draw is not None and not draw()):
                notes.append(f"{name} not drawn: the run was stopped")
                continue
            try:
                if plot(result, out / name):
                    written.append(out / name)
            except KeyboardInterrupt as exc:
                interrupted = exc
                notes.append(f"{name} not drawn: interrupted")
            except Exception as exc:  # a picture is a convenience: note it, keep the report
                notes.append(f"{name} not drawn: {type(exc).__name__}: {exc}")
    if notes:
        data["notes"] = notes
        atomic_write_text(path, json.dumps(data, indent=2) + "\n")
    if interrupted is not None:
        raise interrupted
    return written


# --- pictures -----------------------------------------------------------------------------------


def _history(result: MissionResult):
    """The run's BeliefHistory observer, if it had one (genmos run adds it)."""
    from genmos.mission.pictures import BeliefHistory

    observers = [] if result.trace is None else result.trace.observers
    return next((o for o in observers if isinstance(o, BeliefHistory)), None)


def plot_belief_map(result: MissionResult, path: Path) -> bool:
    from genmos.mission.pictures import plot_floor_plan

    return plot_floor_plan(result, path, _history(result))


def plot_belief_slices(result: MissionResult, path: Path) -> bool:
    from genmos.mission import pictures

    return pictures.plot_belief_slices(result, path)


def plot_animation(result: MissionResult, path: Path) -> bool:
    from genmos.mission.pictures import write_animation

    history = _history(result)
    return history is not None and write_animation(result, history, path)


def plot_third_person(result: MissionResult, path: Path) -> bool:
    """The simulated scene at the end of the run (only for the ``sim`` robot)."""
    if result.mission.robot.plugin != "sim":
        return False
    from genmos.sim.snapshot import final_state

    found = {oid: np.asarray(f.position) for oid, f in result.found.items()}
    targets = tuple(t.id for t in result.mission.targets)
    final_state(result.mission.robot.params, np.asarray(result.stats.path), found,
                result.ground_truth, path, targets=targets)  # fmt: skip
    return True
