"""The progress of ``genmos run``: a live display on a terminal (rich: step, search time, found
targets, belief peaks), plain lines every few steps when the output is a pipe or a log file."""

from __future__ import annotations

import sys
import time
from typing import IO, Any

from rich.console import Console, Group
from rich.live import Live
from rich.table import Table
from rich.text import Text

from genmos.mission.runner import Progress


def render(snap: dict[str, Any], title: str = "") -> Group:
    """One frame of the display from a runner snapshot (pure: easy to test)."""
    found = set(snap["found"])
    head = Text.assemble(
        (f"{title}  ", "bold"),
        f"step {snap['step']}/{snap['max_steps']}  ",
        f"search time {snap['used_s']:.1f}/{snap['time_budget_s']:g} s  ",
        f"wall {snap['wall_s']:.1f} s  ",
        (f"found {len(found)}/{len(snap['targets'])}", "green" if found else ""),
        (f"  failed moves {snap['failed_moves']}" if snap["failed_moves"] else "", "yellow"),
    )
    table = Table(box=None, pad_edge=False, show_edge=False)
    for col in ("target", "status", "belief peak", "at (m)"):
        table.add_column(col)
    for oid in snap["targets"]:
        b = snap["beliefs"].get(oid)
        peak = "-" if b is None else f"{b.peak_prob:.3g}"
        where = "-" if b is None else "[" + ", ".join(f"{v:.2f}" for v in b.peak_position) + "]"
        table.add_row(oid, "[green]found[/green]" if oid in found else "searching", peak, where)
    return Group(head, table, Text(snap["activity"], style="dim"))


class RichProgress(Progress):
    """Redraws at most ``fps`` times a second; the last frame stays on screen."""

    def __init__(self, console: Console | None = None, fps: float = 8.0):
        self.console = console or Console(stderr=True)
        self.period = 1.0 / fps
        self.live: Live | None = None
        self.last = 0.0
        self.title = ""
        self.snap: dict[str, Any] | None = None

    def start(self, mission, tree) -> None:
        self.title = mission.name
        self.live = Live(
            console=self.console, refresh_per_second=max(int(1 / self.period), 1), transient=False
        )
        self.live.start()

    def update(self, snap: dict[str, Any]) -> None:
        self.snap = snap
        now = time.monotonic()
        if self.live is not None and now - self.last >= self.period:
            self.last = now
            self.live.update(render(snap, self.title))

    def stop(self) -> None:
        if self.live is not None:
            if self.snap is not None:
                self.live.update(render(self.snap, self.title))
            self.live.stop()
            self.live = None
            if not self.console.is_terminal:
                self.console.line()  # a pipe gets the last frame without its line end


def progress_line(snap: dict[str, Any], title: str = "") -> str:
    """One plain progress line from a runner snapshot (pure: easy to test)."""
    found = sorted(snap["found"])
    line = (
        f"[{title}] step {snap['step']}/{snap['max_steps']}  "
        f"search {snap['used_s']:.1f}/{snap['time_budget_s']:g} s  "
        f"found {len(found)}/{len(snap['targets'])}"
        + (f" ({', '.join(found)})" if found else "")
        + f"  planning {snap.get('planning_s', 0.0):.2f} s  wall {snap['wall_s']:.1f} s"
    )
    if snap["failed_moves"]:
        line += f"  failed moves {snap['failed_moves']}"
    return line


class LineProgress(Progress):
    """Prints :func:`progress_line` every ``every`` steps, whenever a target is found, and once
    at the end; each line is flushed (a log file follows the run as it goes)."""

    def __init__(self, stream: IO[str] | None = None, every: int = 5):
        self.stream = stream or sys.stdout
        self.every = max(int(every), 1)
        self.title = ""
        self.snap: dict[str, Any] | None = None
        self._step = 0
        self._found = 0
        self._printed: tuple | None = None

    def start(self, mission, tree) -> None:
        self.title = mission.name

    def _print(self, snap: dict[str, Any]) -> None:
        key = (snap["step"], len(snap["found"]))
        if key == self._printed:
            return
        self._printed = key
        print(progress_line(snap, self.title), file=self.stream, flush=True)

    def update(self, snap: dict[str, Any]) -> None:
        self.snap = snap
        step, found = snap["step"], len(snap["found"])
        if found > self._found or (step != self._step and step % self.every == 0):
            self._print(snap)
        self._step, self._found = step, found

    def stop(self) -> None:
        if self.snap is not None:
            self._print(self.snap)
