"""genmos.plugins.robotconfig: what the Spot and MOVO driver configurations share."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import Field

from genmos.plugins.robotconfig import DriverConfig, FrustumConfig, parse_robot_config


class Camera(FrustumConfig):
    near: float = Field(0.2, ge=0)
    far: float = Field(1.5, gt=0)


class Toy(DriverConfig):
    host: str = Field(..., min_length=1)
    camera: Camera = Field(default_factory=Camera)


def test_a_valid_block_ignores_driver_and_name_and_gives_the_world_pose():
    cfg = parse_robot_config(
        Toy,
        {"driver": "toy", "name": "r1", "host": "h", "world_from_frame": [1, 2, 3, 0, 0, 0, 1]},
        "toy",
    )
    assert cfg.host == "h" and (cfg.camera.near, cfg.camera.far) == (0.2, 1.5)
    assert np.allclose(cfg.world_T_frame.position, [1, 2, 3])
    assert parse_robot_config(Toy, {"host": "h"}, "toy").world_from_frame == [0, 0, 0, 0, 0, 0, 1]


@pytest.mark.parametrize(
    "raw, message",
    [
        (
            {"host": "h", "camera": {"near": 2, "far": 1}},
            "robot.camera: Value error, camera.near (2.0) must be < camera.far (1.0)",
        ),
        (
            {"host": "h", "world_from_frame": [1]},
            "robot.world_from_frame: Value error, pose: expected",
        ),
        ({"host": "h", "hots": 1}, "robot.hots: Extra inputs are not permitted"),
        ({}, "robot.host: Field required"),
    ],
)
def test_every_bad_field_is_named(raw, message):
    with pytest.raises(ValueError) as raised:
        parse_robot_config(Toy, raw, "toy")
    assert str(raised.value).startswith("toy config is invalid:\n  ")
    assert message in str(raised.value)


def test_a_block_that_is_not_a_mapping():
    with pytest.raises(ValueError, match="toy: the robot config must be a mapping, got list"):
        parse_robot_config(Toy, [1], "toy")
