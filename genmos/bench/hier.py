"""``genmos bench hier``: hierarchical search for one target in a 5 m x 5 m x 1.5 m lobby.

The lobby is the simulation's lobby layout (``genmos/sim/worlds/lobby.yaml``: walls, a couch,
two tables, a tall chair, a shelf) given as box point clouds, floor included; no pybullet here.
One target, a 0.1 m cube, is put at one of 10 plausible spots (the scenario's 8 plus two),
chosen by the trial's seed; the search's prior is the support prior (the cat rests on a surface,
:func:`genmos.local3d.prior.support_prior`), uniform over where it may rest. The camera is Spot's hand camera (53 deg, aspect 0.7, 0.2-1.5 m,
local views at 0.3-1.2 m). The detector is truthful (centre in frustum and in line of sight on a
0.05 m map of the true boxes) and misses 5% of the time. Budget: 180 s of total system time
(planning + belief updates + simulated motion at 1.0 m/s and 0.87 rad/s).
"""

from __future__ import annotations

from dataclasses import dataclass
from statistics import mean

import numpy as np

from genmos.agent import Observation, RegionRequest
from genmos.bench.room import act
from genmos.geometry import Box3D, yaw_pitch_pose
from genmos.global2d.config import HandbackLook, HierarchicalConfig
from genmos.global2d.hierarchy import HierarchicalSearch
from genmos.judging import judge_find
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import (
    DEFAULT_HEADINGS,
    LocalSearchConfig,
    PlannerConfig,
    TargetSpec,
    ViewGraphConfig,
)
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.observation import Detection, DetectorModel
from genmos.local3d.occupancy import OccupancyOctree
from genmos.scene import boxes_points

BUDGET_S = 180.0
MAX_STEPS = 200
SIDE = 0.1
CAMERA = FrustumCamera(fov=53.0, aspect=0.7, near=0.2, far=1.5)
AREA = ((0.0, 0.0, 0.0), (5.0, 5.0, 1.5))
# Views per node aimed where the belief in line of sight is (search.view_graph.belief_looks),
# besides the fixed 40, in the lobby trials' local searches. 0: two looks found more on the
# development seeds but fewer on seeds nobody tuned on (README, bench hier), so none.
BELIEF_LOOKS = 0
# Before a local search hands back, one frame at its box's raised surfaces (the small table's
# top; HierarchicalConfig.handback_look) in the lobby trials; None: none.
HANDBACK_LOOK: HandbackLook | None = None
# Fixed view headings per node (search.view_graph.headings) in the lobby trials' local searches.
# 8: 16 frame the small table's cat from more nodes and found more on the development seeds,
# but fewer on seeds nobody tuned on (README, bench hier), so today's 8.
VIEW_HEADINGS = 8
# A Stay may first take the robot this far (m) along the floor into a box of more mass
# (HierarchicalConfig.stay_reach) in the lobby trials; None: the box holds the robot. 2 m with
# the seen weight below found more on the development seeds and was faster on seeds nobody
# tuned on, but found fewer there (it loses the cat behind the couch: README, bench hier), so
# today's None.
STAY_REACH: float | None = None
# A Stay's box placed by the mass with cells already in a frame's field of view counting this
# share less (HierarchicalConfig.stay_seen_weight) in the lobby trials; None: no discount.
STAY_SEEN_WEIGHT: float | None = None
EXTRA_SPOTS = (("on the couch seat", (1.4, 3.85, 0.45)), ("under the small table", (3.9, 0.9, 0.0)))


def lobby_boxes() -> list:
    from genmos.sim.worldfile import get_scenario

    s = get_scenario("lobby")
    t, h = s.wall_thickness, s.wall_height
    boxes = [b for f in s.furniture for b in f.boxes]
    boxes += [((-t, -t, -0.05), (5 + t, 5 + t, 0.0))]  # floor
    boxes += [
        ((-t, -t, 0), (5 + t, 0, h)),
        ((-t, 5, 0), (5 + t, 5 + t, h)),
        ((-t, 0, 0), (0, 5, h)),
        ((5, 0, 0), (5 + t, 5, h)),
    ]
    return boxes


