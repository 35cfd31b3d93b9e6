"""``genmos sweep SWEEP.yaml``: run a sweep's cells (resuming), then summarise and plot it."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from genmos.cliutil import add_command

SWEEP_HELP = """\
run a parameter sweep (a grid of missions or benchmark trials)

Run every cell of a sweep file (docs/sweeps.md), appending each result to a CSV as it finishes;
cells already in the CSV are skipped, so an interrupted sweep resumes. Then print success and time
per setting with 95% intervals and plot them. Exit status: 0 all cells ran, 1 some failed, 2
invalid sweep, 130 interrupted.

examples:
  genmos sweep sweeps/paper-sims.yaml --dry-run      list the cells, run nothing
  genmos sweep sweeps/paper-sims.yaml --workers 2    run them on a local Ray
sweep files and clusters: docs/sweeps.md
"""


def register(subparsers) -> None:
    from genmos.bench.executor import add_arguments

    p = add_command(subparsers, "sweep", sweep_command, SWEEP_HELP)
    p.add_argument("sweep", help="the sweep YAML file")
    p.add_argument("--out", metavar="CSV", help="results file (default: the sweep's output)")
    p.add_argument("--dry-run", action="store_true", help="validate and list the cells only")
    p.add_argument("--no-plot", action="store_true", help="do not draw the summary plot")
    add_arguments(p)


def sweep_command(args: argparse.Namespace) -> int:
    from rich.console import Console

    from genmos.bench.executor import print_execution
    from genmos.sweep.run import ResultsFile, columns, run_sweep
    from genmos.sweep.spec import SweepError, load_sweep
    from genmos.sweep.summary import plot_summary, print_summary, summarise

    console = Console()
    try:
        sweep = load_sweep(args.sweep)
        if sweep.kind == "mission":
            _check_plugins(sweep)
    except SweepError as exc:
        print(
            f"{exc.source or 'sweep'}: invalid sweep ({len(exc.errors)} error(s)):", file=sys.stderr
        )
        for line in exc.errors:
            print(f"  {line}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else sweep.output
    settings = len({c.setting for c in sweep.cells})
    console.print(
        f"{args.sweep}: {len(sweep.cells)} cells ({settings} settings), {sweep.kind}; "
        f"results in {out}"
    )
    if args.dry_run:
        for cell in sweep.cells:
            console.print(f"  {cell.key}  {cell.params}")
        return 0
    try:
        ResultsFile(out, columns(sweep))  # a foreign CSV is refused before anything runs
    except ValueError as exc:
        print(f"sweep: {exc}", file=sys.stderr)
        return 2

    def started(skipped: int, todo: int) -> None:
        if skipped:
            console.print(f"resuming: {skipped} cells already done, {todo} to run")

    run = run_sweep(
        sweep, workers=args.workers, address=args.ray, output=out, progress=True, on_start=started
    )
    summaries = summarise(sweep, run.results.rows)
    print_summary(summaries, console, sweep.name)
    bad = print_execution(run.execution, console)
    if not args.no_plot and any(s.trials for s in summaries):
        png = plot_summary(summaries, out.with_suffix(".png"), sweep.name)
        console.print(f"plot: {png}")
    if run.interrupted:
        left = run.cells - run.skipped - run.ran
        console.print(f"interrupted: {left} cells left; run the same command again to resume")
        return 130
    return 1 if bad else 0


def _check_plugins(sweep) -> None:
    """Every distinct robot/detector of the cells exists and takes its params."""
    from genmos.mission.build import check_mission, resolve_paths
    from genmos.mission.schema import Mission, parse
    from genmos.plugins.manager import default_registry
    from genmos.sweep.spec import SweepError

    registry = default_registry()
    seen, problems = set(), []
    for cell in sweep.cells:
        mission = parse(cell.config, Mission)
        sig = repr((mission.robot, mission.detector, mission.area))
        if sig in seen:
            continue
        seen.add(sig)
        found = check_mission(resolve_paths(mission, Path(cell.base_dir)), registry)
        problems += [f"cell {cell.params}: {p}" for p in found]
    if problems:
        raise SweepError(problems, sweep.source)
