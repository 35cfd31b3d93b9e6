"""The ``genmos`` command line: one sub-command per job, each in its own module."""

from __future__ import annotations

import argparse
import sys


def _bench(args) -> int:
    if args.which == "core":
        from genmos.bench import core

        return core.main(args)
    if args.which == "paper":
        from genmos.bench import paper

        return paper.main(args)
    if args.which == "hier":
        from genmos.bench import hier

        return hier.main(args)
    if args.which == "grpc":
        from genmos.server import bench as grpc_bench

        argv = ["--seed", str(args.seed)] + (["--json", args.json] if args.json else [])
        return grpc_bench.main(argv)
    raise AssertionError(args.which)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="genmos", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    bench = sub.add_parser(
        "bench",
        help="run a benchmark (core: belief engine, paper: Table I, hier: lobby, grpc: call overhead)",
    )
    bench.add_argument("which", choices=["core", "paper", "hier", "grpc"])
    bench.add_argument("--json", metavar="PATH", help="write the results as JSON")
    bench.add_argument("--repeats", type=int, default=7, help="repeats per timing (core)")
    bench.add_argument("--trials", type=int, default=20, help="trials per setting (paper, hier)")
    bench.add_argument("--seed", type=int, default=0, help="base seed (paper, hier)")
    bench.add_argument("--only", nargs="+", metavar="NAME", help="only these settings (paper)")
    bench.add_argument(
        "--placement",
        choices=["resting", "floating"],
        default="resting",
        help="paper: targets rest on surfaces (default) or float anywhere in free space",
    )
    from genmos.bench.executor import add_arguments

    add_arguments(bench)
    bench.set_defaults(func=_bench)

    for register in _extra_commands():
        register(sub)
    return parser


def _extra_commands():
    """Sub-commands living in their own modules (run, validate, plugins, serve, sweep)."""
    registers = []
    for name in (
        "genmos.mission.cli",
        "genmos.plugins.cli",
        "genmos.server.cli",
        "genmos.sweep.cli",
    ):
        try:
            module = __import__(name, fromlist=["register"])
        except ModuleNotFoundError as exc:
            if exc.name and name.startswith(exc.name):
                continue  # that part of genmos is not built yet
            raise
        registers.append(module.register)
    return registers


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
