"""genmos: generalized 3D multi-object search for robots with a movable camera.

The package is laid out by architecture:

- ``genmos.types`` and ``genmos.agent``: the contract (detections, update reports, actions,
  observations) and the :class:`SearchAgent` facade every agent implements.
- ``genmos.local3d``: the octree belief, occupancy octree, frustum observations and the 3D
  multi-object-search POMDP with its planners.
- ``genmos.global2d``: the 2D search over a large area whose *stay* action hands over to 3D.
- ``genmos.plugins``: hook specifications and discovery of robot drivers, detectors and priors.
- ``genmos.mission``, ``genmos.server``, ``genmos.client``: missions, the gRPC server, its client.

What users import is re-exported here (``from genmos import LocalSearchAgent``); the names load
on first use, so ``import genmos`` stays light (no numba, no grpc).
"""

from __future__ import annotations

import importlib
import os as _os
from typing import Any

# The compiled line-of-sight kernels run on numba's OpenMP pool. By default its idle threads spin
# on their core, and beside another busy process (a robot's ROS stack) every short kernel call
# then waits for a thread that has no core: let idle threads sleep unless the user chose.
# libgomp reads this once, when it is loaded, which happens after genmos is imported.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"

# public name -> the module that defines it
_EXPORTS = {
    "Detection": "genmos.types",
    "UpdateReport": "genmos.types",
    "Box3D": "genmos.geometry",
    "Pose": "genmos.geometry",
    "Action": "genmos.agent",
    "BeliefGrid": "genmos.types",
    "BeliefSummary": "genmos.agent",
    "FindAction": "genmos.agent",
    "FoundObject": "genmos.agent",
    "MoveAction": "genmos.agent",
    "Observation": "genmos.agent",
    "RegionRequest": "genmos.agent",
    "SearchAgent": "genmos.agent",
    "FrustumCamera": "genmos.local3d.camera",
    "DetectorModel": "genmos.local3d.observation",
    "LocalSearchConfig": "genmos.local3d.config",
    "MotionModel": "genmos.local3d.config",
    "PlannerConfig": "genmos.local3d.config",
    "TargetSpec": "genmos.local3d.config",
    "ViewGraphConfig": "genmos.local3d.config",
    "LocalSearchAgent": "genmos.local3d.agent",
    "GraphConfig2D": "genmos.global2d.config",
    "HierarchicalConfig": "genmos.global2d.config",
    "HierarchicalSearch": "genmos.global2d.hierarchy",
    "Prior": "genmos.plugins.interfaces",
    "PriorContext": "genmos.plugins.interfaces",
    "RobotDriver": "genmos.plugins.interfaces",
    "Detector": "genmos.plugins.interfaces",
    "CameraFrame": "genmos.plugins.interfaces",
    "MoveResult": "genmos.plugins.interfaces",
    "MoveStatus": "genmos.plugins.interfaces",
    "default_registry": "genmos.plugins.manager",
    "AgentSpec": "genmos.spec",
    "MissionError": "genmos.spec",
    "agent_spec": "genmos.factory",
    "local_config": "genmos.factory",
    "agent_for": "genmos.factory",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'genmos' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once loaded, an ordinary module attribute
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
