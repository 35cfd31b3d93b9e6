"""The simulated room of the paper's Table I, with a truthful camera and detector.

A 4 x 4 x 2.4 m room (floor, walls, two tables, a shelf, boxes) given to the agent as a point
cloud, as a depth sensor would see it (floor included); the agent's octree covers 3.2 m of it.
Two target cubes (0.002 m^3, 0.126 m a side) are placed uniformly at random in free space.
By default they *rest on a surface* (``placement="resting"``: the floor, under tables included,
table tops, shelf boards, box tops; the surface is chosen in proportion to its area), because
real objects do not float; ``placement="floating"`` places them anywhere in free space. The detector reports a target (with
its true box) when the target's centre is in the camera frustum and in line of sight, judged on a
finer (0.05 m) occupancy map of the true furniture than the agent's; it misses a visible target
with probability ``miss_rate``. Moves cost robot time at 1.0 m/s and 0.87 rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from genmos.agent import MoveAction, Observation
from genmos.geometry import Box3D, Pose, yaw_pitch_pose
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.scene import Box, boxes_points, shelf, table, wall
from genmos.types import Detection

ROOM = ((0.0, 0.0, 0.0), (4.0, 4.0, 2.4))
REGION = ((0.4, 0.4, 0.0), (3.6, 3.6, 2.4))  # what the 3.2 m octree covers of the room
TARGET_SIDE = 0.002 ** (1 / 3)


def furniture() -> list[Box]:
    boxes: list[Box] = []
    boxes += table(1.3, 1.2, 1.2, 0.8, 0.75)
    boxes += table(2.9, 2.6, 0.9, 0.9, 0.72)
    boxes += shelf(1.0, 3.2, 1.0, 0.4, 1.9)
    boxes += [((2.4, 0.6, 0.0), (2.9, 1.1, 0.45)), ((3.1, 1.4, 0.0), (3.5, 1.8, 0.9))]  # boxes
    boxes += [((0.0, 0.0, -0.05), (4.0, 4.0, 0.0))]  # floor
    boxes += wall((0.0, 0.0, 0.0), (4.0, 0.05, 2.4)) + wall((0.0, 3.95, 0.0), (4.0, 4.0, 2.4))
    boxes += wall((0.0, 0.0, 0.0), (0.05, 4.0, 2.4)) + wall((3.95, 0.0, 0.0), (4.0, 4.0, 2.4))
    return boxes


def _overlaps(lo, hi, boxes: list[Box], pad: float = 0.0) -> bool:
    return any(
        np.all(lo < np.asarray(b[1]) + pad) and np.all(hi > np.asarray(b[0]) - pad) for b in boxes
    )


@dataclass
class Room:
    """One trial's world: furniture, targets (id -> centre) and the truthful detector."""

    points: np.ndarray
    targets: dict[str, np.ndarray]
    camera: FrustumCamera
    miss_rate: float
    rng: np.random.Generator

    def __post_init__(self):
        self.grid = VoxelGrid((0.0, 0.0, 0.0), 0.05, 128)
        self.occupancy = OccupancyOctree(self.grid)
        self.occupancy.add_points(self.points)

    def detect(self, pose: Pose) -> list[Detection]:
        """Detections of the targets visible from ``pose``."""
        ids = list(self.targets)
        seen = self.camera.sees(
            pose, self.grid, self.occupancy, np.array([self.targets[i] for i in ids])
        )
        return [
            Detection(oid, Box3D(self.targets[oid], [TARGET_SIDE] * 3))
            for oid, s in zip(ids, seen)
            if s and self.rng.random() >= self.miss_rate
        ]


def _supports(boxes: list[Box]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Top faces (lo, hi) of the boxes inside the region, clipped to it: where targets can rest."""
    rlo, rhi = np.asarray(REGION[0]), np.asarray(REGION[1])
    tops = []
    for lo, hi in boxes:
        lo2, hi2 = np.maximum(np.asarray(lo)[:2], rlo[:2]), np.minimum(np.asarray(hi)[:2], rhi[:2])
        if np.all(hi2 - lo2 > TARGET_SIDE) and rlo[2] <= hi[2] < rhi[2] - TARGET_SIDE:
            tops.append((np.array([*lo2, hi[2]]), np.array([*hi2, hi[2]])))
    return tops


def make_room(
    seed: int,
    camera: FrustumCamera,
    n_targets: int = 2,
    miss_rate: float = 0.05,
    placement: str = "resting",
) -> Room:
    """A room with ``n_targets`` cubes placed at random in free space (seeded); see the module."""
    if placement not in ("resting", "floating"):
        raise ValueError(f"placement: expected 'resting' or 'floating', got {placement!r}")
    rng = np.random.default_rng(seed)
    boxes = furniture()
    half = TARGET_SIDE / 2
    lo, hi = np.asarray(REGION[0]) + half, np.asarray(REGION[1]) - half
    tops = _supports(boxes)
    areas = np.array([np.prod(t[1][:2] - t[0][:2]) for t in tops])
    targets: dict[str, np.ndarray] = {}
    while len(targets) < n_targets:
        if placement == "floating":
            c = lo + rng.random(3) * (hi - lo)
        else:
            tlo, thi = tops[rng.choice(len(tops), p=areas / areas.sum())]
            c = np.empty(3)
            c[:2] = tlo[:2] + half + rng.random(2) * (thi[:2] - tlo[:2] - TARGET_SIDE)
            c[2] = tlo[2] + half + 1e-3
        if not _overlaps(c - half, c + half, boxes) and all(
            np.linalg.norm(c - t) > TARGET_SIDE for t in targets.values()
        ):
            targets[f"target{len(targets)}"] = c
    return Room(
        boxes_points(boxes, spacing=0.03),
        targets,
        camera,
        miss_rate,
        np.random.default_rng(seed + 7),
    )


def start_pose(seed: int, room: Room) -> Pose:
    """A free starting camera pose at 1 m height, random heading (seeded)."""
    rng = np.random.default_rng(seed + 11)
    boxes = furniture()
    while True:
        p = np.asarray(REGION[0]) + rng.random(3) * (np.asarray(REGION[1]) - np.asarray(REGION[0]))
        p[2] = 1.0
        if not _overlaps(p - 0.2, p + 0.2, boxes):
            return yaw_pitch_pose(p, float(rng.uniform(-np.pi, np.pi)), 0.3)


def motion_time(a: Pose, b: Pose, speed: float = 1.0, turn_speed: float = 0.87) -> float:
    """Robot time to go from camera pose ``a`` to ``b``: translation plus rotation."""
    dist = float(np.linalg.norm(b.position - a.position))
    dot = abs(float(np.dot(a.quaternion, b.quaternion)))
    angle = 2 * np.arccos(min(dot, 1.0))
    return dist / speed + angle / turn_speed


def act(agent, pose: Pose, action, observe) -> Pose:
    """Carry out a planned ``action`` from camera pose ``pose`` as the benches do: a Move takes
    :func:`motion_time` and ends at its viewpoint, a Find takes no robot time; the agent is then
    told what ``observe(pose)`` gives there: the camera pose the robot reports (``pose`` itself
    without pose noise) and the detections. The true camera pose after the action."""
    elapsed = 0.0
    if isinstance(action, MoveAction):
        elapsed = motion_time(pose, action.viewpoint)
        pose = action.viewpoint
    reported, detections = observe(pose)
    agent.update(Observation(reported, detections, action_id=action.action_id, elapsed_s=elapsed))
    return pose
