"""Running a sweep: one cell = one trial of the executor; results appended to a CSV as they finish.

The CSV is the sweep's memory: a row is written (and flushed) the moment its cell finishes, so
an interrupted or crashed sweep loses nothing that finished. Running the sweep again skips the
cells whose key (:attr:`genmos.sweep.spec.Cell.key`) has an ``ok`` row and runs the rest,
failed cells included; for a key written more than once the last row counts.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from genmos.sweep.spec import Cell, Sweep

RESULT_FIELDS = {
    "paper": ["success", "steps", "found", "length_m", "planning_s", "total_s"],
    "hier": ["success", "steps", "length_m", "planning_s", "total_s", "area_covered_m2"],
    "mission": ["success", "mission_status", "steps", "found", "length_m", "planning_s", "total_s"],
}
META_FIELDS = ["trial_cpus", "numba_threads", "trials_at_once", "load_before", "load_after"]
META_FIELDS += ["wall_s", "host", "finished_at"]


def columns(sweep: Sweep) -> list[str]:
    """The CSV header of a sweep: key, its parameters, outcome, results, where it ran.

    ``status`` is the cell's: ``ok`` (it ran; see ``success``) or ``error`` (it raised)."""
    return ["key", *sweep.columns, "status", "attempts", *RESULT_FIELDS[sweep.kind], "error"] + (
        META_FIELDS
    )


# --- one cell ------------------------------------------------------------------------------------


def run_cell(kind: str, config: dict, base_dir: str) -> dict:
    """Run one cell (in whatever process the executor chose); its result fields."""
    if kind == "paper":
        return _paper_cell(config)
    if kind == "hier":
        from genmos.bench import hier

        r = hier.run_trial(int(config.get("seed", 0)), int(config.get("max_steps", hier.MAX_STEPS)))
        return {k: r[k] for k in RESULT_FIELDS["hier"]}
    if kind == "mission":
        return _mission_cell(config, base_dir)
    raise ValueError(f"unknown sweep kind {kind!r}")


def _paper_cell(config: dict) -> dict:
    from genmos.bench import paper

    base = paper.BY_NAME[config.get("setting", "occupancy-32-pouct")]
    knobs = ("prior", "octree_size", "planner", "num_sims", "max_depth")
    change = {k: config[k] for k in knobs if k in config}
    setting = dataclasses.replace(base, name="sweep", paper=None, **change) if change else base
    r = paper.run_trial(
        setting,
        int(config.get("seed", 0)),
        config.get("placement", "resting"),
        int(config.get("max_steps", paper.MAX_STEPS)),
    )
    return {k: r[k] for k in RESULT_FIELDS["paper"]}


def _mission_cell(config: dict, base_dir: str) -> dict:
    from genmos.mission.build import resolve_paths
    from genmos.mission.runner import close_agent, run_mission
    from genmos.mission.schema import Mission, parse

    mission = resolve_paths(parse(config, Mission), Path(base_dir))
    result = run_mission(mission)
    try:
        if result.interrupted:
            raise KeyboardInterrupt
        if result.status == "failed" and result.agent is None:
            # the mission could not start (plugins, robot): an error, not a missed search
            raise RuntimeError(result.message)
        return {
            "success": result.status == "success",
            "mission_status": result.status,
            "steps": result.stats.steps,
            "found": len(result.found),
            "length_m": result.stats.path_length_m,
            "planning_s": result.stats.planning_s,
            "total_s": result.stats.used_s,
        }
    finally:
        close_agent(result)


# --- the results file ----------------------------------------------------------------------------


class ResultsFile:
    """The sweep's CSV: reads what earlier runs wrote, appends one row per finished cell."""

    def __init__(self, path: Path, header: list[str]):
        self.path, self.header = Path(path), header
        self.rows: dict[str, dict] = {}  # key -> last row
        self.skipped_lines = 0
        if self.path.exists() and self.path.stat().st_size > 0:
            self._read()
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with self.path.open("w", newline="", encoding="utf-8") as f:
                csv.writer(f).writerow(header)

    def _read(self) -> None:
        with self.path.open(newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            found = next(reader, None)
            if found != self.header:
                raise ValueError(
                    f"{self.path}: this results file was written by another sweep (its columns "
                    f"{found} are not {self.header}); give another --out or move it away"
                )
            for line in reader:
                if len(line) != len(self.header):  # a line cut by a crash mid-write
                    self.skipped_lines += 1
                    continue
                row = dict(zip(self.header, line))
                self.rows[row["key"]] = row
        with self.path.open("rb+") as f:  # a cut last line must not swallow the next row
            f.seek(-1, 2)
            if f.read(1) != b"\n":
                f.write(b"\n")

    def done(self) -> set[str]:
        return {k for k, r in self.rows.items() if r["status"] == "ok"}

    def append(self, row: dict) -> None:
        line = {k: _cell_text(row.get(k)) for k in self.header}
        with self.path.open("a", newline="", encoding="utf-8") as f:
            csv.writer(f).writerow([line[k] for k in self.header])
            f.flush()
        self.rows[row["key"]] = line


def _cell_text(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    if isinstance(value, list | tuple | dict):
        return json.dumps(value)
    return str(value)


def row_of(cell: Cell, outcome, kind: str) -> dict:
    """The CSV row of a finished cell (its executor outcome)."""
    row: dict[str, Any] = {"key": cell.key, **cell.params}
    row["status"] = "ok" if outcome.ok else "error"
    row["attempts"] = outcome.attempts
    row["error"] = outcome.error
    for k in RESULT_FIELDS[kind]:
        row[k] = (outcome.value or {}).get(k)
    for k in META_FIELDS:
        row[k] = outcome.meta.get(k)
    row["finished_at"] = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    return row


@dataclasses.dataclass
class SweepRun:
    cells: int  # in the sweep
    skipped: int  # finished by an earlier run
    ran: int
    failed: list[tuple[Cell, str]]
    interrupted: bool
    execution: dict
    results: ResultsFile


def run_sweep(
    sweep: Sweep,
    *,
    workers: int = 1,
    address: str | None = None,
    output: Path | None = None,
    progress: bool = False,
    on_start: Callable[[int, int], None] | None = None,
) -> SweepRun:
    """Run the cells not finished yet, appending each to the CSV as it finishes."""
    from genmos.bench.executor import run_trials

    results = ResultsFile(output or sweep.output, columns(sweep))
    done = results.done()
    todo = [c for c in sweep.cells if c.key not in done]
    if on_start:
        on_start(len(sweep.cells) - len(todo), len(todo))
    failed: list[tuple[Cell, str]] = []

    def record(outcome) -> None:
        cell = todo[outcome.index]
        results.append(row_of(cell, outcome, sweep.kind))
        if not outcome.ok:
            failed.append((cell, outcome.error))

    ran = run_trials(
        run_cell,
        [(c.kind, c.config, c.base_dir) for c in todo],
        workers=workers,
        address=address,
        on_result=record,
        progress=progress and "sweep cells",
    )
    return SweepRun(
        len(sweep.cells),
        len(sweep.cells) - len(todo),
        len(ran.finished),
        failed,
        ran.interrupted,
        ran.execution(),
        results,
    )
