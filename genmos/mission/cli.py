"""``genmos run MISSION`` and ``genmos validate MISSION``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from genmos.cliutil import add_command

RUN_HELP = """\
search: run a mission file on its robot (or in simulation)

Run a mission: connect the robot the mission names, search until every target is found or the
budget ends, and write the report folder (report.json first, then the pictures). SIGINT (Ctrl-C),
SIGTERM and SIGHUP stop the run cleanly: the report is written and the robot released. Exit status:
0 every target found, 1 partial, explored or failed, 2 invalid mission, 128 + the signal's
number when stopped (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP).

examples:
  genmos run missions/lobby.yaml       the simulated lobby; report in reports/lobby
  genmos run missions/kitchen.yaml --seed 3 --report /tmp/k3
mission files: docs/missions.md
"""

VALIDATE_HELP = """\
check a mission file without running it

Check a mission file without moving anything: every key and value, the robot and detector plugin
names and their params, and the files it names. Prints every problem with its line; exit 1 on
error.

example:
  genmos validate missions/kitchen.yaml
"""


def register(subparsers) -> None:
    run = add_command(subparsers, "run", run_command, RUN_HELP)
    run.add_argument("mission", help="the mission YAML file")
    run.add_argument(
        "--report",
        metavar="DIR",
        help="report folder (default: the mission's output, or reports/<name>); the absolute "
        "path is printed",
    )
    run.add_argument("--seed", type=int, help="override the mission's seed")
    run.add_argument(
        "--show-tree", action="store_true", help="print the behaviour tree before running"
    )
    run.add_argument("--quiet", action="store_true", help="no live progress display")
    run.add_argument(
        "--no-record",
        action="store_true",
        help="do not write search.rrd, the rerun recording (the mission key record: false too)",
    )
    run.add_argument(
        "--viewer",
        action="store_true",
        help="stream the search live to a rerun viewer (needs a display); the recording is "
        "written as well",
    )

    validate = add_command(subparsers, "validate", validate_command, VALIDATE_HELP)
    validate.add_argument("mission", help="the mission YAML file")
    validate.add_argument("--no-plugins", action="store_true", help="check the schema only")

    from genmos.mission import show

    show.register(subparsers)


def _load(path: str, check_plugins: bool = True):
    """(mission, registry) or raises MissionError with every problem."""
    from genmos.mission.build import check_mission, resolve_paths
    from genmos.mission.schema import MissionError, load_mission
    from genmos.plugins.manager import default_registry

    mission = resolve_paths(load_mission(path), Path(path).resolve().parent)
    registry = None
    if check_plugins:
        registry = default_registry()
        problems = check_mission(mission, registry)
        if problems:
            raise MissionError(problems, Path(path).name)
    return mission, registry


def _print_warnings(path: str, mission) -> None:
    from genmos.mission.plausibility import warnings_for

    for line in warnings_for(mission):
        print(f"{Path(path).name}: warning: {line}", file=sys.stderr)


def _print_errors(exc) -> None:
    print(
        f"{exc.source or 'mission'}: invalid mission ({len(exc.errors)} error(s)):", file=sys.stderr
    )
    for line in exc.errors:
        print(f"  {line}", file=sys.stderr)


def validate_command(args: argparse.Namespace) -> int:
    from genmos.mission.schema import MissionError

    try:
        mission, _ = _load(args.mission, check_plugins=not args.no_plugins)
    except MissionError as exc:
        _print_errors(exc)
        return 1
    except KeyboardInterrupt:
        print(f"{args.mission}: interrupted (Ctrl-C)", file=sys.stderr)
        return 130
    _print_warnings(args.mission, mission)
    targets = ", ".join(t.id for t in mission.targets)
    print(
        f"{args.mission}: OK: mission {mission.name!r}, {mission.search.mode} search, "
        f"targets {targets}, robot {mission.robot.plugin}, detector {mission.detector.plugin}, "
        f"budget {mission.budget.time_s:g} s / {mission.budget.steps} steps"
    )
    return 0


def _observers(args: argparse.Namespace, mission, out_dir: Path) -> list:
    """The step log (always) and the rerun recording (unless turned off)."""
    from genmos.mission.pictures import BeliefHistory
    from genmos.mission.steplog import StepLog

    observers: list = [BeliefHistory()]
    try:
        observers.append(StepLog(out_dir / "steps.jsonl"))
    except OSError as exc:  # the run goes on; the report says where it went (see _write_report)
        print(f"steps.jsonl: not written ({exc.strerror or exc})", file=sys.stderr)
        return observers
    if mission.record and not args.no_record:
        from genmos.mission.recording import Recording
        from genmos.mission.show import can_show

        live = bool(args.viewer)
        if live and not can_show():
            print("--viewer: no display here; recording to search.rrd only", file=sys.stderr)
            live = False
        try:
            observers.append(Recording(out_dir / "search.rrd", live=live))
        except Exception as exc:  # a recording is a convenience: say why, run without it
            print(f"search.rrd: not recorded ({type(exc).__name__}: {exc})", file=sys.stderr)
    else:
        (out_dir / "search.rrd").unlink(missing_ok=True)  # not one of an earlier run
        if args.viewer:
            print(
                "--viewer: the recording is turned off (record: false / --no-record)",
                file=sys.stderr,
            )
    return observers


def run_command(args: argparse.Namespace) -> int:
    from genmos.mission.behaviours import build_tree
    from genmos.mission.paths import report_dir
    from genmos.mission.runner import close_agent, run_mission
    from genmos.mission.schema import MissionError
    from genmos.mission.stopping import StopRequest

    try:
        mission, registry = _load(args.mission)
    except MissionError as exc:
        _print_errors(exc)
        return 2
    except KeyboardInterrupt:  # nothing started yet: nothing to report or release
        print(f"{args.mission}: interrupted (Ctrl-C) before the run started", file=sys.stderr)
        return 130
    _print_warnings(args.mission, mission)
    if args.show_tree:
        import py_trees

        print(
            py_trees.display.unicode_tree(
                build_tree("/preview", mission.budget.move_retries, mission.look_first)
            )
        )
    out_dir = report_dir(mission.name, mission.output, args.report)
    progress = None
    if not args.quiet:
        from genmos.mission.progress import LineProgress, RichProgress

        # a terminal gets the live display; a pipe or a log file plain lines every few steps
        progress = RichProgress() if sys.stdout.isatty() else LineProgress(sys.stdout)
    observers = _observers(args, mission, out_dir)
    # from here on a signal stops the run instead of killing the process: the report is written
    # and the robot released on every exit path (see genmos.mission.stopping)
    with StopRequest() as stop:
        result = run_mission(
            mission, registry=registry, seed=args.seed, progress=progress, stop=stop,
            observers=observers,
        )  # fmt: skip
        result.mission_file = Path(args.mission)
        try:
            files = _write_report(result, out_dir, stop)
        finally:
            close_agent(result)
    print(f"{result.status}: {result.message}")
    for oid, f in result.found.items():
        print(f"  found {oid} at [{', '.join(f'{v:.3f}' for v in f.position)}]")
    if files:
        print(f"report: {out_dir} ({', '.join(p.name for p in files)})")
    if (out_dir / "search.rrd").exists():
        print(f"recording: {out_dir / 'search.rrd'} (genmos show {out_dir})")
    if stop.requested:
        return stop.exit_code()
    if result.interrupted:
        return 130
    return 0 if result.status == "success" and files else 1


def _write_report(result, out_dir: Path, stop) -> list[Path]:
    """The report folder (report.json first); pictures only while no further signal came (none
    at all after SIGTERM / SIGHUP). If the folder cannot be written, report.json goes to stdout."""
    import json

    from genmos.mission.report import report_dict, write_report

    seen = len(stop.received)
    hurry = stop.name in ("SIGTERM", "SIGHUP")
    try:
        return write_report(result, out_dir, draw=lambda: not hurry and len(stop.received) == seen)
    except OSError as exc:
        print(
            f"genmos: cannot write the report to {out_dir}: {exc.strerror or exc}; "
            "report.json follows:",
            file=sys.stderr,
        )
        print(json.dumps(report_dict(result), indent=2))
        return []
