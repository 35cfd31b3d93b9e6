"""Compile the numba kernels (line of sight, views) before a search starts.

numba compiles :mod:`genmos.local3d.visibility`'s kernels and the view set's
:func:`~genmos.local3d.views.node_facing` the first time they are called with a given
signature, and caches the machine code next to the module (``cache=True``): the first search
after an install (or after the module changed) would otherwise pay tens of seconds of
compilation inside its first planning step, where it counts as planning time.
:func:`warm_up` runs a tiny real search (a 16^3 room with a box: one update, one plan, one more
update, and the simulated detectors' test of a point), so the kernels are compiled or loaded
with exactly the signatures a search uses, then compiles the parallel frustum kernel with the
serial one's signature (a 16^3 room's frustum boxes are too small to reach it). The mission
runner and ``genmos serve`` call it before their clocks start; ``./dev setup`` calls it once so
that the cache is on disk before the first mission.
"""

from __future__ import annotations

import time

import numpy as np

from genmos.agent import Observation
from genmos.geometry import Pose
from genmos.local3d import visibility

_DONE = False


def kernels() -> dict[str, object]:
    """The compiled kernels by name (numba dispatchers), e.g. to count their signatures."""
    from genmos.local3d import views

    found = {
        name: getattr(visibility, name)
        for name in (
            "_frustum_mask_serial",
            "_frustum_mask_parallel",
            "lines_clear",
            "view_table",
            "visible_mass",
        )
    }
    return {**found, "node_facing": views.node_facing}


def warm_up(force: bool = False) -> float:
    """Make every kernel ready (compiled, or loaded from numba's cache); seconds it took.

    Runs once per process (later calls return 0.0 at once) unless ``force``."""
    global _DONE
    if _DONE and not force:
        return 0.0
    from genmos.local3d.agent import LocalSearchAgent
    from genmos.local3d.config import LocalSearchConfig, PlannerConfig, TargetSpec

    t0 = time.perf_counter()
    config = LocalSearchConfig(
        targets=(TargetSpec("warm-up", (0.1, 0.1, 0.1), "uniform"),),
        octree_size=16,
        resolution=0.1,
        origin=(-0.8, -0.8, 0.0),
        planner=PlannerConfig(num_sims=8, max_depth=2),
        seed=0,
    )
    agent = LocalSearchAgent(config, _room_cloud(), Pose([0.2, 0.2, 0.8]))
    agent.update(Observation(agent.camera_pose, []))
    action = agent.plan()
    pose = getattr(action, "viewpoint", agent.camera_pose)
    agent.update(Observation(pose, [], action_id=action.action_id))
    # the simulated detectors' line-of-sight test for a few points
    ahead = pose.position + 0.5 * pose.rotation[:, 2]  # a point on the optical axis
    agent.camera.sees(pose, agent.grid, agent.occupancy, ahead[None])
    serial, parallel = visibility._frustum_mask_serial, visibility._frustum_mask_parallel
    for signature in serial.signatures:
        parallel.compile(signature)
    _DONE = True
    return time.perf_counter() - t0


def _room_cloud() -> np.ndarray:
    """A 1.6 m room (on the 16^3 grid at -0.8..0.8 m)'s floor and one box on it, as points on a 5 cm lattice."""
    g = np.arange(-0.8, 0.8, 0.05)
    xx, yy = np.meshgrid(g, g, indexing="ij")
    floor = np.column_stack([xx.ravel(), yy.ravel(), np.full(xx.size, 0.01)])
    b = np.arange(0.0, 0.3, 0.05)
    bx, by, bz = np.meshgrid(b + 0.3, b + 0.3, b, indexing="ij")
    box = np.column_stack([bx.ravel(), by.ravel(), bz.ravel()])
    return np.vstack([floor, box])
