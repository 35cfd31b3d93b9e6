"""The ``genmos`` command line: the top-level parser, ``--version``, and ``bench``.

Each other sub-command registers itself from its own module (``run`` and ``validate`` from
``genmos.mission.cli``, ``show`` from ``genmos.mission.show``, ``plugins`` from
``genmos.plugins.cli``, ``serve`` from ``genmos.server.cli``, ``sweep`` from
``genmos.sweep.cli``, ``world`` from ``genmos.sim.cli``). The help texts are written for users:
what a command does and an example.
"""

from __future__ import annotations

import argparse
import sys

from genmos.cliutil import HelpFormatter, add_command

DESCRIPTION = """\
genmos searches for objects in 3D with a robot's movable camera: it keeps a belief over
where each target is, plans the next viewpoint, and says when a target is found and where.

A search is described by a mission file (the robot, the detector, the targets, the area and a
time budget). Run it on a robot or in the built-in pybullet simulation, or serve the search
over gRPC to a robot program written in any language."""

EPILOG = """\
examples:
  genmos run missions/lobby.yaml            search the simulated lobby for the toy cat
  genmos validate missions/kitchen.yaml     check a mission file without running it
  genmos show reports/lobby                 replay a run's recording (rerun viewer)
  genmos plugins                            list the robot drivers, detectors and priors
  genmos serve                              serve searches over gRPC on 127.0.0.1:50051
  genmos bench core                         time the belief engine
  genmos sweep sweeps/paper-sims.yaml       run a parameter sweep (locally or on Ray)
  genmos world show lobby -o lobby.png      draw a simulation world's floor plan

"genmos COMMAND --help" says more about each command. Documentation: README.md and docs/
(missions.md, plugins.md, protocol.md) in the source tree."""


BENCH_HELP = """\
measure speed and search success (belief engine, the paper's Table I, ...)

Run one of the benchmarks whose figures the README reports: core (belief updates, sampling and
inserts at 32^3-128^3), paper (the paper's Table I: 20 seeded trials per prior, resolution and
planner), hier (the hierarchical search in the lobby), global (one global plan in tiled lobbies of
25 to 1,600 m^2), floor (POUCT against frontier exploration on generated multi-room floors),
grpc (the per-call cost of remote mode), server (throughput, latency and memory of genmos serve
with many robots). paper, hier and floor take tens of minutes.

examples:
  genmos bench core --json core.json
  genmos bench paper --only occupancy-32-pouct --trials 5
  genmos bench floor --area 100 --trials 2 --planner pouct frontier
"""


class _VersionAction(argparse.Action):
    """``--version``: genmos, Python and the key libraries, computed only when asked."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, **kw):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        from genmos.versions import version_text

        print(version_text())
        parser.exit(0)


def _seeds(text: str) -> tuple[int, int | None]:
    """``--seed``: a base seed (``100``) or an inclusive range (``100-119``: 20 trials)."""
    first, sep, last = text.partition("-")
    try:
        a = int(first)
        b = int(last) if sep else None
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a seed (100) or a range of seeds (100-119), got {text!r}"
        ) from None
    if b is not None and b < a:
        raise argparse.ArgumentTypeError(f"seed range {text!r} ends before it starts")
    return a, None if b is None else b - a + 1


def _area(text: str) -> float:
    """``--area``: a positive floor area in m^2."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(
            f"expected a positive area in m^2 (100, 400), got {text!r}"
        )
    return value


def _camera_option(name: str):
    """An argparse type for ``--camera-far`` / ``--camera-fov``: checked by the floor bench's
    camera (:func:`genmos.bench.floor.floor_camera`), its error naming the option."""

    def parse(text: str) -> float:
        from genmos.bench.floor import floor_camera

        try:
            camera = floor_camera(**{name: text})
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return float(getattr(camera, name))

    parse.__name__ = f"--camera-{name}"
    return parse