def spots() -> list[tuple[str, np.ndarray]]:
    from genmos.sim.worldfile import get_scenario

    out = [(s.name, np.asarray(s.position, float)) for s in get_scenario("lobby").spots]
    out += [(name, np.asarray(p, float)) for name, p in EXTRA_SPOTS]
    return out


@dataclass
class Lobby:
    points: np.ndarray
    target: np.ndarray
    spot: str
    rng: np.random.Generator

    def __post_init__(self):
        self.grid = VoxelGrid((-0.2, -0.2, -0.1), 0.05, 128)
        self.occupancy = OccupancyOctree(self.grid)
        self.occupancy.add_points(self.points)

    def detect(self, pose) -> list[Detection]:
        if (
            CAMERA.sees(pose, self.grid, self.occupancy, self.target[None])[0]
            and self.rng.random() >= 0.05
        ):
            return [Detection("cat", Box3D(self.target, [SIDE] * 3))]
        return []


def make_lobby(seed: int) -> Lobby:
    rng = np.random.default_rng(seed)
    options = spots()
    name, bottom = options[int(rng.integers(len(options)))]
    return Lobby(
        boxes_points(lobby_boxes(), 0.03),
        bottom + [0, 0, SIDE / 2 + 1e-3],
        name,
        np.random.default_rng(seed + 3),
    )


def config(
    seed: int,
    belief_looks: int = 0,
    handback_look: HandbackLook | None = None,
    headings: int = DEFAULT_HEADINGS,
    stay_reach: float | None = None,
    stay_seen_weight: float | None = None,
) -> HierarchicalConfig:
    """The lobby search's configuration; ``belief_looks`` and ``headings``: its local searches'
    ``view_graph.belief_looks`` and ``view_graph.headings``, ``handback_look``: its
    ``handback_look``, ``stay_reach`` and ``stay_seen_weight``: its own (the lobby trials take
    :data:`BELIEF_LOOKS`, :data:`VIEW_HEADINGS`, :data:`HANDBACK_LOOK`, :data:`STAY_REACH` and
    :data:`STAY_SEEN_WEIGHT`; the benches that borrow this configuration, floor and global,
    keep the defaults, 0, 8 and None, until measured there)."""
    local = LocalSearchConfig(
        targets=(),
        octree_size=32,
        resolution=0.1,
        camera=CAMERA,
        detector=DetectorModel(alpha=1e8, beta=0.1),
        view_graph=ViewGraphConfig(
            height_range=(0.3, 1.2),
            inflation=0.1,
            belief_looks=belief_looks,
            headings=headings,
        ),
        # 1000 simulations: with 200, bench hier succeeded in 85% of 20 trials (seeds 0-19)
        planner=PlannerConfig(num_sims=1000, max_depth=8, exploration_const=1000.0),
    )
    # the support prior: the cat rests on something (a floor, a seat, a table top, a board)
    return HierarchicalConfig(
        targets=(TargetSpec("cat", (SIDE,) * 3, "support"),),
        area_box=AREA,
        local=local,
        seed=seed,
        handback_look=handback_look,
        stay_reach=stay_reach,
        stay_seen_weight=stay_seen_weight,
    )


