"""SimWorld: a :class:`~genmos.sim.scenarios.Scenario` built in pybullet, and its renderer.

Owns the pybullet client (DIRECT mode, TinyRenderer: no screen, no GPU), the bodies (floor,
walls, furniture from boxes or pybullet_data models, targets, distractors), the label of every
body for segmentation, the box model of the scene for collision checks, and rendering RGB,
depth (metres) and segmentation from any camera pose.

Nothing is simulated dynamically: every body is fixed where it is put, so a world is fully
determined by its scenario, the target placement and the seed (which draws the distractors and,
for ``target_placement="random"``, the spots).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb
import pybullet_data

from genmos.geometry import Box3D, Pose
from genmos.sim import render as rmath
from genmos.sim.scenarios import Scenario
from genmos.sim.worldfile import get_scenario

FLOOR = "floor"
WALL = "wall"
NUM_RANDOM_URDFS = 1000  # pybullet_data/random_urdfs/000 .. 999


@dataclass
class Render:
    """One rendered image: RGB (H, W, 3) uint8, z-depth (H, W) float32 metres, body ids (H, W)."""

    rgb: np.ndarray
    depth: np.ndarray
    segmentation: np.ndarray
    intrinsics: np.ndarray


@dataclass(frozen=True)
class Obstacle:
    """One box of the scene's box model, and what it belongs to."""

    name: str
    lo: np.ndarray
    hi: np.ndarray


