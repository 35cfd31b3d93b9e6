"""``genmos run`` in a child process, on a robot that takes real time, for the signal tests.

Run as ``python mission_signal_child.py MISSION.yaml MARKS_DIR [genmos run args...]``. The
robot (plugin ``slow``, a :class:`~mission_fakes.ScriptedDriver`) writes a file into MARKS_DIR
at each phase (``connect``, ``move``, ``pictures``) so the test knows when to send its signal,
and ``closed`` when ``close()`` is called; ``params.hang`` makes that phase wait for close()
(up to 30 s); a move takes ``params.wall_s`` seconds of real time. The first picture takes 3 s.
"""

from __future__ import annotations

import sys
from pathlib import Path

from mission_fakes import FakeAgent, FakePlugin, ScriptedDriver

from genmos import cli
from genmos.mission import build, report
from genmos.plugins import builtin, hookimpl, manager

MARKS = Path(sys.argv[2])


def mark(name: str) -> None:
    with open(MARKS / name, "a") as f:
        f.write("x")


class SlowDriver(ScriptedDriver):
    def __init__(self, params: dict):
        super().__init__(params)
        self.hang = params.get("hang")
        self.wall_s = float(params.get("wall_s", 0.0))

    def connect(self):
        self.used = True
        mark("connect")
        if self.hang == "connect":
            self.released.wait(30.0)
        super().connect()

    def move_to(self, viewpoint, timeout_s=60.0):
        mark("move")
        self.released.wait(30.0 if self.hang == "move" else self.wall_s)
        return super().move_to(viewpoint, timeout_s)

    def close(self):
        if getattr(self, "used", False):  # not the one built only to check the params
            mark("closed")
        super().close()


class SlowPlugin:
    @hookimpl
    def genmos_robot_drivers(self):
        return {"slow": SlowDriver}


def slow_picture(result, path):
    import time

    mark("pictures")
    time.sleep(3.0)
    return False


def main() -> int:
    registry = manager.discover(entry_points=False, plugins=[FakePlugin(), SlowPlugin(), builtin])
    manager.default_registry = lambda: registry
    build.make_agent = lambda m, r, pc, pose, cam, seed: FakeAgent([t.id for t in m.targets])
    report.plot_belief_map = slow_picture
    return cli.main(["run", sys.argv[1], "--quiet", *sys.argv[3:]])


if __name__ == "__main__":
    sys.exit(main())
