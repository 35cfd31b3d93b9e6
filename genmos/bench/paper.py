"""``genmos bench paper``: the paper's Table I, reproduced in the simulated room.

Every setting runs the same seeded trials (trial i uses world seed ``seed + i`` in every
setting, so settings are compared on the same target placements and start poses). A trial ends
when both targets are found, after 100 steps, or when its 180 s budget of total system time is
spent: measured planning and belief-update wall time plus simulated robot motion time.
"""

from __future__ import annotations

from dataclasses import dataclass
from statistics import mean, median

import numpy as np

from genmos.agent import Observation
from genmos.bench.room import REGION, TARGET_SIDE, act, make_room, start_pose
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import LocalSearchConfig, PlannerConfig, TargetSpec, ViewGraphConfig
from genmos.local3d.observation import DetectorModel

BUDGET_S = 180.0
MAX_STEPS = 100
CAMERA = FrustumCamera(fov=60.0, aspect=1.0, near=0.2, far=2.0)


@dataclass(frozen=True)
class Setting:
    name: str
    prior: str
    octree_size: int
    planner: str
    paper: tuple[float, float, float, float] | None = None  # length m, planning s, total s, success
    num_sims: int = 2000
    max_depth: int = 12


SETTINGS = [
    Setting("uniform-16-pouct", "uniform", 16, "pouct", (22.13, 24.28, 166.18, 0.50)),
    Setting("occupancy-16-pouct", "occupancy", 16, "pouct", (23.89, 22.66, 159.10, 0.60)),
    Setting("uniform-32-pouct", "uniform", 32, "pouct", (6.42, 10.47, 99.66, 0.90)),
    Setting("occupancy-32-pouct", "occupancy", 32, "pouct", (3.22, 7.42, 64.12, 1.00)),
    Setting("groundtruth-32-pouct", "groundtruth", 32, "pouct", (0.44, 1.97, 17.82, 1.00)),
    Setting("occupancy-32-random", "occupancy", 32, "random", (12.18, 0.19, 167.20, 0.55)),
    Setting("occupancy-32-greedy", "occupancy", 32, "greedy", (3.48, 0.12, 81.80, 0.85)),
]
BY_NAME = {s.name: s for s in SETTINGS}


def agent_config(setting: Setting, targets: dict[str, np.ndarray], seed: int) -> LocalSearchConfig:
    specs = []
    for oid, center in targets.items():
        params = {"position": center.tolist()} if setting.prior == "groundtruth" else {}
        specs.append(TargetSpec(oid, (TARGET_SIDE,) * 3, setting.prior, params))
    return LocalSearchConfig(
        targets=tuple(specs),
        octree_size=setting.octree_size,
        resolution=3.2 / setting.octree_size,
        origin=(REGION[0][0], REGION[0][1], 0.0),
        region_box=REGION,
        camera=CAMERA,
        detector=DetectorModel(alpha=1e8, beta=0.1),
        view_graph=ViewGraphConfig(
            num_nodes=12, height_range=(0.3, 2.2), inflation=0.1, resample_threshold=0.6
        ),
        # 2000 simulations (the reference used 200): our simulations are ~30x cheaper, and
        # more of them steady the choice between similar nodes. Depth 12 (the reference: 8):
        # with time discounting a step is 2 s, and 8 of them did not reach the far side of
        # the room (occupancy-32, 20 trials: depth 8 95% / 39.3 s, depth 12 100% / 40.4 s).
        planner=PlannerConfig(
            kind=setting.planner,
            num_sims=setting.num_sims,
            max_depth=setting.max_depth,
            exploration_const=1000.0,
        ),
        seed=seed,
    )


