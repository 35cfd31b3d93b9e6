"""Rigid transforms between genmos poses and the Spot SDK's frame tree, and the viewpoint
planner that splits a 6-DoF camera viewpoint into a body SE2 goal and a hand pose.

Spot's hand camera looks along the hand's +x axis; the image sensor frame is the optical one
(+z forward, +x right, +y down), as genmos expects. ``a_T_b`` maps frame-b coordinates to a.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from bosdyn.api import geometry_pb2
from bosdyn.client import math_helpers
from scipy.spatial.transform import Rotation

from genmos.geometry import Pose


def compose(a: Pose, b: Pose) -> Pose:
    """``a * b``: the pose b (given in a's frame) expressed in a's parent frame."""
    return Pose(
        a.rotation @ b.position + a.position,
        (Rotation.from_quat(a.quaternion) * Rotation.from_quat(b.quaternion)).as_quat(),
    )


def inverse(a: Pose) -> Pose:
    r_inv = a.rotation.T
    return Pose(-r_inv @ a.position, Rotation.from_quat(a.quaternion).inv().as_quat())


def from_se3(pose: math_helpers.SE3Pose | geometry_pb2.SE3Pose) -> Pose:
    """A genmos Pose from an SDK SE3Pose (math_helpers or proto; quaternions there are w-first)."""
    if isinstance(pose, geometry_pb2.SE3Pose):
        p, q = pose.position, pose.rotation
        return Pose([p.x, p.y, p.z], [q.x, q.y, q.z, q.w])
    q = pose.rot
    return Pose([pose.x, pose.y, pose.z], [q.x, q.y, q.z, q.w])


def to_se3_proto(pose: Pose) -> geometry_pb2.SE3Pose:
    x, y, z = map(float, pose.position)
    qx, qy, qz, qw = map(float, pose.quaternion)
    return geometry_pb2.SE3Pose(
        position=geometry_pb2.Vec3(x=x, y=y, z=z),
        rotation=geometry_pb2.Quaternion(w=qw, x=qx, y=qy, z=qz),
    )


def yaw_pose(x: float, y: float, z: float, yaw: float) -> Pose:
    return Pose([x, y, z], Rotation.from_euler("z", yaw).as_quat())


def angle_between(a: Pose, b: Pose) -> float:
    """Rotation angle (rad) taking a's orientation to b's."""
    return float(
        (Rotation.from_quat(a.quaternion).inv() * Rotation.from_quat(b.quaternion)).magnitude()
    )


@dataclass(frozen=True)
class ViewpointPlan:
    """Where the body should stand (SE2 in the robot's world frame) and where the hand goes."""

    body_x: float
    body_y: float
    body_yaw: float
    frame_T_hand: Pose


def plan_viewpoint(
    frame_T_camera: Pose, hand_T_camera: Pose, standoff: float, fallback_yaw: float
) -> ViewpointPlan:
    """Split a camera viewpoint into a body SE2 goal and a hand pose.

    The body stands ``standoff`` metres behind the hand along the hand's horizontal heading and
    faces that heading, which keeps the arm near the middle of its workspace. When the hand
    looks straight up or down its heading is undefined, so ``fallback_yaw`` (the current body
    yaw) is kept.
    """
    frame_T_hand = compose(frame_T_camera, inverse(hand_T_camera))
    heading = frame_T_hand.rotation[:2, 0]
    if np.linalg.norm(heading) < 1e-3:
        # Hand x vertical: use the camera's "up in the image" direction projected on the floor.
        heading = -frame_T_camera.rotation[:2, 1]
    yaw = (
        float(np.arctan2(heading[1], heading[0]))
        if np.linalg.norm(heading) >= 1e-3
        else fallback_yaw
    )
    hx, hy = frame_T_hand.position[:2]
    return ViewpointPlan(
        float(hx - standoff * np.cos(yaw)), float(hy - standoff * np.sin(yaw)), yaw, frame_T_hand
    )
