"""Every genmos hook specification, in one module (pytest's ``hookspec.py`` is the model).

A plugin is a module (or object) named by an entry point of the ``genmos`` group in its
distribution's metadata::

    [project.entry-points.genmos]
    spot = "genmos_spot.plugin"

and implements some of the hooks below as module-level functions, marked with
:data:`hookimpl` (a function named ``genmos_...`` counts as an implementation even without the
marker, so a misspelt hook name is reported instead of silently ignored)::

    from genmos.plugins import hookimpl

    @hookimpl
    def genmos_robot_drivers():
        return {"spot": SpotDriver}   # SpotDriver(params: dict) -> RobotDriver

Each hook returns a dict mapping a *name* (what a mission file writes, e.g. ``robot: {plugin:
spot}``) to a *factory*: a callable taking the mission's ``params`` dict and returning the
object. Factories must construct light (validate params, no connection): ``genmos validate``
calls them. Names are unique per kind across all installed plugins.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import pluggy

if TYPE_CHECKING:
    from genmos.plugins.interfaces import Detector, Prior, RobotDriver

PROJECT = "genmos"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def genmos_robot_drivers() -> dict[str, Callable[[dict], RobotDriver]]:
    """Robot drivers this plugin provides.

    Called by :func:`genmos.plugins.manager.discover` once, when the plugin registry is built
    (``genmos run``, ``genmos validate``, ``genmos plugins``).

    :return: ``{name: factory}``; ``factory(params)`` returns a
        :class:`~genmos.plugins.interfaces.RobotDriver`, not yet connected (the mission runner
        calls ``connect()``). ``params`` is the mission's ``robot.params`` mapping; raise
        ``ValueError`` naming the bad key for invalid params.
    """


@hookspec
def genmos_detectors() -> dict[str, Callable[[dict], Detector]]:
    """Object detectors this plugin provides.

    Called by :func:`genmos.plugins.manager.discover` once, when the plugin registry is built.

    :return: ``{name: factory}``; ``factory(params)`` returns a
        :class:`~genmos.plugins.interfaces.Detector` (the runner calls ``setup()`` before the
        first frame). ``params`` is the mission's ``detector.params`` mapping.
    """


@hookspec
def genmos_priors() -> dict[str, Callable[[dict], Prior]]:
    """Prior beliefs this plugin provides (the built-in ones: uniform, occupancy, groundtruth,
    from-file).

    Called by :func:`genmos.plugins.manager.discover` once, when the plugin registry is built;
    the factory is called when a mission is built (once per target naming that prior) and by
    agents resolving ``TargetSpec.prior``.

    :return: ``{name: factory}``; ``factory(params)`` returns a
        :class:`~genmos.plugins.interfaces.Prior`. ``params`` is the target's ``prior.params``.
    """
