"""``genmos world check FILE``, ``genmos world show FILE -o PNG`` and ``genmos world generate
--area M2 --seed S -o FILE``: world files for people."""

from __future__ import annotations

import argparse
import sys

EXAMPLES = """\
examples:
  genmos world check my_office.yaml           schema errors and geometric problems, with lines
  genmos world show lobby -o lobby.png        the floor plan of a shipped scene
  genmos world show my_office.yaml -o plan.png
  genmos world generate --area 100 --seed 3 -o floor.yaml   a seeded office/home floor"""


def register(subparsers) -> None:
    from genmos.cli import HelpFormatter

    p = subparsers.add_parser(
        "world",
        help="check a simulation world file, draw its floor plan, or generate a floor",
        description="A world file describes a simulated building in YAML: the floor, walls with "
        "doorways, furniture, the spots where targets can be, and where the robot starts "
        "(docs/simulation.md). 'check' reports every schema error and geometric problem (furniture "
        "or spots outside the floor, a start that is not free floor) with its line, and exits 1 "
        "if there is any, then what the robot cannot reach and which spots no viewpoint it can reach "
        "sees (for the sim robot's defaults); 'show' draws the floor plan as a PNG; 'generate' "
        "writes a seeded office or home floor of --area m^2 (rooms off corridors, doorways, "
        "furniture, spots the robot can see), the same file for the same seed. FILE is a world "
        "file or the name of a shipped scene (lobby, tables, kitchen).",
        epilog=EXAMPLES,
        formatter_class=HelpFormatter,
    )
    p.add_argument(
        "action", choices=["check", "show", "generate"], help="check or draw FILE, or generate"
    )
    p.add_argument(
        "file", metavar="FILE", nargs="?", help="a world file, or lobby / tables / kitchen"
    )
    p.add_argument(
        "-o", "--output", metavar="PATH", help="show: the PNG to write; generate: the world file"
    )
    p.add_argument("--area", type=float, metavar="M2", help="generate: the floor's area (m^2)")
    p.add_argument("--seed", type=int, default=0, help="generate: the seed (default 0)")
    p.set_defaults(func=run)


def _path(name: str) -> str:
    from genmos.sim.worldfile import SHIPPED

    if name in SHIPPED:
        from importlib import resources

        return str(resources.files("genmos.sim") / "worlds" / f"{name}.yaml")
    return name


def _generate(args: argparse.Namespace) -> int:
    from genmos.fileio import atomic_write_text
    from genmos.sim.floorgen import AREA_RANGE, FloorGenError, generate_floor

    if args.file is not None:
        print(
            f"genmos world generate: takes no FILE (got {args.file!r}); write it with -o FILE",
            file=sys.stderr,
        )
        return 2
    if args.area is None or not args.output:
        lo, hi = AREA_RANGE
        print(
            f"genmos world generate: give --area M2 ({lo:g} to {hi:g}) and -o FILE",
            file=sys.stderr,
        )
        return 2
    try:
        floor = generate_floor(args.area, args.seed)
    except FloorGenError as exc:
        print(f"genmos world generate: {exc}", file=sys.stderr)
        return 2
    try:
        atomic_write_text(args.output, floor.yaml())
    except OSError as exc:
        print(
            f"genmos world generate: cannot write {args.output}: {exc.strerror or exc}",
            file=sys.stderr,
        )
        return 1
    w = floor.world
    print(
        f"wrote {args.output}: {w['description']}; {len(w['furniture'])} pieces, "
        f"{len(w['spots'])} spots ({len(floor.dropped_spots)} dropped: not visible)"
    )
    return 0


def run(args: argparse.Namespace) -> int:
    from genmos.sim.worldfile import WorldError, check_file, read_world

    if args.action == "generate":
        return _generate(args)
    if args.file is None:
        print(f"genmos world {args.action}: give the world FILE", file=sys.stderr)
        return 2
    path = _path(args.file)
    if args.action == "check":
        problems = check_file(path, reach=True)
        for line in problems:
            print(line, file=sys.stderr)
        if problems:
            print(f"{len(problems)} problem(s) in {args.file}", file=sys.stderr)
            return 1
        print(f"{args.file}: ok")
        return 0
    if not args.output:
        print("genmos world show: give the picture to write with -o PNG", file=sys.stderr)
        return 2
    try:
        scenario, _ = read_world(path)
    except WorldError as exc:
        print(exc, file=sys.stderr)
        return 1
    from genmos.sim.floorplan import draw

    try:
        out = draw(scenario, args.output)
    except OSError as exc:
        print(
            f"genmos world show: cannot write {args.output}: {exc.strerror or exc}", file=sys.stderr
        )
        return 1
    print(f"wrote {out}")
    return 0