class SimWorld:
    """The scene in its own pybullet DIRECT client. Call :meth:`close` when done.

    Args:
        scenario: a :class:`Scenario`, the name of a shipped one ('lobby', 'tables', 'kitchen')
            or the path of a world file.
        target_placement: index into the scenario's placements, or "random" (spots drawn with ``seed``).
        seed: draws the distractors (and the random placement).
        distractors: how many random_urdfs objects to scatter (None: the scenario's default).
        targets: which of the scenario's targets to put in the world (None: all).
    """

    def __init__(
        self,
        scenario: Scenario | str,
        target_placement: int | str = 0,
        seed: int = 0,
        distractors: int | None = None,
        targets: list[str] | None = None,
    ):
        self.scenario = get_scenario(scenario) if isinstance(scenario, str) else scenario
        self.seed = int(seed)
        self._rng = np.random.default_rng(self.seed)
        self.placement = self._choose_placement(target_placement, targets)
        self.labels: dict[
            int, str
        ] = {}  # body id -> name (target name, furniture name, floor, ...)
        self.target_ids: dict[str, int] = {}
        self.obstacles: list[Obstacle] = []
        self.client = pb.connect(pb.DIRECT)
        try:
            pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.client)
            self._build(self.scenario.distractors if distractors is None else int(distractors))
        except Exception:
            self.close()
            raise

    # --- building -------------------------------------------------------------------------------

    def _choose_placement(self, target_placement, targets) -> dict[str, str]:
        sc = self.scenario
        names = [t.name for t in sc.targets] if targets is None else list(targets)
        for name in names:
            sc.target(name)  # raises with the list of targets
        if isinstance(target_placement, str):
            if target_placement != "random":
                raise ValueError(
                    f"target_placement: expected an index 0..{len(sc.placements) - 1} or 'random', got {target_placement!r}"
                )
            if len(names) > len(sc.spots):
                raise ValueError(
                    f"target_placement: {len(names)} targets but only {len(sc.spots)} spots"
                )
            order = self._rng.permutation(len(sc.spots))
            return {name: sc.spots[i].name for name, i in zip(names, order)}
        index = int(target_placement)
        if not 0 <= index < len(sc.placements):
            raise ValueError(
                f"target_placement: scenario {sc.name!r} has placements 0..{len(sc.placements) - 1}, got {index}"
            )
        return {name: sc.placements[index][name] for name in names}

    def _box_body(self, lo, hi, color, name: str) -> int:
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        half = ((hi - lo) / 2).tolist()
        c = self.client
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=c)
        vis = pb.createVisualShape(
            pb.GEOM_BOX, halfExtents=half, rgbaColor=list(color), physicsClientId=c
        )
        body = pb.createMultiBody(0, col, vis, ((lo + hi) / 2).tolist(), physicsClientId=c)
        self.labels[body] = name
        return body

    def _add_obstacle(self, name: str, lo, hi) -> None:
        self.obstacles.append(Obstacle(name, np.asarray(lo, float), np.asarray(hi, float)))

    def _load(self, path: str, position, yaw: float = 0.0, scale: float = 1.0) -> int:
        quat = pb.getQuaternionFromEuler([0.0, 0.0, yaw])
        return pb.loadURDF(
            path,
            list(position),
            quat,
            useFixedBase=True,
            globalScaling=scale,
            physicsClientId=self.client,
        )

    def _place_on(self, body: int, bottom_centre) -> None:
        """Move ``body`` so that the centre of its bounding box's bottom face is at ``bottom_centre``."""
        c = self.client
        pos, quat = pb.getBasePositionAndOrientation(body, physicsClientId=c)
        lo, hi = (np.asarray(v) for v in pb.getAABB(body, physicsClientId=c))
        anchor = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
        new = np.asarray(pos) + np.asarray(bottom_centre, float) - anchor
        pb.resetBasePositionAndOrientation(body, new.tolist(), quat, physicsClientId=c)

    def _build(self, n_distractors: int) -> None:
        sc, c = self.scenario, self.client
        x0, y0, x1, y1 = sc.area
        t, h = sc.wall_thickness, sc.wall_height
        # a box, not pybullet_data's plane.urdf: its big textured plane doubles the render time
        self._box_body(
            (x0 - t, y0 - t, -0.02), (x1 + t, y1 + t, 0.0), (0.72, 0.74, 0.78, 1.0), FLOOR
        )
        grey = (0.82, 0.82, 0.78, 1.0)
        for lo, hi in (
            ((x0 - t, y0 - t, 0), (x1 + t, y0, h)),
            ((x0 - t, y1, 0), (x1 + t, y1 + t, h)),
            ((x0 - t, y0, 0), (x0, y1, h)),
            ((x1, y0, 0), (x1 + t, y1, h)),
        ):
            self._box_body(lo, hi, grey, WALL)
        for lo, hi in sc.walls:  # inner walls: obstacles to the base, unlike the outer ring
            self._box_body(lo, hi, grey, WALL)
            self._add_obstacle(WALL, lo, hi)
        for piece in sc.furniture:
            if piece.asset is None:
                for lo, hi in piece.boxes:
                    self._box_body(lo, hi, piece.color, piece.name)
            else:
                a = piece.asset
                body = self._load(a.path, a.position, a.yaw, a.scale)
                self.labels[body] = piece.name
            for lo, hi in piece.boxes:
                self._add_obstacle(piece.name, lo, hi)
        for name, spot_name in self.placement.items():
            model = sc.target(name)
            yaw = float(self._rng.uniform(-np.pi, np.pi))
            body = self._load(model.path, (0, 0, 0), yaw, model.scale)
            self._place_on(body, sc.spot(spot_name).position)
            self.labels[body] = name
            self.target_ids[name] = body
            lo, hi = pb.getAABB(body, physicsClientId=c)
            self._add_obstacle(name, lo, hi)
        self._scatter_distractors(n_distractors)

    def _scatter_distractors(self, count: int) -> None:
        """Put ``count`` random_urdfs objects on the scenario's surfaces, away from the targets."""
        surfaces = self.scenario.surfaces
        if count <= 0 or not surfaces:
            return
        taken = [self.target_centre(name)[:2] for name in self.target_ids]
        indices = self._rng.choice(NUM_RANDOM_URDFS, size=count, replace=False)
        for index in indices:
            for _ in range(50):  # rejection sampling: keep 0.3 m from targets and other distractors
                s = surfaces[int(self._rng.integers(len(surfaces)))]
                xy = self._rng.uniform(s.lo, s.hi)
                if all(np.hypot(*(xy - other)) > 0.3 for other in taken):
                    break
            else:
                continue
            name = f"distractor_{int(index):03d}"
            body = self._load(
                f"random_urdfs/{int(index):03d}/{int(index):03d}.urdf",
                (0, 0, 0),
                float(self._rng.uniform(-np.pi, np.pi)),
            )
            self._place_on(body, (xy[0], xy[1], s.z))
            self.labels[body] = name
            lo, hi = pb.getAABB(body, physicsClientId=self.client)
            self._add_obstacle(name, lo, hi)
            taken.append(xy)

    # --- queries --------------------------------------------------------------------------------

    @property
    def targets(self) -> list[str]:
        return list(self.target_ids)

    def target_box(self, name: str) -> Box3D:
        """Axis-aligned bounding box of target ``name`` (world)."""
        if name not in self.target_ids:
            raise KeyError(f"no target {name!r} in this world; targets: {self.targets}")
        lo, hi = pb.getAABB(self.target_ids[name], physicsClientId=self.client)
        return Box3D((np.asarray(lo) + np.asarray(hi)) / 2, np.asarray(hi) - np.asarray(lo))

    def target_centre(self, name: str) -> np.ndarray:
        return self.target_box(name).center

    def ground_truth(self) -> dict[str, tuple[float, float, float]]:
        """Centre (world, m) of every target's bounding box."""
        return {name: tuple(float(v) for v in self.target_centre(name)) for name in self.target_ids}

    def obstacle_arrays(self) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """The box model as (N, 3) mins, (N, 3) maxes and names (walls excluded: see ``area``)."""
        lo = np.array([o.lo for o in self.obstacles]).reshape(-1, 3)
        hi = np.array([o.hi for o in self.obstacles]).reshape(-1, 3)
        return lo, hi, [o.name for o in self.obstacles]

    # --- rendering ------------------------------------------------------------------------------

    def render(
        self, pose: Pose, width: int, height: int, fov: float, near: float, far: float
    ) -> Render:
        """Render from the optical-frame ``pose`` with vertical ``fov`` (deg) and aspect width/height.

        Depth is the z-depth in metres of whatever is drawn, ``far`` where nothing is.
        """
        _, _, rgba, zbuf, seg = pb.getCameraImage(
            int(width),
            int(height),
            viewMatrix=rmath.view_matrix(pose),
            projectionMatrix=rmath.projection_matrix(fov, width / height, near, far),
            renderer=pb.ER_TINY_RENDERER,
            physicsClientId=self.client,
        )
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)
        zbuf = np.asarray(zbuf, dtype=np.float64).reshape(height, width)
        seg = np.asarray(seg, dtype=np.int32).reshape(height, width)
        depth = rmath.linearize_depth(zbuf, near, far).astype(np.float32)
        return Render(rgba[..., :3].copy(), depth, seg, rmath.intrinsics(width, height, fov))

    def close(self) -> None:
        """Disconnect the pybullet client; safe to call twice."""
        client, self.client = getattr(self, "client", None), None
        if client is not None:
            try:
                pb.disconnect(physicsClientId=client)
            except pb.error:
                pass

    def __enter__(self) -> SimWorld:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
