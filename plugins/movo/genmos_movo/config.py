"""The MOVO driver's configuration (the ``robot:`` block of a mission with ``driver: movo``).

Topic, frame and action names default to the MOVO stack's; the head kinematics (``head_mount``,
``camera_offset``) should be read off the robot's URDF. Errors name the field and the fix.
"""

from __future__ import annotations

from pydantic import Field, field_validator

from genmos.plugins.robotconfig import DriverConfig, FrustumConfig, parse_robot_config


class MovoCameraConfig(FrustumConfig):
    """Frustum used for observations; fov/aspect default to the camera_info intrinsics."""

    near: float = Field(0.3, ge=0)
    far: float = Field(3.0, gt=0)


def _range(v, name):
    lo, hi = v
    if not lo < hi:
        raise ValueError(f"{name}: expected [min, max] with min < max, got {list(v)}")
    return v


class MovoConfig(DriverConfig):
    host: str = Field(..., min_length=1, description="rosbridge host")
    port: int = Field(9090, ge=1, le=65535, description="rosbridge websocket port")
    world_frame: str = "map"
    camera_frame: str = "movo_camera_color_optical_frame"
    joint_states_topic: str = "/joint_states"
    cloud_topic: str = "/movo_camera/sd/points"
    color_topic: str = "/movo_camera/sd/image_color_rect"
    depth_topic: str = "/movo_camera/sd/image_depth_rect"
    camera_info_topic: str = "/movo_camera/sd/camera_info"
    move_base: str = "/move_base"
    torso_action: str = "/movo/torso_controller/follow_joint_trajectory"
    head_action: str = "/movo/head_controller/follow_joint_trajectory"
    torso_joint: str = "linear_joint"
    pan_joint: str = "pan_joint"
    tilt_joint: str = "tilt_joint"
    head_mount: tuple[float, float] = Field(
        (0.12, 1.05), description="[x, z] of the pan/tilt axes in base_link at torso 0 (m)"
    )
    camera_offset: tuple[float, float] = Field(
        (0.08, 0.10), description="[forward, up] of the optical centre from the tilt axis (m)"
    )
    torso_range: tuple[float, float] = (0.0, 0.5)
    tilt_range: tuple[float, float] = Field(
        (-0.8, 1.2), description="head tilt limits (rad, positive looks down)"
    )
    joint_seconds: float = Field(2.0, gt=0)
    camera: MovoCameraConfig = Field(default_factory=MovoCameraConfig)
    position_tolerance: float = Field(
        0.1, gt=0, description="viewpoint reached within this distance (m)"
    )
    angle_tolerance: float = Field(8.0, gt=0, description="look direction within this angle (deg)")
    connect_timeout: float = Field(5.0, gt=0)
    message_timeout: float = Field(
        3.0, gt=0, description="wait this long for a fresh sensor message (s)"
    )
    poll_period: float = Field(0.05, gt=0)
    cloud_voxel: float = Field(0.02, gt=0)
    max_depth: float = Field(4.5, gt=0)

    @field_validator("torso_range", "tilt_range")
    @classmethod
    def _ranges(cls, v, info):
        return _range(v, info.field_name)


def parse_config(raw: dict) -> MovoConfig:
    """Validate a ``robot:`` mapping; raises ValueError naming each bad field and its fix."""
    return parse_robot_config(MovoConfig, raw, "movo")
