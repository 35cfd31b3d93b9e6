"""The genmos-movo plugin: registers the ``movo`` robot driver with genmos (pluggy hooks)."""

from __future__ import annotations

from collections.abc import Callable

from genmos.plugins import hookimpl
from genmos.plugins.interfaces import RobotDriver


def _make_movo(config: dict) -> RobotDriver:
    # Imported on use: listing plugins should not start roslibpy's Twisted machinery.
    from genmos_movo.driver import MovoDriver

    return MovoDriver(config)


@hookimpl
def genmos_robot_drivers() -> dict[str, Callable[[dict], RobotDriver]]:
    return {"movo": _make_movo}
