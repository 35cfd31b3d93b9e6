"""A minimal genmos plugin: the robot driver "toyrobot" and the detector "toydetector".

The robot is a camera that goes wherever it is told in a toy world (a floor and boxes given in
its params) and the detector reports a target when the target's centre is in the camera's view.
Replace the bodies with calls to your robot and your detector; keep the signatures.

Mission use:
    robot: {plugin: toyrobot, params: {boxes: [[[1, 1, 0], [2, 2, 0.7]]], start: [0.5, 0.5, 1.0],
                                        targets: {cup: [1.5, 1.5, 0.75]}}}
    detector: {plugin: toydetector}
"""

from __future__ import annotations

import numpy as np

from genmos.geometry import Box3D, Pose, look_at
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.observation import Detection
from genmos.plugins import hookimpl
from genmos.plugins.interfaces import (
    CameraFrame,
    Detector,
    MoveResult,
    MoveStatus,
    RobotDriver,
    RobotError,
)

CAMERA = FrustumCamera(fov=55.0, aspect=1.33, near=0.2, far=2.5)
SPEED_M_S = 0.5


def _box_surface(lo, hi, step: float = 0.05) -> np.ndarray:
    axes = [np.arange(a, b + 1e-9, step) for a, b in zip(lo, hi)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    face = np.zeros(len(pts), dtype=bool)
    for i in range(3):
        face |= np.isclose(pts[:, i], lo[i]) | np.isclose(pts[:, i], hi[i])
    return pts[face]


class ToyRobot(RobotDriver):
    """A camera that teleports, with a simulated clock (a move takes distance / 0.5 m/s)."""

    def __init__(self, params: dict):
        # Construct light: check the params, connect to nothing (genmos validate calls this).
        unknown = set(params) - {"boxes", "start", "targets", "size"}
        if unknown:
            raise ValueError(
                f"unknown params {sorted(unknown)} (known: boxes, start, targets, size)"
            )
        self.size = float(params.get("size", 3.0))
        self.boxes = [
            (np.asarray(lo, float), np.asarray(hi, float)) for lo, hi in params.get("boxes", [])
        ]
        self.targets = {k: np.asarray(v, float) for k, v in params.get("targets", {}).items()}
        start = np.asarray(params.get("start", [0.5, 0.5, 1.0]), float)
        self.pose = look_at(start, [self.size / 2, self.size / 2, 0.5])
        self.now = 0.0
        self.connected = False

    # -- required: the six abstract methods --------------------------------------------------
    def connect(self) -> None:
        self.connected = True  # a real robot: open the connection, take the lease

    def camera_pose(self) -> Pose:
        return self.pose  # world frame, camera optical frame (+z forward, +x right, +y down)

    def camera_model(self) -> FrustumCamera:
        return CAMERA  # used when the mission has no search.camera

    def point_cloud(self, region: Box3D | None = None) -> np.ndarray:
        if not self.connected:
            raise RobotError("point_cloud() before connect()")
        s = self.size
        parts = [_box_surface([0, 0, 0], [s, s, 0.02])]  # the floor
        parts += [_box_surface(lo, hi) for lo, hi in self.boxes]
        cloud = np.concatenate(parts)
        if region is not None:  # only what is asked for (genmos crops anyway)
            cloud = cloud[np.all((cloud >= region.min) & (cloud <= region.max), axis=1)]
        return cloud

    def move_to(self, viewpoint: Pose, timeout_s: float = 60.0) -> MoveResult:
        distance = float(np.linalg.norm(viewpoint.position - self.pose.position))
        elapsed = distance / SPEED_M_S
        if elapsed > timeout_s:
            return MoveResult(
                MoveStatus.TIMEOUT, f"{distance:.1f} m is too far", elapsed_s=timeout_s
            )
        if not np.all((viewpoint.position[:2] >= 0) & (viewpoint.position[:2] <= self.size)):
            return MoveResult(MoveStatus.FAILED, "outside the room")  # reported, not raised
        self.pose = viewpoint
        self.now += elapsed
        return MoveResult(MoveStatus.SUCCESS, elapsed_s=elapsed, final_pose=viewpoint)

    def capture(self) -> CameraFrame:
        # No images in this toy: rgb/depth None; the detector below only needs the pose.
        frame = CameraFrame(
            rgb=None, depth=None, intrinsics=np.eye(3), pose=self.pose, stamp=self.now
        )
        frame.extras["targets"] = self.targets  # what a simulator may pass to its detector
        return frame

    # -- optional -------------------------------------------------------------------------
    def clock(self) -> float:
        return self.now  # robot time; the default is time.monotonic()

    def close(self) -> None:
        self.connected = False  # safe twice and after a failure

    def ground_truth(self) -> dict[str, np.ndarray]:
        return dict(self.targets)  # simulators only: the report then gives each find's error


class ToyDetector(Detector):
    """Reports each target whose centre is in the camera's view, with a 0.1 m box around it."""

    def __init__(self, params: dict):
        self.camera = CAMERA

    def detect(self, frame: CameraFrame) -> list[Detection]:
        targets = frame.extras.get("targets", {})
        out = []
        for object_id, centre in targets.items():
            if self.camera.in_frustum(frame.pose, centre[None])[0]:
                out.append(Detection(object_id, Box3D(centre, [0.1, 0.1, 0.1]), score=0.9))
        return out


@hookimpl
def genmos_robot_drivers():
    return {"toyrobot": ToyRobot}


@hookimpl
def genmos_detectors():
    return {"toydetector": ToyDetector}