def _frame_every(text: str) -> float:
    """``--frame-every``: seconds of robot time between streamed frames, >= 0."""
    from genmos.bench.floor import check_frame_every

    try:
        return check_frame_every(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _bench(args) -> int:
    args.seed, count = args.seed
    if count is not None:  # a range of seeds: one trial per seed
        args.trials = count
    if args.which == "core":
        from genmos.bench import core

        return core.main(args)
    if args.which == "paper":
        from genmos.bench import paper

        return paper.main(args)
    if args.which == "hier":
        from genmos.bench import hier

        return hier.main(args)
    if args.which == "global":
        from genmos.bench import globalplan

        return globalplan.main(args)
    if args.which == "floor":
        from genmos.bench import floor

        return floor.main(args)
    if args.which == "grpc":
        from genmos.server import bench as grpc_bench

        argv = ["--seed", str(args.seed)] + (["--json", args.json] if args.json else [])
        return grpc_bench.main(argv)
    if args.which == "server":
        from genmos.server import bench as grpc_bench

        argv = ["--seed", str(args.seed)] + (["--json", args.json] if args.json else [])
        argv += ["--robots", *map(str, args.robots)] if args.robots else []
        argv += ["--server-workers", *map(str, args.server_workers)] if args.server_workers else []
        return grpc_bench.main_server(argv)
    raise AssertionError(args.which)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="genmos",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "--version",
        action=_VersionAction,
        help="print the versions of genmos, Python and the key libraries, and exit",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    bench = add_command(sub, "bench", _bench, BENCH_HELP)
    bench.add_argument(
        "which", choices=["core", "paper", "hier", "global", "floor", "grpc", "server"]
    )
    bench.add_argument("--json", metavar="PATH", help="write the results as JSON")
    bench.add_argument(
        "--repeats",
        type=int,
        default=7,
        help="repeats per timing (core); plans after the first (global)",
    )
    bench.add_argument(
        "--large",
        action="store_true",
        help="core: also 256^3 (an update after 100 updates, view-graph resamples); minutes",
    )
    bench.add_argument(
        "--trials", type=int, default=20, help="trials per setting (paper, hier, floor)"
    )
    bench.add_argument(
        "--seed",
        type=_seeds,
        default=(0, None),
        help="base seed, trial i takes seed + i (paper, hier); or a range: 100-119 (its trials)",
    )
    bench.add_argument("--only", nargs="+", metavar="NAME", help="only these settings (paper)")
    bench.add_argument(
        "--sides",
        nargs="+",
        type=int,
        metavar="N",
        help="global: lobby rooms per side (default 1 2 4 8: 25, 100, 400, 1,600 m^2)",
    )
    bench.add_argument(
        "--robots",
        nargs="+",
        type=int,
        metavar="N",
        help="server: robots at once, one run each (default 1 4 16 64)",
    )
    bench.add_argument(
        "--server-workers",
        nargs="+",
        type=int,
        metavar="N",
        help="server: genmos serve --workers, each in turn (1 2: in-process, then 2 processes)",
    )
    bench.add_argument(
        "--area",
        nargs="+",
        type=_area,
        metavar="M2",
        help="floor: floor areas in m^2 (default 100 400)",
    )
    bench.add_argument(
        "--planner",
        nargs="+",
        choices=["pouct", "frontier"],
        help="floor: the planners to compare (default pouct frontier)",
    )
    bench.add_argument(
        "--map",
        choices=["prior", "explore"],
        default="prior",
        help="floor: the building known beforehand (prior, default) or only as seen (explore)",
    )
    bench.add_argument(
        "--frame-every",
        type=_frame_every,
        default=None,
        metavar="S",
        help="floor: the camera streams a frame every S s of robot time along each move and "
        "the robot stops where the detector fires (default 1; 0: one frame per action, at its "
        "end)",
    )
    bench.add_argument(
        "--camera-far",
        type=_camera_option("far"),
        default=None,
        metavar="M",
        help="floor: the camera's range in m, for the detector, the coverage and both planners "
        "(default 1.5, the hand camera of bench hier)",
    )
    bench.add_argument(
        "--camera-fov",
        type=_camera_option("fov"),
        default=None,
        metavar="DEG",
        help="floor: the camera's vertical field of view in degrees (default 53, the hand "
        "camera; the aspect stays 0.7)",
    )
    bench.add_argument(
        "--placement",
        choices=["resting", "floating"],
        default="resting",
        help="paper: targets rest on surfaces (default) or float anywhere in free space",
    )
    from genmos.bench.executor import add_arguments
    from genmos.bench.paper import add_noise_arguments, add_search_arguments

    add_arguments(bench)
    add_noise_arguments(bench)
    add_search_arguments(bench)

    for register in _extra_commands():
        register(sub)
    return parser


def _extra_commands():
    """Sub-commands living in their own modules (run, validate, plugins, serve, sweep, world)."""
    registers = []
    for name in (
        "genmos.mission.cli",
        "genmos.plugins.cli",
        "genmos.server.cli",
        "genmos.sweep.cli",
        "genmos.sim.cli",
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
