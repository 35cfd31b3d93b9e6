"""SimRobotDriver: a Spot-like robot in a :class:`~genmos.sim.world.SimWorld`, on a simulated clock.

The robot is a base that walks on the floor (a disc, see :mod:`genmos.sim.navigation`) and an
arm that holds the camera up to ``arm_reach`` m away horizontally, at heights ``min_height`` to
``max_height`` and any yaw and pitch. ``move_to(viewpoint)``:

1. refuses (``MoveStatus.FAILED``, with the reason) a camera position outside the height range
   or the room, or within ``camera_radius`` of an obstacle box;
2. picks the free floor cell within arm reach of the camera that the base reaches by the
   shortest walk (``FAILED`` if there is none, or no path to it);
3. costs ``walk / linear_speed + turn / angular_speed`` simulated seconds, where ``turn`` is the
   angle between the old and new camera orientations (``TIMEOUT`` without moving if that exceeds
   the timeout).

Frames are rendered with the hand camera (vertical ``fov``, aspect width/height); depth beyond
``far`` or nearer than ``near`` is 0 (no return). Segmentation and the label of every body ride
along in ``CameraFrame.extras`` for the simulated detector. ``point_cloud(region)`` looks around
from where the base stands with the mapping sensor (see :class:`~genmos.sim.params.MappingParams`)
and keeps the points in the region; ``point_cloud(None)`` is the whole-area map a robot would have
from an earlier mapping run (a tour of standpoints over the reachable floor), computed once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from genmos.geometry import Box3D, Pose, look_at, yaw_pitch_pose
from genmos.local3d.camera import FrustumCamera
from genmos.plugins.interfaces import CameraFrame, MoveResult, MoveStatus, RobotDriver, RobotError
from genmos.sim import render as rmath
from genmos.sim.navigation import FloorMap
from genmos.sim.params import SimRobotParams, parse
from genmos.sim.world import FLOOR, SimWorld


@dataclass(frozen=True)
class MoveRecord:
    """One executed move: when it started (s), the walk (m), the turn (rad) and where it ended."""

    start_s: float
    elapsed_s: float
    walk_m: float
    turn_rad: float
    base_xy: tuple[float, float]
    camera_pose: Pose


def rotation_angle(a: Pose, b: Pose) -> float:
    """Angle (rad) of the rotation taking orientation ``a`` to ``b``."""
    return float(
        (Rotation.from_quat(a.quaternion).inv() * Rotation.from_quat(b.quaternion)).magnitude()
    )


class SimRobotDriver(RobotDriver):
    """The simulated robot; ``params`` as in :class:`~genmos.sim.params.SimRobotParams`."""

    def __init__(self, params: dict[str, Any] | SimRobotParams | None = None):
        self.params = parse(SimRobotParams, params, "robot 'sim'")
        self.world: SimWorld | None = None
        self.floor: FloorMap | None = None
        self._pose: Pose | None = None
        self._base = np.zeros(2)
        self._clock = 0.0
        self._walked = 0.0
        self._area_map: np.ndarray | None = None
        self.moves: list[MoveRecord] = []

    # --- lifecycle ------------------------------------------------------------------------------

    def connect(self) -> None:
        if self.world is not None:
            return
        p = self.params
        try:
            world = SimWorld(p.world, p.target_placement, p.seed, p.distractors, p.targets)
        except (ValueError, KeyError) as exc:
            raise RobotError(f"robot 'sim': cannot build the world: {exc}") from exc
        self.world = world
        lo, hi, _ = world.obstacle_arrays()
        self.floor = FloorMap(
            world.scenario.area, lo, hi, p.base_radius, p.base_height, p.nav_resolution
        )
        s = world.scenario.robot_start
        x, y, h, yaw, pitch = (
            p.start if p.start is not None else (s.x, s.y, s.height, s.yaw_deg, s.pitch_deg)
        )
        cell = self.floor.nearest_free((x, y))
        pose = yaw_pitch_pose((x, y, h), np.radians(yaw), np.radians(pitch))
        problem = self._camera_problem(pose.position)
        if cell is None or problem:
            self.close()
            raise RobotError(
                f"robot 'sim': start {[x, y, h]} is not a valid robot position: {problem or 'no free floor'}"
            )
        self._base = self.floor.centres()[cell]
        self._pose = pose
        self._clock, self._walked, self.moves, self._area_map = 0.0, 0.0, [], None

    def close(self) -> None:
        if self.world is not None:
            self.world.close()
        self.world = None

    def check_params(self) -> list[str]:
        from genmos.sim.params import scenario_problems

        return scenario_problems(self.params)

    def _require(self) -> SimWorld:
        if self.world is None:
            raise RobotError("robot 'sim': not connected; call connect() first")
        return self.world

    # --- state ----------------------------------------------------------------------------------

    def clock(self) -> float:
        """Simulated robot time (s) since connect()."""
        return self._clock

    def camera_pose(self) -> Pose:
        self._require()
        return self._pose

    def camera_model(self) -> FrustumCamera:
        p = self.params
        return FrustumCamera(fov=p.fov, aspect=p.width / p.height, near=p.near, far=p.far)

    @property
    def base_xy(self) -> tuple[float, float]:
        return float(self._base[0]), float(self._base[1])

    @property
    def distance_walked(self) -> float:
        """Metres the base has walked since connect()."""
        return self._walked

    def ground_truth(self) -> dict[str, tuple[float, float, float]]:
        """Centre (world, m) of every target in the world."""
        return self._require().ground_truth()

    # --- moving ---------------------------------------------------------------------------------

    def scene_boxes(self) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """(name, min xyz, max xyz) of every box of the scene's model (furniture, targets,
        distractors; walls excluded): what a report's floor plan draws."""
        lo, hi, names = self._require().obstacle_arrays()
        return list(zip(names, lo, hi))

    def _camera_problem(self, position: np.ndarray) -> str | None:
        """Why the camera cannot be at ``position``, or None."""
        p, world = self.params, self.world
        x, y, z = (float(v) for v in position)
        if not p.min_height - 1e-6 <= z <= p.max_height + 1e-6:
            return f"camera height {z:.3f} m is outside the arm's range {p.min_height}-{p.max_height} m"
        x0, y0, x1, y1 = world.scenario.area
        r = p.camera_radius
        if not (x0 + r <= x <= x1 - r and y0 + r <= y <= y1 - r):
            return f"camera position ({x:.2f}, {y:.2f}) is outside the room [{x0}, {x1}] x [{y0}, {y1}]"
        lo, hi, names = world.obstacle_arrays()
        if len(names):
            gap = np.linalg.norm(np.maximum(np.maximum(lo - position, position - hi), 0.0), axis=1)
            k = int(np.argmin(gap))
            if gap[k] < r:
                return f"camera position ({x:.2f}, {y:.2f}, {z:.2f}) is inside or within {r} m of the {names[k]}"
        return None

    def move_to(self, viewpoint: Pose, timeout_s: float = 60.0) -> MoveResult:
        """Move the camera to ``viewpoint``; unreachable viewpoints return FAILED (never raise)."""
        self._require()
        if not isinstance(viewpoint, Pose):
            return MoveResult(
                MoveStatus.FAILED,
                f"viewpoint must be a Pose, got {type(viewpoint).__name__}",
                0.0,
                self._pose,
            )
        target = viewpoint.position
        problem = self._camera_problem(target)
        if problem:
            return MoveResult(MoveStatus.FAILED, problem, 0.0, self._pose)
        floor, p = self.floor, self.params
        centres = floor.centres()
        reach = np.hypot(centres[..., 0] - target[0], centres[..., 1] - target[1])
        standable = floor.free & (reach <= p.arm_reach)
        if not standable.any():
            return MoveResult(
                MoveStatus.FAILED,
                f"no free floor for the base within arm reach ({p.arm_reach} m) "
                f"of the camera at ({target[0]:.2f}, {target[1]:.2f})",
                0.0,
                self._pose,
            )
        walk = np.where(standable, floor.distances_from(self._base), np.inf)
        if not np.isfinite(walk).any():
            return MoveResult(
                MoveStatus.FAILED,
                f"no path on the floor from the base at ({self._base[0]:.2f}, "
                f"{self._base[1]:.2f}) to within reach of ({target[0]:.2f}, {target[1]:.2f})",
                0.0,
                self._pose,
            )
        k = np.unravel_index(int(np.argmin(walk + 1e-3 * reach)), walk.shape)  # ties: stand closer
        walk_m = float(walk[k])
        turn = rotation_angle(self._pose, viewpoint)
        elapsed = walk_m / p.linear_speed + turn / p.angular_speed
        if elapsed > timeout_s:
            return MoveResult(
                MoveStatus.TIMEOUT,
                f"the move would take {elapsed:.1f} s, more than the "
                f"{timeout_s:.1f} s timeout; the robot stayed",
                0.0,
                self._pose,
            )
        self.moves.append(
            MoveRecord(self._clock, elapsed, walk_m, turn, tuple(centres[k]), viewpoint)
        )
        self._base = centres[k]
        self._pose = viewpoint
        self._clock += elapsed
        self._walked += walk_m
        return MoveResult(
            MoveStatus.SUCCESS,
            f"walked {walk_m:.2f} m, turned {np.degrees(turn):.0f} deg",
            elapsed,
            viewpoint,
        )

    # --- sensing --------------------------------------------------------------------------------

    def capture(self) -> CameraFrame:
        world, p = self._require(), self.params
        r = world.render(self._pose, p.width, p.height, p.fov, p.near, p.render_far)
        depth = r.depth.copy()
        depth[(depth > p.far) | (depth < p.near)] = 0.0  # the depth camera's range
        stamp = self._clock
        self._clock += p.capture_time_s
        extras = {
            "segmentation": r.segmentation,
            "segment_labels": dict(world.labels),
            "targets": world.targets,
        }
        return CameraFrame(r.rgb, depth, r.intrinsics, self._pose, stamp, extras)

    def _mapping_points(self, pose: Pose) -> np.ndarray:
        m, world = self.params.mapping, self.world
        r = world.render(pose, m.width, m.height, m.fov, m.near, m.far)
        mask = r.depth < m.far * (1 - 1e-4)  # nothing drawn: no return
        if not m.include_floor:
            floor_ids = [b for b, name in world.labels.items() if name == FLOOR]
            mask &= ~np.isin(r.segmentation, floor_ids)
        return rmath.backproject(r.depth, r.intrinsics, pose, mask)

    def _look_around(
        self, xy, heights, pitches_deg, yaws: int, aim: np.ndarray | None = None
    ) -> list[Pose]:
        poses = []
        for h in heights:
            eye = np.array([xy[0], xy[1], h])
            for pitch in pitches_deg:
                for yaw in np.arange(yaws) * (2 * np.pi / yaws):
                    poses.append(yaw_pitch_pose(eye, float(yaw), np.radians(pitch)))
            if aim is not None and np.linalg.norm(aim - eye) > 1e-6:
                poses.append(look_at(eye, aim))
        return poses

    def point_cloud(self, region: Box3D | None = None) -> np.ndarray:
        """World points (N, 3): of ``region`` seen by looking around from here, or (None) the
        whole-area map. Floor points are left out unless ``mapping.include_floor``."""
        self._require()
        m = self.params.mapping
        if region is None:
            if self._area_map is None:
                self._area_map = self._build_area_map()
            return self._area_map.copy()
        if not isinstance(region, Box3D):
            raise ValueError(f"region must be a Box3D or None, got {type(region).__name__}")
        poses = self._look_around(self._base, m.heights, m.pitches_deg, m.yaws, aim=region.center)
        points = np.concatenate([self._mapping_points(pose) for pose in poses])
        inside = np.all((points >= region.min) & (points <= region.max), axis=1)
        self._clock += m.time_s
        return rmath.voxel_downsample(points[inside], m.voxel)

    def standpoints(self) -> np.ndarray:
        """(K, 2) base positions of the whole-area map tour: reachable free cells on a lattice."""
        floor, m = self.floor, self.params.mapping
        x0, y0, x1, y1 = self.world.scenario.area
        reachable = np.isfinite(floor.distances_from(self._base)) & floor.free
        centres = floor.centres()
        out = []
        for x in np.arange(x0 + m.spacing / 2, x1, m.spacing):
            for y in np.arange(y0 + m.spacing / 2, y1, m.spacing):
                d = np.hypot(centres[..., 0] - x, centres[..., 1] - y)
                d[~reachable] = np.inf
                k = np.unravel_index(int(np.argmin(d)), d.shape)
                if d[k] <= m.spacing / 2:
                    out.append(centres[k])
        return np.unique(np.array(out).reshape(-1, 2), axis=0)

    def _build_area_map(self) -> np.ndarray:
        m, sc = self.params.mapping, self.world.scenario
        clouds = [  # downsampled per standpoint to keep the memory small
            rmath.voxel_downsample(
                np.concatenate(
                    [
                        self._mapping_points(pose)
                        for pose in self._look_around(
                            xy, m.tour_heights, m.tour_pitches_deg, m.tour_yaws
                        )
                    ]
                ),
                m.voxel,
            )
            for xy in self.standpoints()
        ]
        points = np.concatenate(clouds) if clouds else np.zeros((0, 3))
        x0, y0, x1, y1 = sc.area
        t = sc.wall_thickness
        lo, hi = (
            np.array([x0 - t, y0 - t, -0.01]),
            np.array([x1 + t, y1 + t, sc.wall_height + 0.01]),
        )
        inside = np.all((points >= lo) & (points <= hi), axis=1)
        return rmath.voxel_downsample(points[inside], m.voxel)
