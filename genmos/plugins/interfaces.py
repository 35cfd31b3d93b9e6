"""The small interfaces a plugin implements: robot drivers, detectors and priors.

A plugin distribution registers factories for these through the hooks in
:mod:`genmos.plugins.hookspecs`. They are kept minimal so that very different robots fit:
Spot (Spot SDK over gRPC), MOVO (ROS through rosbridge), the pybullet simulation.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Any

import numpy as np

from genmos.geometry import Box3D, Pose
from genmos.types import Detection

if TYPE_CHECKING:  # the contract names the camera class; importing local3d is the driver's job
    from genmos.local3d.camera import FrustumCamera


class MoveStatus(Enum):
    SUCCESS = "success"
    FAILED = "failed"
    TIMEOUT = "timeout"


@dataclass(frozen=True)
class MoveResult:
    """How a move went: status, a human-readable message, robot time it took (s), where it ended."""

    status: MoveStatus
    message: str = ""
    elapsed_s: float = 0.0
    final_pose: Pose | None = None

    @property
    def ok(self) -> bool:
        return self.status is MoveStatus.SUCCESS


@dataclass
class CameraFrame:
    """One camera frame: RGB (H, W, 3) uint8, depth (H, W) float32 metres (0 or nan = no return),
    intrinsics K (3x3), the camera pose (world, optical frame) and the robot time it was taken."""

    rgb: np.ndarray | None
    depth: np.ndarray | None
    intrinsics: np.ndarray
    pose: Pose
    stamp: float = 0.0
    extras: dict[str, Any] = field(default_factory=dict)  # e.g. a simulator's segmentation mask


class RobotError(RuntimeError):
    """The robot failed in a way the mission cannot recover from (lost connection, e-stop)."""


class RobotDriver(abc.ABC):
    """A robot with a movable camera. Construct light; do the work in :meth:`connect`."""

    @abc.abstractmethod
    def connect(self) -> None:
        """Connect, authenticate, take leases. Raise RobotError on failure."""

    @abc.abstractmethod
    def camera_pose(self) -> Pose:
        """Current camera pose in the world (optical frame)."""

    @abc.abstractmethod
    def camera_model(self) -> FrustumCamera:
        """The camera's frustum (fov, aspect, near, far) as used for observations."""

    @abc.abstractmethod
    def point_cloud(self, region: Box3D | None = None) -> np.ndarray:
        """World points (N, 3) of ``region`` (None: what the robot has of the whole area)."""

    @abc.abstractmethod
    def move_to(self, viewpoint: Pose, timeout_s: float = 60.0) -> MoveResult:
        """Move the camera to ``viewpoint``; never raise for an ordinary failure: report it."""

    @abc.abstractmethod
    def capture(self) -> CameraFrame:
        """Take one camera frame at the current pose."""

    def clock(self) -> float:
        """Robot time in seconds (simulated robots run a simulated clock)."""
        import time

        return time.monotonic()

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release leases and connections. Must be safe to call twice and after a failure."""

    def check_params(self) -> list[str]:
        """Problems with this driver's params that its factory does not check cheaply (optional).

        Called by ``genmos validate`` and by ``genmos run`` before anything starts
        (:func:`genmos.mission.build.check_mission`), on a driver built from the mission's
        ``robot.params`` and never connected: check what would otherwise fail at
        :meth:`connect` (an index into the robot's world, a start pose outside its room), without
        connecting, taking leases or moving anything, in well under a second. Returns one line
        per problem naming the key, e.g. ``params.target_placement: ...`` (shown as
        ``robot.params.target_placement: ...``); an empty list when all is fine (the default).
        """
        return []


class Detector(abc.ABC):
    """Turns camera frames into detections (3D boxes in the world, or labels only)."""

    def setup(self) -> None:  # noqa: B027 - optional hook
        """Load models; called once before the first frame."""

    @abc.abstractmethod
    def detect(self, frame: CameraFrame) -> list[Detection]:
        """Detections in this frame; ``object_id`` is the detector's label for the object."""


class Prior(abc.ABC):
    """Initial belief values over a search region for one target."""

    @abc.abstractmethod
    def values(self, context: PriorContext) -> np.ndarray:
        """Non-negative value per ground voxel (array shaped like ``context.region_mask``);
        voxels outside the region are ignored. Uniform is ``np.ones_like(mask, float)``."""


@dataclass
class PriorContext:
    """What a prior may look at: the target, the grid, the region mask and the occupancy."""

    object_id: str
    grid: Any  # genmos.local3d.grid.VoxelGrid
    region_mask: np.ndarray
    occupancy: Any  # genmos.local3d.occupancy.OccupancyOctree
    params: dict[str, Any] = field(default_factory=dict)
