"""``genmos bench floor``: search a multi-room floor for one cat, POUCT against frontier
exploration.

For each floor area and planner, ``trials`` seeded trials, each on its own generated floor
(:func:`floor_for_trial`) with one cat (a 0.1 m cube) at one of its spots drawn by the trial's
seed, the robot at the floor's start. ``pouct`` is the hierarchical search with ``bench hier``'s
configuration (2D POUCT over a topological graph, 3D local searches) and the policy across
rooms of :func:`floor_policy`; ``frontier`` is frontier
exploration (:class:`~genmos.global2d.frontier.FrontierSearch`) with the same camera, detector
and motion. ``--map prior``: both get the floor's point cloud (a map from an earlier mapping
run); ``--map explore``: nothing is known beyond the floor's bounds and what the robot has seen
(each frame brings the points its depth camera shows; a Stay's region request is answered with
the points the frames showed in its box), for both planners.

The world is simulated here, without pybullet: the detector is ``bench hier``'s (truthful: the
cat's centre in the frustum and in line of sight on a 0.05 m map of the floor around it; it
misses 5% of the time); a move takes its path along the floor (shortest path on the floor's
0.05 m free raster, at 1.0 m/s) plus its rotation (0.87 rad/s), so a planner gains nothing from
straight lines through walls; with ``frame_every_s`` > 0 the camera streams frames along each
move (:mod:`genmos.bench.motion`) and the robot stops where its detector fires (see
:func:`search`), else it takes one frame per action, at its end; the length and the area
covered (cells of 0.3 m in the camera's 2D field of view) are measured by the world, the same
for both planners. The budget is total
system time (planning + belief updates + simulated motion), 600 s at 100 m^2 and 1,200 s at
400 m^2 (600 s x sqrt(area / 100) in general).

The floors are :mod:`genmos.sim.floorgen`'s (rooms off corridors, doorways 0.9-1.2 m,
furniture from a catalogue, every spot reachable and seen from a reachable viewpoint): trial i
searches the floor of seed ``seed + i``, the same floor and cat for every planner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from statistics import mean

import numpy as np

from genmos.agent import MoveAction, Observation, RegionRequest
from genmos.bench.motion import move_duration, move_frames
from genmos.geometry import Box3D, Pose, yaw_pitch_pose
from genmos.global2d.fov2d import camera_fan
from genmos.global2d.graph2d import floor_distances
from genmos.global2d.region2d import SearchRegion2D
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.observation import Detection
from genmos.local3d.occupancy import OccupancyOctree

AREAS = (100.0, 400.0)
PLANNERS = ("pouct", "frontier")
MAPS = ("prior", "explore")
MAX_STEPS = 2000
SIDE = 0.1  # the cat's side (m)
MISS = 0.05  # the detector misses a visible cat this often
SPEED, TURN_SPEED = 1.0, 0.87
# the targets (prior map): success at 100 / 400 m^2
TARGET_SUCCESS = {100.0: 0.9, 400.0: 0.8}
# The robot's camera streams a frame every this many seconds of robot time along each move and
# the robot stops where its detector fires (both planners alike; 0: one frame per action, at its
# end). A robot walking a building sees on its way, as the frontier baseline's definition says
# ("detect the target on the way"); ``--frame-every`` sets it per run.
FRAME_EVERY_S = 1.0
# The camera (``--camera-far``, ``--camera-fov``): bench hier's (Spot's hand camera, 53 deg,
# 0.2-1.5 m) unless a run sets its range or vertical field of view; the aspect and near stay.
# The largest range and the field of view allowed: the detector's map around the cat
# (:func:`detector_cells`) must hold every pose from which the camera could see it.
CAMERA_FAR_MAX_M = 4.0
CAMERA_FOV_RANGE_DEG = (20.0, 80.0)
DETECTOR_VOXEL_M = 0.05


def _number(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def floor_camera(far: float | None = None, fov: float | None = None):
    """The floor search's camera: ``bench hier``'s with range ``far`` (m) and vertical field of
    view ``fov`` (deg) if given; a ValueError naming ``--camera-far`` / ``--camera-fov`` unless
    near < far <= :data:`CAMERA_FAR_MAX_M` and fov lies in :data:`CAMERA_FOV_RANGE_DEG`."""
    from genmos.bench import hier

    base = hier.CAMERA
    f = base.far if far is None else _number(far)
    if not (base.near < f <= CAMERA_FAR_MAX_M):
        raise ValueError(
            f"--camera-far: expected metres in ({base.near:g}, {CAMERA_FAR_MAX_M:g}] (beyond the "
            f"near plane, {base.near:g} m; default {base.far:g}, the hand camera), got {far!r}"
        )
    v = base.fov if fov is None else _number(fov)
    lo, hi = CAMERA_FOV_RANGE_DEG
    if not (lo <= v <= hi):
        raise ValueError(
            f"--camera-fov: expected vertical degrees in [{lo:g}, {hi:g}] (default {base.fov:g}, "
            f"the hand camera), got {fov!r}"
        )
    return replace(base, far=f, fov=v)


def camera_reach(camera) -> float:
    """The farthest a point in ``camera``'s frustum lies from it (m): the far plane's corner."""
    return float(camera.far * math.sqrt(1.0 + camera.tan_h**2 + camera.tan_v**2))


def detector_cells(camera) -> int:
    """Voxels a side of the detector's map around the cat (0.05 m voxels, a power of two): the
    cube reaches at least :func:`camera_reach` + 0.1 m from the cat each way, so every camera
    pose that could see the cat lies inside it and every line of sight is on the map."""
    need = 2.0 * (camera_reach(camera) + 0.1) / DETECTOR_VOXEL_M
    return max(128, 1 << math.ceil(math.log2(need)))


def check_area(area_m2: float) -> float:
    """``area_m2`` if the floor generator makes floors that large, else a ValueError naming
    ``--area`` and the range."""
    from genmos.sim.floorgen import check_area as generator_range

    return generator_range(area_m2)


def budget_s(area_m2: float) -> float:
    """Total system time allowed (s): 600 at 100 m^2, 1,200 at 400 m^2."""
    return 600.0 * math.sqrt(area_m2 / 100.0)


@dataclass
class Floor:
    """A floor to search: its point cloud (the prior map), area box, the cat's possible spots
    (name, bottom centre) and the robot's start pose."""

    points: np.ndarray
    area: tuple
    spots: list[tuple[str, np.ndarray]]
    start: Pose
    area_m2: float


