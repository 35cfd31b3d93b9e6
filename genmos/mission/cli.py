"""``genmos run MISSION`` and ``genmos validate MISSION``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers) -> None:
    run = subparsers.add_parser(
        "run",
        help="run a mission file",
        description="Run a mission: connect the robot, search until every target is found or the "
        "budget ends, write the report folder. Exit status: 0 success, 1 partial or failed, "
        "2 invalid mission, 130 interrupted.",
    )
    run.add_argument("mission", help="the mission YAML file")
    run.add_argument(
        "--report",
        metavar="DIR",
        help="report folder (default: the mission's output, or reports/<name>)",
    )
    run.add_argument("--seed", type=int, help="override the mission's seed")
    run.add_argument(
        "--show-tree", action="store_true", help="print the behaviour tree before running"
    )
    run.add_argument("--quiet", action="store_true", help="no live progress display")
    run.set_defaults(func=run_command)

    validate = subparsers.add_parser(
        "validate",
        help="check a mission file",
        description="Check a mission file: schema, plugin names and params, files. Exit 1 on error.",
    )
    validate.add_argument("mission", help="the mission YAML file")
    validate.add_argument("--no-plugins", action="store_true", help="check the schema only")
    validate.set_defaults(func=validate_command)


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
    targets = ", ".join(t.id for t in mission.targets)
    print(
        f"{args.mission}: OK: mission {mission.name!r}, {mission.search.mode} search, "
        f"targets {targets}, robot {mission.robot.plugin}, detector {mission.detector.plugin}, "
        f"budget {mission.budget.time_s:g} s / {mission.budget.steps} steps"
    )
    return 0


def run_command(args: argparse.Namespace) -> int:
    from genmos.mission.behaviours import build_tree
    from genmos.mission.report import write_report
    from genmos.mission.runner import close_agent, run_mission
    from genmos.mission.schema import MissionError

    try:
        mission, registry = _load(args.mission)
    except MissionError as exc:
        _print_errors(exc)
        return 2
    if args.show_tree:
        import py_trees

        print(py_trees.display.unicode_tree(build_tree("/preview", mission.budget.move_retries)))
    progress = None
    if not args.quiet:
        from genmos.mission.progress import RichProgress

        progress = RichProgress()
    result = run_mission(mission, registry=registry, seed=args.seed, progress=progress)
    out_dir = Path(args.report or mission.output or Path("reports") / mission.name)
    try:
        files = write_report(result, out_dir)
    finally:
        close_agent(result)
    print(f"{result.status}: {result.message}")
    for oid, f in result.found.items():
        print(f"  found {oid} at [{', '.join(f'{v:.3f}' for v in f.position)}]")
    print(f"report: {out_dir} ({', '.join(p.name for p in files)})")
    if result.interrupted:
        return 130
    return 0 if result.status == "success" else 1
