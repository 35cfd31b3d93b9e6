"""The Spot driver's configuration (the ``robot:`` block of a mission with ``driver: spot``).

Validated with pydantic; every error names the field and what to put there. Credentials are
never read from the mission file: only the *names* of the environment variables that hold them.
"""

from __future__ import annotations

import os
from typing import Literal

from pydantic import Field, model_validator

from genmos.plugins.robotconfig import DriverConfig, FrustumConfig, parse_robot_config


class SpotCameraConfig(FrustumConfig):
    """Frustum used for observations; fov/aspect default to the hand camera's intrinsics."""

    near: float = Field(0.2, ge=0)
    far: float = Field(1.5, gt=0)


class SpotConfig(DriverConfig):
    """Everything the Spot driver needs to reach, drive and look through a robot."""

    hostname: str = Field(..., min_length=1, description="robot address, e.g. 192.168.80.3")
    port: int = Field(443, ge=1, le=65535, description="the robot's secure gRPC port")
    cert: str | None = Field(
        None, description="CA certificate (PEM) to trust; None: the one shipped with the Spot SDK"
    )
    username_env: str = "BOSDYN_CLIENT_USERNAME"
    password_env: str = "BOSDYN_CLIENT_PASSWORD"
    world_frame: Literal["odom", "vision"] = "odom"
    color_source: str = "hand_color_image"
    depth_source: str = "hand_depth_in_hand_color_frame"
    cloud_sources: list[str] | None = Field(
        None, description="depth sources for point_cloud(); default [depth_source]"
    )
    camera: SpotCameraConfig = Field(default_factory=SpotCameraConfig)
    lease: Literal["acquire", "take"] = Field(
        "acquire",
        description="acquire: fail if another client (the tablet) has the lease; take: take it over",
    )
    power_on: bool = True
    standoff: float = Field(
        0.6, gt=0, le=1.2, description="horizontal body-to-hand distance at a viewpoint (m)"
    )
    hand_height: tuple[float, float] = Field(
        (0.1, 1.5), description="reachable hand heights above the world floor (m)"
    )
    arm_seconds: float = Field(2.0, gt=0, description="duration asked of each arm move (s)")
    position_tolerance: float = Field(
        0.05, gt=0, description="viewpoint reached within this distance (m)"
    )
    angle_tolerance: float = Field(
        5.0, gt=0, description="viewpoint reached within this angle (deg)"
    )
    rpc_timeout: float = Field(5.0, gt=0, description="timeout of each SDK call (s)")
    poll_period: float = Field(0.05, gt=0, description="command feedback polling period (s)")
    cloud_voxel: float = Field(
        0.02, gt=0, description="voxel size used to thin the accumulated point cloud (m)"
    )
    max_depth: float = Field(4.0, gt=0, description="depth returns beyond this are dropped (m)")

    @model_validator(mode="after")
    def _heights(self):
        lo, hi = self.hand_height
        if not lo < hi:
            raise ValueError(
                f"hand_height: expected [min, max] with min < max, got {list(self.hand_height)}"
            )
        return self

    def credentials(self) -> tuple[str, str]:
        """Username and password from the environment (never from the mission file)."""
        user, password = os.environ.get(self.username_env), os.environ.get(self.password_env)
        if not user or not password:
            raise ValueError(
                f"spot: set the environment variables {self.username_env} and {self.password_env} "
                "to the robot's username and password (or name others with username_env/password_env)"
            )
        return user, password


def parse_config(raw: dict) -> SpotConfig:
    """Validate a ``robot:`` mapping; raises ValueError naming each bad field and its fix."""
    return parse_robot_config(SpotConfig, raw, "spot")