def floor_for_trial(area_m2: float, seed: int) -> Floor:
    """The floor of one trial: a generated office or home floor of about ``area_m2`` m^2
    (:func:`genmos.sim.floorgen.generate_floor`, seeded by ``seed``), as a point cloud of its
    boxes (floor, walls, furniture), its spots and the robot's start."""
    from genmos.sim.floorgen import generate_floor
    from genmos.sim.worldfile import parse_world

    check_area(area_m2)
    scenario = parse_world(generate_floor(area_m2, seed).world, f"floor-{area_m2:g}-{seed}")
    return scenario_floor(scenario)


def scenario_boxes(scenario, top: float) -> list:
    """The boxes of a scenario (floor slab, walls around its area and inside it, furniture),
    cut at height ``top`` (the search region's top and a margin: the cat lies below it)."""
    x0, y0, x1, y1 = scenario.area
    t, h = scenario.wall_thickness, min(scenario.wall_height, top)
    boxes = [((x0 - t, y0 - t, -0.05), (x1 + t, y1 + t, 0.0))]
    boxes += [
        ((x0 - t, y0 - t, 0.0), (x1 + t, y0, h)),
        ((x0 - t, y1, 0.0), (x1 + t, y1 + t, h)),
        ((x0 - t, y0, 0.0), (x0, y1, h)),
        ((x1, y0, 0.0), (x1 + t, y1, h)),
    ]
    boxes += list(scenario.walls) + [b for f in scenario.furniture for b in f.boxes]
    out = []
    for lo, hi in boxes:
        if lo[2] < top:
            out.append((tuple(lo), (hi[0], hi[1], min(hi[2], top))))
    return out


def scenario_floor(scenario, spacing: float = 0.03) -> Floor:
    """A :class:`Floor` of a simulation scenario (a world file's): its boxes' points every
    ``spacing`` m, its search region, its spots and its robot start."""
    from genmos.scene import boxes_points

    lo, hi = scenario.search_region
    points = boxes_points(scenario_boxes(scenario, hi[2] + 0.1), spacing)
    r = scenario.robot_start
    start = yaw_pitch_pose([r.x, r.y, r.height], np.radians(r.yaw_deg), np.radians(r.pitch_deg))
    x0, y0, x1, y1 = scenario.area
    spots = [(s.name, np.asarray(s.position, float)) for s in scenario.spots]
    return Floor(points, (tuple(lo), tuple(hi)), spots, start, float((x1 - x0) * (y1 - y0)))


