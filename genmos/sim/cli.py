"""``genmos world check FILE`` and ``genmos world show FILE -o PNG``: a world file for people."""

from __future__ import annotations

import argparse
import sys

from genmos.cliutil import add_command

WORLD_HELP = """\
check a simulation world file or draw its floor plan

A world file describes a simulated building in YAML: the floor, walls with doorways, furniture, the
spots where targets can be, and where the robot starts (docs/simulation.md). 'check' reports every
schema error and geometric problem (furniture or spots outside the floor, a start that is not free
floor) with its line, and exits 1 if there is any; 'show' draws the floor plan as a PNG. FILE is a
world file or the name of a shipped scene (lobby, tables, kitchen).

examples:
  genmos world check my_office.yaml           schema errors and geometric problems, with lines
  genmos world show lobby -o lobby.png        the floor plan of a shipped scene
  genmos world show my_office.yaml -o plan.png
"""


def register(subparsers) -> None:
    p = add_command(subparsers, "world", run, WORLD_HELP)
    p.add_argument("action", choices=["check", "show"], help="check the file, or draw it")
    p.add_argument("file", metavar="FILE", help="a world file, or lobby / tables / kitchen")
    p.add_argument("-o", "--output", metavar="PNG", help="show: the picture to write")


def _path(name: str) -> str:
    from genmos.sim.worldfile import SHIPPED

    if name in SHIPPED:
        from importlib import resources

        return str(resources.files("genmos.sim") / "worlds" / f"{name}.yaml")
    return name


def run(args: argparse.Namespace) -> int:
    from genmos.sim.worldfile import WorldError, check_file, read_world

    path = _path(args.file)
    if args.action == "check":
        problems = check_file(path)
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
