"""Poses, boxes and rotations shared by every part of genmos.

Conventions (metres, radians inside, degrees at the user-facing edges):

- A :class:`Pose` maps its local frame to the world: ``world = R @ local + position``.
- Quaternions are ``(x, y, z, w)``, as scipy and ROS write them.
- A camera frame is the optical one: +z looks forward, +x right, +y down (OpenCV, ROS optical).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation


def _vec3(value, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64).reshape(-1)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected 3 finite numbers, got {value!r}")
    return arr


class _ArrayPair:
    """Equality and hash by the values of two numpy fields (named in ``_pair``), which numpy
    arrays do not give: a value equals another of the same class with equal arrays."""

    _pair: tuple[str, str]

    def __eq__(self, other) -> bool:
        a, b = self._pair
        return (
            isinstance(other, type(self))
            and np.array_equal(getattr(self, a), getattr(other, a))
            and np.array_equal(getattr(self, b), getattr(other, b))
        )

    def __hash__(self) -> int:
        a, b = self._pair
        return hash((tuple(getattr(self, a)), tuple(getattr(self, b))))


@dataclass(frozen=True, eq=False)
class Pose(_ArrayPair):
    """A 6-DoF pose: position (m) and orientation as a unit quaternion (x, y, z, w)."""

    position: np.ndarray
    quaternion: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    _pair = ("position", "quaternion")

    def __post_init__(self):
        object.__setattr__(self, "position", _vec3(self.position, "position"))
        q = np.asarray(self.quaternion, dtype=np.float64).reshape(-1)
        if q.shape != (4,) or not np.all(np.isfinite(q)) or np.linalg.norm(q) < 1e-9:
            raise ValueError(
                f"quaternion: expected 4 finite numbers (x, y, z, w), got {self.quaternion!r}"
            )
        object.__setattr__(self, "quaternion", q / np.linalg.norm(q))

    @property
    def rotation(self) -> np.ndarray:
        """3x3 rotation matrix local -> world."""
        return Rotation.from_quat(self.quaternion).as_matrix()

    def transform(self, points: np.ndarray) -> np.ndarray:
        """Local points (N, 3) to world."""
        return np.asarray(points) @ self.rotation.T + self.position

    def inverse_transform(self, points: np.ndarray) -> np.ndarray:
        """World points (N, 3) to local."""
        return (np.asarray(points) - self.position) @ self.rotation

    def matrix(self) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.position
        return m

    def as_list(self) -> list[float]:
        return [*map(float, self.position), *map(float, self.quaternion)]

    @classmethod
    def from_list(cls, values) -> Pose:
        values = list(values)
        if len(values) != 7:
            raise ValueError(f"pose: expected [x, y, z, qx, qy, qz, qw], got {len(values)} numbers")
        return cls(values[:3], values[3:])


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> Pose:
    """The optical-frame camera pose at ``eye`` whose +z axis points at ``target``."""
    eye, target = _vec3(eye, "eye"), _vec3(target, "target")
    forward = target - eye
    norm = np.linalg.norm(forward)
    if norm < 1e-12:
        raise ValueError("look_at: eye and target coincide")
    forward /= norm
    up = _vec3(up, "up")
    right = np.cross(forward, up)  # optical +x is right of forward, +y = forward x right is down
    if np.linalg.norm(right) < 1e-9:  # looking straight up or down: any right will do
        right = np.cross(forward, np.array([0.0, 1.0, 0.0]))
        if np.linalg.norm(right) < 1e-9:
            right = np.cross(forward, np.array([1.0, 0.0, 0.0]))
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    rot = np.stack([right, down, forward], axis=1)
    return Pose(eye, Rotation.from_matrix(rot).as_quat())


def yaw_pitch_pose(eye, yaw: float, pitch: float) -> Pose:
    """Camera pose at ``eye`` looking along heading ``yaw`` (rad, from +x) tilted by ``pitch``
    (rad, positive looks down)."""
    d = np.array([np.cos(yaw) * np.cos(pitch), np.sin(yaw) * np.cos(pitch), -np.sin(pitch)])
    return look_at(eye, _vec3(eye, "eye") + d)


@dataclass(frozen=True, eq=False)
class Box3D(_ArrayPair):
    """An axis-aligned box in the world: centre and full size (m)."""

    center: np.ndarray
    size: np.ndarray
    _pair = ("center", "size")

    def __post_init__(self):
        object.__setattr__(self, "center", _vec3(self.center, "box.center"))
        size = _vec3(self.size, "box.size")
        if np.any(size <= 0):
            raise ValueError(
                f"box.size: expected 3 positive numbers in metres, got {size.tolist()}"
            )
        object.__setattr__(self, "size", size)

    @property
    def min(self) -> np.ndarray:
        return self.center - self.size / 2

    @property
    def max(self) -> np.ndarray:
        return self.center + self.size / 2

    @classmethod
    def from_points(cls, points: np.ndarray, pad: float = 0.0) -> Box3D:
        points = np.asarray(points, dtype=np.float64)
        lo, hi = points.min(axis=0) - pad, points.max(axis=0) + pad
        return cls((lo + hi) / 2, np.maximum(hi - lo, 1e-6))
