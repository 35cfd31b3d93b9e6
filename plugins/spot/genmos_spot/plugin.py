"""The genmos-spot plugin: registers the ``spot`` robot driver with genmos (pluggy hooks)."""

from __future__ import annotations

from collections.abc import Callable

from genmos.plugins import hookimpl
from genmos.plugins.interfaces import RobotDriver


def _make_spot(config: dict) -> RobotDriver:
    # Imported on use so that listing plugins does not load the whole Spot SDK.
    from genmos_spot.driver import SpotDriver

    return SpotDriver(config)


@hookimpl
def genmos_robot_drivers() -> dict[str, Callable[[dict], RobotDriver]]:
    return {"spot": _make_spot}
