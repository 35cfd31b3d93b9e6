"""The simulation as a genmos plugin: robot ``sim`` and detector ``sim``.

Registered by the ``sim = "genmos.sim.plugin"`` entry point of the ``genmos`` group, exactly
like a third-party plugin. Both factories only validate their params; the pybullet world is
built when the runner calls ``connect()``.
"""

from __future__ import annotations

from collections.abc import Callable

from genmos.plugins.hookspecs import hookimpl
from genmos.plugins.interfaces import Detector, RobotDriver
from genmos.sim.detector import SimDetector
from genmos.sim.robot import SimRobotDriver


@hookimpl
def genmos_robot_drivers() -> dict[str, Callable[[dict], RobotDriver]]:
    return {"sim": SimRobotDriver}


@hookimpl
def genmos_detectors() -> dict[str, Callable[[dict], Detector]]:
    return {"sim": SimDetector}