def run_trial(
    setting: Setting, seed: int, placement: str = "resting", max_steps: int = MAX_STEPS
) -> dict:
    """One seeded search; returns its figures (success, length, planning, total, steps).

    A pure function of its arguments but for wall time: ``planning_s`` and ``total_s`` are
    measured, and a trial near its time budget may stop a step earlier or later."""
    room = make_room(seed, CAMERA, placement=placement)
    pose = start_pose(seed, room)
    agent = LocalSearchAgent(agent_config(setting, room.targets, seed), room.points, pose)
    agent.update(Observation(pose, room.detect(pose)))
    steps, sims = 0, []
    while steps < max_steps and not agent.done and agent.elapsed_s < BUDGET_S:
        action = agent.plan()
        pose = act(agent, pose, action, room.detect)
        steps += 1
        if "num_sims" in agent.last_stats and agent.last_stats.get("planning_time", 0) > 0:
            sims.append(agent.last_stats["num_sims"] / agent.last_stats["planning_time"])
    found_ok = all(
        np.linalg.norm(np.asarray(f.position) - room.targets[oid]) <= 0.2
        for oid, f in agent.found().items()
    )
    return {
        "success": bool(agent.done and found_ok and agent.elapsed_s <= BUDGET_S),
        "length_m": agent.path_length,
        "planning_s": agent.planning_s,
        "total_s": agent.elapsed_s,
        "steps": steps,
        "found": len(agent.found()),
        "sims_per_s": sims,
    }


def run(
    trials: int = 20,
    seed: int = 0,
    only: list[str] | None = None,
    placement: str = "resting",
    *,
    workers: int = 1,
    address: str | None = None,
    max_steps: int = MAX_STEPS,
    progress: bool = False,
) -> dict:
    """Every setting's ``trials`` trials through the executor; the table's rows, the trials
    (their figures and where they ran) and the run's execution facts (trials at once)."""
    from genmos.bench.executor import run_trials

    names = only or [s.name for s in SETTINGS]
    unknown = [n for n in names if n not in BY_NAME]
    if unknown:
        raise SystemExit(f"--only: unknown setting(s) {unknown}; choose from {list(BY_NAME)}")
    jobs = [(BY_NAME[n], seed + i, placement, max_steps) for n in names for i in range(trials)]
    ran = run_trials(
        run_trial, jobs, workers=workers, address=address, progress=progress and "paper trials"
    )
    rows, all_sims, per_trial = [], [], []
    for name in names:
        setting = BY_NAME[name]
        outcomes = [o for o in ran.finished if o.args[0].name == name]
        results = [o.value for o in outcomes if o.ok]
        per_trial += [
            {
                "setting": name,
                "seed": o.args[1],
                **(o.value or {}),
                "error": o.error,
                "meta": o.meta,
            }
            for o in outcomes
        ]
        if not results:
            continue
        if setting.planner == "pouct":
            all_sims += [s for r in results for s in r["sims_per_s"]]
        rows.append(
            {
                "setting": name,
                "prior": setting.prior,
                "octree_size": setting.octree_size,
                "planner": setting.planner,
                "trials": len(results),
                "success_rate": mean(r["success"] for r in results),
                "length_m": mean(r["length_m"] for r in results),
                "planning_s": mean(r["planning_s"] for r in results),
                "total_s": mean(r["total_s"] for r in results),
            }
        )
    return {
        "rows": rows,
        "pouct_sims_per_s": median(all_sims) if all_sims else None,
        "execution": ran.execution(),
        "per_trial": per_trial,
    }


def print_table(result: dict, console) -> None:
    from rich.table import Table

    t = Table(title="genmos bench paper: Table I (ours | paper)")
    for col in ("setting", "length m", "planning s", "total s", "success"):
        t.add_column(col, justify="right" if col != "setting" else "left")
    for row in result["rows"]:
        p = BY_NAME[row["setting"]].paper
        t.add_row(
            row["setting"],
            f"{row['length_m']:.2f} | {p[0]:.2f}",
            f"{row['planning_s']:.2f} | {p[1]:.2f}",
            f"{row['total_s']:.2f} | {p[2]:.2f}",
            f"{row['success_rate']:.0%} | {p[3]:.0%}",
        )
    console.print(t)
    if result["pouct_sims_per_s"]:
        console.print(
            f"POUCT simulations per second (median over planning calls): {result['pouct_sims_per_s']:,.0f}"
        )


def main(args) -> int:
    from rich.console import Console

    from genmos.bench.executor import finish_bench

    console = Console()
    result = run(
        args.trials,
        args.seed,
        args.only,
        placement=args.placement,
        workers=args.workers,
        address=args.ray,
        progress=True,
    )
    print_table(result, console)
    console.print(f"target placement: {args.placement}")
    return finish_bench(result, args.json, console)