def run_trial(seed: int, max_steps: int = MAX_STEPS) -> dict:
    """One seeded lobby search; its figures (success, times, length, area covered)."""
    world = make_lobby(seed)
    pose = yaw_pitch_pose([2.8, 0.45, 1.0], np.radians(90), np.radians(20))
    agent = HierarchicalSearch(
        config(seed, BELIEF_LOOKS, HANDBACK_LOOK, VIEW_HEADINGS, STAY_REACH, STAY_SEEN_WEIGHT),
        world.points,
        pose,
    )
    seen_cells = np.zeros(agent.region.shape, bool)
    agent.update(Observation(pose, world.detect(pose)))
    steps = 0
    while steps < max_steps and not agent.done and agent.elapsed_s < BUDGET_S:
        action = agent.plan()
        if isinstance(action, RegionRequest):
            inside = np.all(
                (world.points >= action.box.min) & (world.points <= action.box.max), axis=1
            )
            agent.update(
                Observation(pose, point_cloud=world.points[inside], action_id=action.action_id)
            )
            continue
        pose = act(agent, pose, action, lambda p: (p, world.detect(p)))
        volume = agent.map_occ.visible_volume(CAMERA, pose)
        seen_cells |= agent.columns.seen_fraction(volume.coords).reshape(agent.region.shape) >= 0.2
        steps += 1
    found = agent.found().get("cat")
    ok = found is not None and judge_find(found.position, world.target) == "found"
    return {
        "success": bool(ok and agent.elapsed_s <= BUDGET_S),
        "spot": world.spot,
        "total_s": agent.elapsed_s,
        "length_m": agent.path_length,
        "planning_s": agent.planning_s,
        "area_covered_m2": float(seen_cells.sum() * agent.region.cell_size**2),
        "local_searches": len(agent.local_visits),
        "handback_looks": agent.handback_looks,
        "reach_moves": agent.reach_moves,
        "steps": steps,
    }


def per_spot(results: list[dict]) -> list[dict]:
    """Per spot (in the order of :func:`spots`): trials, successes and mean total time (s)."""
    order = [name for name, _ in spots()]
    out = []
    for name in order:
        rs = [r for r in results if r["spot"] == name]
        if rs:
            out.append(
                {
                    "spot": name,
                    "trials": len(rs),
                    "successes": sum(bool(r["success"]) for r in rs),
                    "mean_s": mean(r["total_s"] for r in rs),
                }
            )
    return out


def run(
    trials: int = 20,
    seed: int = 0,
    *,
    workers: int = 1,
    address: str | None = None,
    max_steps: int = MAX_STEPS,
    progress: bool = False,
) -> dict:
    """``trials`` seeded lobby searches through the executor; their means, every trial (with
    where it ran) and the run's execution facts (trials at once)."""
    from genmos.bench.executor import run_trials

    jobs = [(seed + i, max_steps) for i in range(trials)]
    ran = run_trials(
        run_trial, jobs, workers=workers, address=address, progress=progress and "lobby trials"
    )
    results = [o.value for o in ran.finished if o.ok]
    means = {
        k: mean(r[k] for r in results) if results else float("nan")
        for k in ("success", "total_s", "length_m", "planning_s", "area_covered_m2")
    }
    return {
        "seeds": [seed, seed + trials - 1],
        "trials": len(results),
        "success_rate": means.pop("success"),
        **means,
        "per_spot": per_spot(results),
        "per_trial": [
            {"seed": o.args[0], **(o.value or {}), "error": o.error, "meta": o.meta}
            for o in ran.finished
        ],
        "execution": ran.execution(),
    }


def main(args) -> int:
    from rich.console import Console
    from rich.table import Table

    from genmos.bench.executor import finish_bench

    console = Console()
    result = run(args.trials, args.seed, workers=args.workers, address=args.ray, progress=True)
    t = Table(title="genmos bench hier: lobby, one target, 180 s budget")
    for col in ("trials", "success", "total s", "length m", "planning s", "area covered m^2"):
        t.add_column(col, justify="right")
    t.add_row(
        str(result["trials"]),
        f"{result['success_rate']:.0%}",
        f"{result['total_s']:.1f}",
        f"{result['length_m']:.1f}",
        f"{result['planning_s']:.1f}",
        f"{result['area_covered_m2']:.1f}",
    )
    console.print(t)
    spots_t = Table(title=f"per spot (seeds {args.seed}-{args.seed + args.trials - 1})")
    for col in ("spot", "trials", "successes", "mean total s"):
        spots_t.add_column(col, justify="left" if col == "spot" else "right")
    for row in result["per_spot"]:
        spots_t.add_row(
            row["spot"], str(row["trials"]), str(row["successes"]), f"{row['mean_s']:.1f}"
        )
    console.print(spots_t)
    return finish_bench(result, args.json, console)
