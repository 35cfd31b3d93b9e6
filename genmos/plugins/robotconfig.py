"""What robot drivers' configurations share (the ``robot:`` block of a mission).

A real robot's driver (``genmos-spot``, ``genmos-movo``) validates its block with pydantic: its
observation frustum (:class:`FrustumConfig`), the pose of the robot's world frame in the
mission's world (:class:`DriverConfig`), and one parser whose errors name each bad field
(:func:`parse_robot_config`). Each driver subclasses these with its own fields and defaults.
"""

from __future__ import annotations

from typing import TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from genmos.geometry import Pose
from genmos.sections import check_less


class FrustumConfig(BaseModel):
    """The frustum used for observations; fov/aspect (None) default to the camera's intrinsics.
    A driver subclasses it to give near and far their defaults."""

    model_config = ConfigDict(extra="forbid")
    fov: float | None = Field(None, gt=0, lt=180, description="vertical field of view (deg)")
    aspect: float | None = Field(None, gt=0, description="width / height")
    near: float = Field(ge=0)
    far: float = Field(gt=0)

    @model_validator(mode="after")
    def _near_far(self):
        check_less("camera.near", self.near, "camera.far", self.far)
        return self


class DriverConfig(BaseModel):
    """A driver's ``robot:`` block: no unknown keys, and where the robot's world frame is."""

    model_config = ConfigDict(extra="forbid")
    world_from_frame: list[float] = Field(
        default_factory=lambda: [0, 0, 0, 0, 0, 0, 1],
        description="pose [x, y, z, qx, qy, qz, qw] of the robot's world_frame in the mission's world",
    )

    @field_validator("world_from_frame")
    @classmethod
    def _pose7(cls, v):
        Pose.from_list(v)  # raises with a clear message
        return v

    @property
    def world_T_frame(self) -> Pose:
        return Pose.from_list(self.world_from_frame)


C = TypeVar("C", bound=BaseModel)


def parse_robot_config(model: type[C], raw: dict, driver: str) -> C:
    """Validate a ``robot:`` mapping (its ``driver`` and ``name`` keys ignored) as ``model``;
    raises ValueError naming each bad field (``robot.port: ...``)."""
    if not isinstance(raw, dict):
        raise ValueError(f"{driver}: the robot config must be a mapping, got {type(raw).__name__}")
    raw = {k: v for k, v in raw.items() if k not in ("driver", "name")}
    try:
        return model.model_validate(raw)
    except ValidationError as exc:
        lines = [
            f"robot.{'.'.join(map(str, e['loc'])) or '(root)'}: {e['msg']}" for e in exc.errors()
        ]
        raise ValueError(f"{driver} config is invalid:\n  " + "\n  ".join(lines)) from None