@dataclass
class FloorWorld:
    """The simulated floor: the cat, the detector, motion along the floor, and what was seen."""

    floor: Floor
    target: np.ndarray
    spot: str
    rng: np.random.Generator
    cell_size: float = 0.3
    camera: object = None
    _dist: dict = field(default_factory=dict, repr=False)
    _fine_graph: object = field(default=None, repr=False)  # the fine raster's graph (paths)

    def __post_init__(self):
        from genmos.bench import hier

        self.camera = self.camera or hier.CAMERA
        pts = self.floor.points
        # the detector's map: 0.05 m voxels in a cube around the cat (6.4 m for the hand
        # camera) that holds every view that could see it (detector_cells)
        n = detector_cells(self.camera)
        half = n * DETECTOR_VOXEL_M / 2
        lo = self.target - [half, half, self.target[2] + 0.1]
        self.grid = VoxelGrid(tuple(lo), DETECTOR_VOXEL_M, n)
        near = np.all((pts >= lo) & (pts < lo + n * DETECTOR_VOXEL_M), axis=1)
        self.occupancy = OccupancyOctree(self.grid)
        self.occupancy.add_points(pts[near])
        lo2, hi2 = self.floor.area
        self.region = SearchRegion2D.from_point_cloud(
            pts, self.floor.start.position[:2], self.cell_size, (lo2, hi2)
        )
        self.seen = np.zeros(self.region.shape, bool)
        self.shown = np.zeros(len(pts), bool)  # the points some frame showed (explore)
        self.length_m = 0.0
        self.look(self.floor.start)

    def detect(self, pose: Pose) -> list[Detection]:
        if (
            self.camera.sees(pose, self.grid, self.occupancy, self.target[None])[0]
            and self.rng.random() >= MISS
        ):
            return [Detection("cat", Box3D(self.target, [SIDE] * 3))]
        return []

    def look(self, pose: Pose) -> None:
        """Count the cells in the camera's 2D field of view from ``pose`` as covered."""
        self.seen |= camera_fan(self.region, self.camera, pose)

    def frame_points(self, pose: Pose) -> np.ndarray:
        """The floor's points a depth camera at ``pose`` shows (explore): those in the cells of
        its 2D field of view (occluded by the true walls) within its range."""
        if not hasattr(self, "_point_cell"):
            cells, inside = self.region.cell_of(self.floor.points)
            flat = np.ravel_multi_index(tuple(cells.T), self.region.shape)
            self._point_cell = np.where(inside, flat, -1)
        fan = camera_fan(self.region, self.camera, pose).ravel()
        cell = self._point_cell
        keep = (cell >= 0) & fan[np.maximum(cell, 0)]
        near = np.linalg.norm(self.floor.points[keep, :2] - pose.position[:2], axis=1)
        keep[keep] = near <= self.camera.far
        self.shown |= keep
        return self.floor.points[keep]

    def shown_points(self, box: Box3D) -> np.ndarray:
        """The points the frames have shown so far within ``box`` (explore's map of a box)."""
        pts = self.floor.points
        return pts[self.shown & np.all((pts >= box.min) & (pts <= box.max), axis=1)]

    @property
    def covered_m2(self) -> float:
        return float((self.seen & ~self.region.occluders).sum() * self.cell_size**2)

    def floor_length(self, a: np.ndarray, b: np.ndarray) -> float:
        """Path length (m) from ``a`` to ``b`` (x, y) along the floor; the straight line when
        it is short (within a cell or two) or when either end is off the free floor."""
        straight = float(np.linalg.norm(b[:2] - a[:2]))
        if straight <= 2 * self.cell_size:
            return straight
        cells, inside = self.region.cell_of(np.array([a[:2], b[:2]]))
        if not inside.all() or not self.region.reachable[tuple(cells.T)].all():
            return straight
        key = tuple(cells[0])
        if key not in self._dist:
            if len(self._dist) > 256:
                self._dist.clear()
            self._dist[key] = floor_distances(self.region, cells[:1])[0].reshape(self.region.shape)
        d = float(self._dist[key][tuple(cells[1])])
        return max(straight, d) if math.isfinite(d) else straight

    def floor_path(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The path (a polyline of (x, y), from ``a`` to ``b``) a move takes along the floor:
        the straight line when it is on free floor (or short, or an end is off the free floor,
        as :meth:`floor_length`), else the shortest 8-connected path on the region's fine raster
        between the two ends' cells (the path :meth:`floor_length` measures)."""
        a, b = np.asarray(a, float)[:2], np.asarray(b, float)[:2]
        line = np.array([a, b])
        region = self.region
        length = self.floor_length(a, b)
        if region.fine_reachable is None or length <= np.linalg.norm(b - a) + 1e-9:
            return line
        free = region.fine_reachable
        n = max(int(np.ceil(np.linalg.norm(b - a) / (region.fine / 2))), 1)
        samples = a + np.linspace(0.0, 1.0, n + 1)[:, None] * (b - a)
        if free[tuple(region.fine_pixel(samples).T)].all():
            return line  # nothing in the way: the robot walks it straight
        if self._fine_graph is None:
            from genmos.global2d.graph2d import _grid_graph

            self._fine_graph = _grid_graph(free, region.fine).tocsr()
        from scipy.sparse.csgraph import dijkstra

        cells, _ = region.cell_of(line)
        ends = region.fine_pixel(region.centers(cells))
        src, dst = np.ravel_multi_index(tuple(ends.T), free.shape)
        _, pred = dijkstra(
            self._fine_graph,
            directed=False,
            indices=int(src),
            return_predecessors=True,
            limit=length + 2 * region.fine,
        )
        if pred[dst] < 0 and dst != src:
            return line
        chain = [int(dst)]
        while chain[-1] != src:
            chain.append(int(pred[chain[-1]]))
        pix = np.array(np.unravel_index(np.array(chain[::-1]), free.shape)).T
        middle = region.fine_origin + (pix + 0.5) * region.fine
        return np.vstack([a, middle, b])

    def move_time(self, a: Pose, b: Pose) -> float:
        """Robot time (s) from camera pose ``a`` to ``b``: along the floor, then the turn."""
        return move_duration(self.floor_length(a.position, b.position), a, b, SPEED, TURN_SPEED)

    def move(self, a: Pose, b: Pose, stop_s: float | None = None) -> float:
        """Move from camera pose ``a`` to ``b``: the robot time (s) it takes, its length added
        to :attr:`length_m`; ``stop_s``: the robot stopped that far into the move (its
        detector fired), charged that time and the share of the length it went."""
        dist = self.floor_length(a.position, b.position)
        total = move_duration(dist, a, b, SPEED, TURN_SPEED)
        if stop_s is None or stop_s >= total:
            self.length_m += dist
            return total
        self.length_m += dist * max(stop_s, 0.0) / total
        return max(float(stop_s), 0.0)

    def frames(self, a: Pose, b: Pose, every_s: float) -> list[tuple[float, Pose]]:
        """The streamed frames along the move from ``a`` to ``b`` (robot time since the move
        started, camera pose), every ``every_s`` strictly before its end
        (:func:`~genmos.bench.motion.move_frames` on :meth:`floor_path`, charged
        :meth:`floor_length`); none when ``every_s`` is 0."""
        if every_s == 0:
            return []
        path = self.floor_path(a.position, b.position)
        length = self.floor_length(a.position, b.position)
        return move_frames(
            a, b, path, speed=SPEED, turn_speed=TURN_SPEED, every_s=every_s, length_m=length
        )


# The hierarchical search's policy across rooms (on top of bench hier's configuration): graph
# nodes spread over the belief by greedy coverage, so that every room of mass has a node to
# go to and stay at; local searches that end once their last steps clear less than this share
# of what their first steps cleared. None / "score": bench hier's policy.
GRAPH_SELECTION = "coverage"
LEAVE_SHARE: float | None = 0.5
# A local search's time per Stay (s of total time since it was made or resumed; None: bench
# hier's, no cap): ``local_max_s``.
LOCAL_MAX_S: float | None = None
# A Stay's box placed by the unfound mass with the cells already looked at counting this share
# less (None: bench hier's, no discount): ``stay_seen_weight``.
STAY_SEEN_WEIGHT: float | None = None
# A Stay may first take the robot this far (m) along the floor into a box of more mass (None:
# bench hier's config, the box holds the robot): ``stay_reach``.
STAY_REACH: float | None = None
# The local search's shape on floors (None: bench hier's): the octree's voxels a side (a power
# of two, at bench hier's 0.1 m, the cat's side: 32 is a 3.2 m box), the steps a Stay may take
# (``local_max_steps``) and the local planner's simulations a step (``planner.num_sims``).
LOCAL_OCTREE_SIZE: int | None = None
LOCAL_MAX_STEPS: int | None = None
LOCAL_NUM_SIMS: int | None = None


def floor_policy(cfg):
    """``cfg`` (a HierarchicalConfig) with the floor's policy across rooms (see
    :data:`GRAPH_SELECTION`, :data:`LEAVE_SHARE`, :data:`LOCAL_MAX_S`,
    :data:`STAY_SEEN_WEIGHT` and :data:`STAY_REACH`) and its local search's shape (:data:`LOCAL_OCTREE_SIZE`,
    :data:`LOCAL_MAX_STEPS`, :data:`LOCAL_NUM_SIMS`); a bad value raises the config's own
    error, which names the field."""
    graph = cfg.graph.model_copy(update={"selection": GRAPH_SELECTION})
    local = cfg.local
    if LOCAL_OCTREE_SIZE is not None:
        local = replace(local, octree_size=LOCAL_OCTREE_SIZE)
    if LOCAL_NUM_SIMS is not None:
        planner = local.planner.model_dump() | {"num_sims": LOCAL_NUM_SIMS}
        local = replace(local, planner=type(local.planner).model_validate(planner))
    return replace(
        cfg,
        graph=graph,
        local=local,
        local_leave_share=LEAVE_SHARE,
        local_max_s=LOCAL_MAX_S,
        local_max_steps=cfg.local_max_steps if LOCAL_MAX_STEPS is None else LOCAL_MAX_STEPS,
        stay_seen_weight=STAY_SEEN_WEIGHT,
        stay_reach=STAY_REACH,
    )


def make_agent(planner: str, floor: Floor, seed: int, map_mode: str = "prior", camera=None):
    """The search agent of ``planner`` (pouct | frontier) for ``floor``: given the floor's
    point cloud (``map_mode`` prior), or only its bounds and what it observes (explore);
    ``camera``: its camera at every level (local searches, the global level, frontier; None:
    ``bench hier``'s)."""
    check_map(map_mode, [planner])
    from genmos.bench import hier
    from genmos.local3d.config import PlannerConfig

    cfg = replace(hier.config(seed), area_box=floor.area)
    if camera is not None:
        cfg = replace(cfg, local=replace(cfg.local, camera=camera))
    if planner == "pouct":
        cfg = floor_policy(cfg)
        from genmos.global2d.hierarchy import HierarchicalSearch

        if map_mode == "explore":
            return HierarchicalSearch(cfg, None, floor.start, explore=True)
        return HierarchicalSearch(cfg, floor.points, floor.start)
    if planner == "frontier":
        from genmos.global2d.frontier import FrontierSearch

        cfg = replace(cfg, planner=PlannerConfig(kind="frontier"))
        if map_mode == "explore":
            return FrontierSearch(cfg, None, floor.start, explore=True)
        return FrontierSearch(cfg, floor.points, floor.start)
    raise ValueError(f"--planner: unknown planner {planner!r}; choose from {list(PLANNERS)}")


def check_map(map_mode: str, planners=PLANNERS) -> None:
    """A ValueError naming ``--map`` unless ``map_mode`` is prior or explore."""
    if map_mode not in MAPS:
        raise ValueError(f"--map: expected one of {list(MAPS)}, got {map_mode!r}")


def check_frame_every(frame_every_s: float) -> float:
    """``frame_every_s`` if it is a finite number of seconds >= 0, else a ValueError naming
    ``--frame-every``."""
    v = _number(frame_every_s)
    if not (v >= 0 and math.isfinite(v)):
        raise ValueError(frame_every_error(frame_every_s))
    return v


def frame_every_error(value) -> str:
    """The message for a bad ``--frame-every`` ``value``."""
    return (
        f"--frame-every: expected seconds of robot time >= 0 (0: one frame per action; "
        f"default {FRAME_EVERY_S:g}: a frame every {FRAME_EVERY_S:g} s of a move), got {value!r}"
    )


def run_trial(
    area_m2: float,
    planner: str,
    map_mode: str,
    seed: int,
    max_steps: int = MAX_STEPS,
    frame_every_s: float = FRAME_EVERY_S,
    camera_far: float | None = None,
    camera_fov: float | None = None,
) -> dict:
    """One seeded floor search (the floor, the cat's spot and the start drawn by ``seed``);
    its figures (success, times, length, area covered). ``frame_every_s``: the camera's frames
    along each move (see :func:`search`; 0: one frame per action); ``camera_far``,
    ``camera_fov``: the camera's range and field of view (:func:`floor_camera`), the same for
    the world's detector and coverage and for the agent."""
    import time

    check_map(map_mode, [planner])
    check_frame_every(frame_every_s)
    camera = floor_camera(camera_far, camera_fov)
    t0, c0 = time.perf_counter(), time.process_time()
    floor = floor_for_trial(area_m2, seed)
    rng = np.random.default_rng([seed, 11])
    name, bottom = floor.spots[int(rng.integers(len(floor.spots)))]
    world = FloorWorld(
        floor,
        bottom + [0.0, 0.0, SIDE / 2 + 1e-3],
        name,
        np.random.default_rng([seed, 13]),
        camera=camera,
    )
    agent = make_agent(planner, floor, seed, map_mode, camera)
    result = search(world, agent, budget_s(area_m2), max_steps, frame_every_s=frame_every_s)
    return {
        "area_m2": float(area_m2),  # as asked (the row's); the floor's own area beside it
        "floor_m2": floor.area_m2,
        "planner": planner,
        "map": map_mode,
        "frame_every_s": float(frame_every_s),
        "camera_far": camera.far,
        "camera_fov": camera.fov,
        "seed": seed,
        **result,
        "wall_s": time.perf_counter() - t0,
        # this process's CPU seconds (all its threads): beside wall_s, what sharing cores cost
        "cpu_s": time.process_time() - c0,
    }


def search(
    world: FloorWorld,
    agent,
    budget: float,
    max_steps: int = MAX_STEPS,
    *,
    poses: bool = False,
    frame_every_s: float = 0.0,
) -> dict:
    """Drive ``agent`` in ``world`` until the cat is declared, the budget (s of total system
    time) or ``max_steps`` is spent, or (frontier) nothing is left to explore; ``poses``: the
    result lists the camera poses moved to (or stopped at), too.

    ``frame_every_s`` > 0: the camera streams a frame every that many seconds of robot time
    along each move (:meth:`FloorWorld.frames`), each seen, detected and reported to the agent
    as partial feedback (``action_finished=False``, the robot time since the frame before); a
    frame in which the detector fires stops the robot there: it finishes the move at that pose,
    charged the time up to it. 0: one frame per action, at its end."""
    check_frame_every(frame_every_s)
    floor, pose = world.floor, world.floor.start
    explore = getattr(agent, "explore", False)

    def cloud(at: Pose) -> np.ndarray | None:
        return world.frame_points(at) if explore else None

    agent.update(Observation(pose, world.detect(pose), point_cloud=cloud(pose)))
    steps, outcome = 0, "budget"
    path = []
    while True:
        if agent.done:
            outcome = "found"
            break
        if agent.elapsed_s >= budget:
            break
        if steps >= max_steps:
            outcome = "steps"
            break
        if getattr(agent, "exhausted", False):
            outcome = "explored"
            break
        try:
            action = agent.plan()
        except RuntimeError:
            if getattr(agent, "exhausted", False):
                outcome = "explored"
                break
            raise
        if isinstance(action, RegionRequest):
            if explore:  # the robot's map of the box: what its frames showed there
                inside = world.shown_points(action.box)
            else:
                pts = floor.points
                inside = pts[np.all((pts >= action.box.min) & (pts <= action.box.max), axis=1)]
            agent.update(Observation(pose, point_cloud=inside, action_id=action.action_id))
            continue
        elapsed = 0.0
        finished = False
        if isinstance(action, MoveAction):
            # the camera streams frames on the way; the detector firing stops the robot there
            before = 0.0
            for t, at in world.frames(pose, action.viewpoint, frame_every_s):
                world.look(at)
                dets = world.detect(at)
                if dets:
                    elapsed = world.move(pose, action.viewpoint, stop_s=t) - before
                    pose, finished = at, True
                    break
                agent.update(
                    Observation(
                        at,
                        dets,
                        cloud(at),
                        action_id=action.action_id,
                        action_finished=False,
                        elapsed_s=t - before,
                    )
                )
                before = t
            if not finished:
                elapsed = world.move(pose, action.viewpoint) - before
                pose = action.viewpoint
                world.look(pose)
                dets = world.detect(pose)
            path.append(pose.as_list())
        else:
            world.look(pose)
            dets = world.detect(pose)
        agent.update(
            Observation(pose, dets, cloud(pose), action_id=action.action_id, elapsed_s=elapsed)
        )
        steps += 1
    found = agent.found().get("cat")
    ok = found is not None and np.linalg.norm(np.asarray(found.position) - world.target) <= 0.2
    out = {
        "success": bool(ok and agent.elapsed_s <= budget),
        "outcome": outcome if ok or outcome != "found" else "wrong find",
        "spot": world.spot,
        "total_s": float(agent.elapsed_s),
        "length_m": world.length_m,
        "planning_s": float(agent.planning_s),
        # the belief updates' time (the rest of total_s is the robot's motion)
        "update_s": float(getattr(agent, "update_s", 0.0)),
        "area_covered_m2": world.covered_m2,
        "steps": steps,
    }
    return {**out, "poses": path} if poses else out


def summarise(results: list[dict]) -> list[dict]:
    """One row per (area, planner, map, frame period, camera), in the order first met: means
    over its trials."""
    from genmos.bench import hier

    def key(r: dict) -> tuple:
        return (
            r["area_m2"],
            r["planner"],
            r["map"],
            r.get("frame_every_s", 0.0),
            r.get("camera_far", hier.CAMERA.far),
            r.get("camera_fov", hier.CAMERA.fov),
        )

    keys = []
    for r in results:
        if key(r) not in keys:
            keys.append(key(r))
    rows = []
    for k in keys:
        area, planner, map_mode, every, far, fov = k
        rs = [r for r in results if key(r) == k]
        rows.append(
            {
                "area_m2": area,
                "planner": planner,
                "map": map_mode,
                "frame_every_s": every,
                "camera_far": far,
                "camera_fov": fov,
                "trials": len(rs),
                "success_rate": mean(bool(r["success"]) for r in rs),
                **{
                    k: mean(r[k] for r in rs)
                    for k in ("total_s", "length_m", "planning_s", "area_covered_m2", "wall_s")
                },
                **(
                    {"cpu_s": mean(r["cpu_s"] for r in rs)} if all("cpu_s" in r for r in rs) else {}
                ),
                # a trial that did not find the cat counts as the whole budget: a planner that
                # gives up early (frontier, everything explored) is not faster for it
                "total_s_failed_at_budget": mean(
                    r["total_s"] if r["success"] else budget_s(area) for r in rs
                ),
            }
        )
    return rows


def run(
    areas=AREAS,
    planners=PLANNERS,
    map_mode: str = "prior",
    trials: int = 20,
    seed: int = 0,
    *,
    workers: int = 1,
    address: str | None = None,
    max_steps: int = MAX_STEPS,
    progress: bool = False,
    frame_every_s: float = FRAME_EVERY_S,
    camera_far: float | None = None,
    camera_fov: float | None = None,
) -> dict:
    """Every (area, planner) with ``trials`` seeded trials (trial i: seed + i, the same floors
    and cats for every planner) through the executor: the rows, every trial and the run's
    execution facts. ``frame_every_s``: the camera's frames along each move (:func:`search`);
    ``camera_far``, ``camera_fov``: the camera (:func:`floor_camera`; None: the hand camera's)."""
    from genmos.bench.executor import run_trials

    for p in planners:
        if p not in PLANNERS:
            raise ValueError(f"--planner: unknown planner {p!r}; choose from {list(PLANNERS)}")
    check_map(map_mode, planners)
    frame_every_s = check_frame_every(frame_every_s)
    camera = floor_camera(camera_far, camera_fov)
    for a in areas:
        check_area(a)
    jobs = [
        (float(a), p, map_mode, seed + i, max_steps, frame_every_s, camera.far, camera.fov)
        for a in areas
        for p in planners
        for i in range(trials)
    ]
    ran = run_trials(
        run_trial, jobs, workers=workers, address=address, progress=progress and "floor trials"
    )
    results = [o.value for o in ran.finished if o.ok]
    return {
        "rows": summarise(results),
        "per_trial": [
            {
                "area_m2": o.args[0],
                "planner": o.args[1],
                "map": o.args[2],
                "seed": o.args[3],
                "frame_every_s": o.args[5],
                "camera_far": o.args[6],
                "camera_fov": o.args[7],
                **(o.value or {}),
                "error": o.error,
                "meta": o.meta,
            }
            for o in ran.finished
        ],
        "execution": ran.execution(),
    }


# the settings a frontier row must share with a POUCT row to be compared with it
SAME = ("frame_every_s", "camera_far", "camera_fov")


def speed_ratios(rows: list[dict]) -> dict[float, float]:
    """Per area: mean total time of frontier over POUCT (> 1: POUCT is faster), failed trials
    counted at the whole budget."""
    out = {}
    for r in rows:
        if r["planner"] != "pouct":
            continue
        other = [
            f
            for f in rows
            if f["planner"] == "frontier"
            and [f["area_m2"], f["map"]] + [f.get(k) for k in SAME]
            == [r["area_m2"], r["map"]] + [r.get(k) for k in SAME]
        ]
        key = "total_s_failed_at_budget"
        if other and r[key] > 0:
            out[r["area_m2"]] = other[0][key] / r[key]
    return out


def main(args) -> int:
    from rich.console import Console
    from rich.table import Table

    from genmos.bench.executor import finish_bench

    console = Console()
    areas = args.area or list(AREAS)
    planners = args.planner or list(PLANNERS)
    every = getattr(args, "frame_every", None)
    every = FRAME_EVERY_S if every is None else every
    try:
        result = run(
            areas,
            planners,
            args.map,
            args.trials,
            args.seed,
            workers=args.workers,
            address=args.ray,
            progress=True,
            frame_every_s=every,
            camera_far=getattr(args, "camera_far", None),
            camera_fov=getattr(args, "camera_fov", None),
        )
    except ValueError as exc:
        console.print(f"genmos bench floor: {exc}")
        return 2
    frames = f"a frame every {every:g} s of a move" if every > 0 else "one frame per action"
    cam = floor_camera(getattr(args, "camera_far", None), getattr(args, "camera_fov", None))
    t = Table(
        title=f"genmos bench floor: one cat, map {args.map}, {frames}, camera {cam.fov:g} deg "
        f"{cam.near:g}-{cam.far:g} m, budget 600 s x sqrt(area/100)"
    )
    for col in (
        "m^2",
        "planner",
        "frames s",
        "far m",
        "fov",
        "n",
        "success",
        "target",
        "total s",
        "length m",
    ):
        t.add_column(col, justify="left" if col == "planner" else "right")
    t.add_column("plan s", justify="right")
    t.add_column("seen m^2", justify="right")
    t.add_column("wall s", justify="right")
    t.add_column("cpu s", justify="right")
    for r in result["rows"]:
        goal = TARGET_SUCCESS.get(r["area_m2"]) if r["planner"] == "pouct" else None
        t.add_row(
            f"{r['area_m2']:.0f}",
            r["planner"],
            f"{r['frame_every_s']:g}" if r.get("frame_every_s") else "end",
            f"{r['camera_far']:g}",
            f"{r['camera_fov']:g}",
            str(r["trials"]),
            f"{r['success_rate']:.0%}",
            f">= {goal:.0%}" if goal is not None and r["map"] == "prior" else "",
            f"{r['total_s']:.1f}",
            f"{r['length_m']:.1f}",
            f"{r['planning_s']:.1f}",
            f"{r['area_covered_m2']:.1f}",
            f"{r['wall_s']:.1f}",
            f"{r['cpu_s']:.1f}" if "cpu_s" in r else "",
        )
    console.print(t)
    for area, ratio in speed_ratios(result["rows"]).items():
        verdict = "POUCT faster" if ratio > 1 else "POUCT NOT faster"
        console.print(
            f"{area:.0f} m^2: frontier / POUCT mean total time (a miss counts as the budget) = "
            f"{ratio:.2f} ({verdict}; target > 1)"
        )
    return finish_bench(result, args.json, console)
