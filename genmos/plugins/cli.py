"""``genmos plugins [--json]``: what is installed (name, kind, distribution, version)."""

from __future__ import annotations

import argparse
import json
import sys

from genmos.cliutil import add_command

PLUGINS_HELP = """\
list the installed robot drivers, detectors and priors

List the robot drivers, detectors and priors a mission can name (its robot.plugin, detector.plugin
and prior), with the distribution that provides each. Install more with pip (see docs/plugins.md).
Exits 1 if a plugin failed to load or two plugins claim one name.

examples:
  genmos plugins
  pip install plugins/spot && genmos plugins
"""


def register(subparsers) -> None:
    p = add_command(subparsers, "plugins", run, PLUGINS_HELP)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def run(args: argparse.Namespace) -> int:
    from genmos.plugins.manager import KINDS, discover

    registry = discover()
    rows = [info.as_dict() for info in registry.all()]
    conflicts = [
        {"name": name, "kind": kind, "providers": [s.describe() for s in sources]}
        for (kind, name), sources in sorted(registry.conflicts.items())
    ]
    broken = [
        {
            "entry_point": b.entry_point,
            "distribution": b.source.distribution,
            "version": b.source.version,
            "error": b.error,
        }
        for b in registry.broken
    ]
    if args.json:
        json.dump({"plugins": rows, "conflicts": conflicts, "broken": broken}, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        from rich.console import Console
        from rich.table import Table

        table = Table(title="genmos plugins")
        for col in ("name", "kind", "distribution", "version", "plugin"):
            table.add_column(col)
        for r in rows:
            table.add_row(
                r["name"], KINDS[r["kind"]].noun, r["distribution"], r["version"], r["plugin"]
            )
        console = Console()
        console.print(table)
        err = Console(stderr=True)
        for c in conflicts:
            err.print(
                f"[red]conflict[/red]: {KINDS[c['kind']].noun} {c['name']!r} is provided by "
                + " and ".join(c["providers"]),
                markup=True,
                highlight=False,
            )
        for b in registry.broken:
            err.print(f"[red]broken[/red]: {b.describe()}", markup=True, highlight=False)
    return 1 if (conflicts or broken) else 0
