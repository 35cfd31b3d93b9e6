"""``genmos bench paper``: the paper's Table I, reproduced in the simulated room.

Every setting runs the same seeded trials (trial i uses world seed ``seed + i`` in every
setting, so settings are compared on the same target placements and start poses). A trial ends
when both targets are found, after 100 steps, or when its 180 s budget of total system time is
spent: measured planning and belief-update wall time plus simulated robot motion time.

A setting with detector noise (:class:`~genmos.sim.noise.DetectorNoise`: the row
``occupancy-32-pouct-noisy``, or any row with ``--false-positive-rate``, ``--miss-rate``,
``--box-jitter`` or ``--pose-noise``) sees through a detector that also sees targets where
there are none (a false detection on a random surface in view, with a random target's label),
misses ``miss_rate`` of the visible targets (the truthful one misses 5%), puts its boxes off by
the jitter, and lifts them with the camera pose the robot reports (the true one moved by the
pose noise, once per view); its agent's detector model is derived from that detector's
precision and recall (:class:`~genmos.local3d.observation.DetectorModel`). Its generators are
the trial's (seeded by the trial's seed). A trial is a success only if every target is found
within 0.2 m of the truth (:mod:`genmos.judging`); a Find farther off counts as a false find.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace
from statistics import mean, median

import numpy as np

from genmos.agent import Observation
from genmos.bench.room import REGION, TARGET_SIDE, Room, act, make_room, start_pose
from genmos.geometry import Box3D, Pose
from genmos.judging import false_finds, judge_find
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import (
    MAX_MACRO_LOOKS,
    MAX_REVISIT_COST_S,
    LocalSearchConfig,
    PlannerConfig,
    TargetSpec,
    ViewGraphConfig,
)
from genmos.local3d.observation import DetectorModel
from genmos.sim.noise import DetectorNoise, NoiseSampler
from genmos.types import Detection

BUDGET_S = 180.0
MAX_STEPS = 100
CAMERA = FrustumCamera(fov=60.0, aspect=1.0, near=0.2, far=2.0)
TRUTHFUL = DetectorNoise(miss_rate=0.05)  # the room's detector of the clean rows
# the noisy row (#18): 2% false positives a frame, 15% misses, 3 cm box jitter, 2 cm / 2 deg
NOISY = DetectorNoise(
    false_positive_rate=0.02, miss_rate=0.15, box_jitter_m=0.03, pose_noise=(0.02, 2.0)
)
FALSE_CANDIDATES = 32  # surface points tried for a false detection's place


@dataclass(frozen=True)
class Setting:
    name: str
    prior: str
    octree_size: int
    planner: str
    paper: tuple[float, float, float, float] | None = None  # length m, planning s, total s, success
    num_sims: int = 2000
    max_depth: int = 12
    noise: DetectorNoise | None = None  # None: the truthful detector (TRUTHFUL)


SETTINGS = [
    Setting("uniform-16-pouct", "uniform", 16, "pouct", (22.13, 24.28, 166.18, 0.50)),
    Setting("occupancy-16-pouct", "occupancy", 16, "pouct", (23.89, 22.66, 159.10, 0.60)),
    Setting("uniform-32-pouct", "uniform", 32, "pouct", (6.42, 10.47, 99.66, 0.90)),
    Setting("occupancy-32-pouct", "occupancy", 32, "pouct", (3.22, 7.42, 64.12, 1.00)),
    Setting("groundtruth-32-pouct", "groundtruth", 32, "pouct", (0.44, 1.97, 17.82, 1.00)),
    Setting("occupancy-32-random", "occupancy", 32, "random", (12.18, 0.19, 167.20, 0.55)),
    Setting("occupancy-32-greedy", "occupancy", 32, "greedy", (3.48, 0.12, 81.80, 0.85)),
    Setting("occupancy-32-pouct-noisy", "occupancy", 32, "pouct", None, noise=NOISY),
]
BY_NAME = {s.name: s for s in SETTINGS}
# search options that are PlannerConfig fields
PLANNER_OPTIONS = (
    "reuse_tree",
    "rollout",
    "look_around",
    "look_around_share",
    "revisit_cost",
    "revisit_by",
    "macro_looks",
    "macro_looks_share",
)


def detector_model(noise: DetectorNoise | None) -> DetectorModel:
    """The paper's alpha and beta for the truthful detector; else derived from the noisy
    detector's precision (on frames that show one target) and recall."""
    if noise is None or noise == TRUTHFUL:
        return DetectorModel(alpha=1e8, beta=0.1)
    return DetectorModel(precision=noise.precision(), recall=noise.recall)


def agent_config(
    setting: Setting,
    targets: dict[str, np.ndarray],
    seed: int,
    noise: DetectorNoise | None = None,
    search: dict | None = None,
) -> LocalSearchConfig:
    """The agent's configuration of a setting; ``search`` (:func:`search_overrides`) sets the
    local search's options under trial (``line_of_sight``, ``belief_looks``, ``cover_peak``,
    the planner's ``reuse_tree``, ``rollout``, ``look_around``, ``look_around_share`` and
    ``revisit_cost``, ``revisit_by``, ``macro_looks`` and ``macro_looks_share``, for the greedy and random
    rows too, whose planners ignore them; ``occupancy_above``, the occupancy prior's
    ``above``, for the rows with that prior)."""
    search = search or {}
    specs = []
    for oid, center in targets.items():
        params = {"position": center.tolist()} if setting.prior == "groundtruth" else {}
        if setting.prior == "occupancy" and "occupancy_above" in search:
            params = {"above": search["occupancy_above"]}
        specs.append(TargetSpec(oid, (TARGET_SIDE,) * 3, setting.prior, params))
    return LocalSearchConfig(
        targets=tuple(specs),
        octree_size=setting.octree_size,
        resolution=3.2 / setting.octree_size,
        origin=(REGION[0][0], REGION[0][1], 0.0),
        region_box=REGION,
        camera=CAMERA,
        detector=detector_model(noise),
        view_graph=ViewGraphConfig(
            num_nodes=12,
            height_range=(0.3, 2.2),
            inflation=0.1,
            resample_threshold=0.6,
            **({"belief_looks": search["belief_looks"]} if "belief_looks" in search else {}),
            **({"cover_peak": search["cover_peak"]} if "cover_peak" in search else {}),
        ),
        **({"line_of_sight": search["line_of_sight"]} if "line_of_sight" in search else {}),
        # 2000 simulations (the reference used 200): our simulations are ~30x cheaper, and
        # more of them steady the choice between similar nodes. Depth 12 (the reference: 8):
        # with time discounting a step is 2 s, and 8 of them did not reach the far side of
        # the room (occupancy-32, 20 trials: depth 8 95% / 39.3 s, depth 12 100% / 40.4 s).
        planner=PlannerConfig(
            kind=setting.planner,
            num_sims=setting.num_sims,
            max_depth=setting.max_depth,
            exploration_const=1000.0,
            **{k: search[k] for k in PLANNER_OPTIONS if k in search},
        ),
        seed=seed,
    )


class NoisyDetector:
    """The room's detector through :class:`DetectorNoise` (see the module docstring)."""

    def __init__(self, room: Room, noise: DetectorNoise, seed: int):
        self.room, self.noise = room, noise
        self.sampler = NoiseSampler(noise, seed)
        self._occupied = room.occupancy.dense(0)  # for line of sight to a false detection

    def observe(self, pose: Pose) -> tuple[Pose, list[Detection]]:
        """(the pose the robot reports, its detections) for a frame taken at the true ``pose``."""
        detections = self.room.detect(pose)
        if self.sampler.false_positive():
            false = self._false_detection(pose)
            if false is not None:
                detections.append(false)
        reported = self.sampler.reported_pose(pose)
        return reported, [
            Detection(d.object_id, self.sampler.jitter(self.sampler.relift(d.box, pose, reported)))
            for d in detections
        ]

    def _false_detection(self, pose: Pose) -> Detection | None:
        """A target-sized box on a random surface point in view, with a random target's label."""
        room, point = self.room, None
        for _ in range(4):  # a few batches of the room's points: the first seen one in view
            batch = room.points[self.sampler.choice(len(room.points), 16 * FALSE_CANDIDATES)]
            tried = batch[room.camera.in_frustum(pose, batch)][:FALSE_CANDIDATES]
            if len(tried) == 0:
                continue
            seen = room.camera.sees(pose, room.grid, self._occupied, tried, surface=True)
            if seen.any():
                point = tried[int(np.argmax(seen))]
                break
        if point is None:
            return None
        toward = pose.position - point
        centre = point + toward / max(np.linalg.norm(toward), 1e-9) * TARGET_SIDE / 2
        ids = sorted(room.targets)
        label = ids[self.sampler.choice(len(ids))]
        return Detection(label, Box3D(centre, [TARGET_SIDE] * 3))


def run_trial(
    setting: Setting,
    seed: int,
    placement: str = "resting",
    max_steps: int = MAX_STEPS,
    noise: DetectorNoise | None = None,
    search: dict | None = None,
) -> dict:
    """One seeded search; returns its figures (success, length, planning, total, steps).

    ``noise`` replaces the setting's detector noise; ``search`` sets local search options
    (:func:`agent_config`). A pure function of its arguments but for
    wall time: ``planning_s`` and ``total_s`` are measured, and a trial near its time budget
    may stop a step earlier or later."""
    noise = noise if noise is not None else setting.noise
    if noise == TRUTHFUL:
        noise = None
    room = make_room(
        seed,
        CAMERA,
        placement=placement,
        miss_rate=TRUTHFUL.miss_rate if noise is None else noise.miss_rate,
    )
    if noise is None:
        observe = lambda pose: (pose, room.detect(pose))  # noqa: E731
    else:
        observe = NoisyDetector(room, noise, seed).observe
    pose = start_pose(seed, room)
    reported, detections = observe(pose)
    agent = LocalSearchAgent(
        agent_config(setting, room.targets, seed, noise, search), room.points, reported
    )
    agent.update(Observation(reported, detections))
    steps, sims = 0, []
    while steps < max_steps and not agent.done and agent.elapsed_s < BUDGET_S:
        action = agent.plan()
        pose = act(agent, pose, action, observe)
        steps += 1
        if "num_sims" in agent.last_stats and agent.last_stats.get("planning_time", 0) > 0:
            sims.append(agent.last_stats["num_sims"] / agent.last_stats["planning_time"])
    found_ok = all(
        judge_find(f.position, room.targets[oid]) == "found" for oid, f in agent.found().items()
    )
    return {
        "success": bool(agent.done and found_ok and agent.elapsed_s <= BUDGET_S),
        "false_finds": len(false_finds(agent.found(), room.targets)),
        "length_m": agent.path_length,
        "planning_s": agent.planning_s,
        "total_s": agent.elapsed_s,
        "steps": steps,
        "found": len(agent.found()),
        "sims_per_s": sims,
    }


def add_noise_arguments(parser) -> None:
    """``genmos bench paper``'s detector-noise options (they replace every row's own)."""
    from genmos.sim.noise import parse_pose_noise

    def rate(name):
        def parse(text):
            try:
                v = float(text)
            except ValueError:
                v = float("nan")
            if not 0 <= v <= 1:
                raise argparse.ArgumentTypeError(
                    f"{name}: expected a probability from 0 to 1, got {text!r}"
                )
            return v

        return parse

    def centimetres(text):
        try:
            v = float(text)
        except ValueError:
            v = float("nan")
        if not v >= 0 or v == float("inf"):
            raise argparse.ArgumentTypeError(f"--box-jitter: expected cm >= 0, got {text!r}")
        return v / 100.0

    def pose(text):
        try:
            return parse_pose_noise(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    group = parser.add_argument_group("detector noise (paper; replaces each row's own)")
    group.add_argument(
        "--false-positive-rate", type=rate("--false-positive-rate"), metavar="P",
        help="chance per frame of one false detection (the noisy row: 0.02)",
    )  # fmt: skip
    group.add_argument(
        "--miss-rate", type=rate("--miss-rate"), metavar="P",
        help="chance a visible target is missed (truthful: 0.05; the noisy row: 0.15)",
    )  # fmt: skip
    group.add_argument(
        "--box-jitter", type=centimetres, metavar="CM",
        help="standard deviation per axis of a box centre's error, cm (the noisy row: 3)",
    )  # fmt: skip
    group.add_argument(
        "--pose-noise", type=pose, metavar="CM,DEG",
        help="camera pose error: standard deviations of position (cm per axis) and "
        "rotation (degrees), e.g. 2,2 (the noisy row)",
    )  # fmt: skip


def add_search_arguments(parser) -> None:
    """``genmos bench paper``'s local search options under trial (#18; off unless given)."""

    def integer(flag: str, lo: int, hi: int):
        """An argparse type for ``--flag``: an integer from ``lo`` to ``hi``."""

        def parse(text):
            try:
                v = int(text)
            except ValueError:
                v = lo - 1
            if not lo <= v <= hi:
                raise argparse.ArgumentTypeError(f"{flag}: expected {lo} to {hi}, got {text!r}")
            return v

        return parse

    def number(flag: str, lo: float, hi: float, what: str):
        """An argparse type for ``--flag``: ``what`` (a float) from ``lo`` to ``hi``; NaN and
        text are refused as out of range."""

        def parse(text):
            try:
                v = float(text)
            except ValueError:
                v = float("nan")
            if not lo <= v <= hi:
                raise argparse.ArgumentTypeError(
                    f"{flag}: expected {what} from {lo:g} to {hi:g}, got {text!r}"
                )
            return v

        return parse

    def view_graph_count(flag: str, field: str):
        """:func:`integer` within ``view_graph.field``'s bounds (read from
        :class:`ViewGraphConfig`, where they are defined)."""
        bounds = ViewGraphConfig.model_fields[field].metadata
        lo = next(m.ge for m in bounds if hasattr(m, "ge"))
        hi = next(m.le for m in bounds if hasattr(m, "le"))
        return integer(flag, lo, hi)

    from genmos.plugins.builtin import MAX_ABOVE  # the prior's bound, where it is defined

    voxels = integer("--occupancy-above", 0, MAX_ABOVE)

    group = parser.add_argument_group("local search options (paper; every row)")
    group.add_argument(
        "--line-of-sight", choices=["centre", "subrays"],
        help="the belief update's line of sight (search.line_of_sight; default centre)",
    )  # fmt: skip
    group.add_argument(
        "--belief-looks", type=view_graph_count("--belief-looks", "belief_looks"), metavar="M",
        help="views per node aimed at the belief (search.view_graph.belief_looks; default 0)",
    )  # fmt: skip
    group.add_argument(
        "--cover-peak", type=view_graph_count("--cover-peak", "cover_peak"), metavar="N",
        help="nodes added to each sampled view graph to see the belief peak no view sees "
        "(search.view_graph.cover_peak)",
    )  # fmt: skip
    group.add_argument(
        "--reuse-tree", action="store_true", default=None,
        help="POUCT keeps its tree between steps (search.planner.reuse_tree; default off)",
    )  # fmt: skip
    group.add_argument(
        "--occupancy-above", type=voxels, metavar="N",
        help="the occupancy rows' prior counts the N voxels over each occupied one as occupied "
        "(prior param above; default 0, the paper's)",
    )  # fmt: skip
    bounds = PlannerConfig.model_fields["look_around"].metadata
    group.add_argument(
        "--look-around", metavar="K",
        type=integer(
            "--look-around",
            next(m.ge for m in bounds if hasattr(m, "ge")),
            next(m.le for m in bounds if hasattr(m, "le")),
        ),
        help="looks the POUCT planner chains at a node, a turn in place taking the next "
        "(search.planner.look_around; default 1)",
    )  # fmt: skip

    group.add_argument(
        "--look-around-share", type=number("--look-around-share", 0.0, 1.0, "a share"), metavar="S",
        help="with --look-around, a chained look is kept only if it sees S of what the node's "
        "first look sees (search.planner.look_around_share; default 0)",
    )  # fmt: skip

    group.add_argument(
        "--revisit-cost", type=number("--revisit-cost", 0.0, MAX_REVISIT_COST_S, "seconds"), metavar="S",
        help="seconds a POUCT Move back to a node the robot has been at costs more than its "
        "travel (search.planner.revisit_cost; default 0, no memory)",
    )  # fmt: skip
    group.add_argument(
        "--revisit-by", choices=["node", "view"],
        help="what --revisit-cost charges: a Move back to a visited node, or any action "
        "landing on a view already taken (search.planner.revisit_by; default node)",
    )  # fmt: skip
    group.add_argument(
        "--macro-looks", type=integer("--macro-looks", 1, MAX_MACRO_LOOKS), metavar="K",
        help="looks a POUCT Move to another node takes there as one action, the next while "
        "nothing is detected (search.planner.macro_looks; default 1)",
    )  # fmt: skip
    group.add_argument(
        "--macro-looks-share", type=number("--macro-looks-share", 0.0, 1.0, "a share"), metavar="S",
        help="with --macro-looks, a Move's next look is kept only if it sees S of what the "
        "node's first look sees (search.planner.macro_looks_share; default 0)",
    )  # fmt: skip
    group.add_argument(
        "--rollout", choices=["state", "observed"],
        help="POUCT's rollout (search.planner.rollout; default state)",
    )  # fmt: skip


def search_overrides(args) -> dict:
    """The local search options given on the command line (:func:`agent_config`'s ``search``)."""
    fields = {
        "line_of_sight": getattr(args, "line_of_sight", None),
        "belief_looks": getattr(args, "belief_looks", None),
        "cover_peak": getattr(args, "cover_peak", None),
        "reuse_tree": getattr(args, "reuse_tree", None),
        "rollout": getattr(args, "rollout", None),
        "occupancy_above": getattr(args, "occupancy_above", None),
        "look_around": getattr(args, "look_around", None),
        "look_around_share": getattr(args, "look_around_share", None),
        "revisit_cost": getattr(args, "revisit_cost", None),
        "revisit_by": getattr(args, "revisit_by", None),
        "macro_looks": getattr(args, "macro_looks", None),
        "macro_looks_share": getattr(args, "macro_looks_share", None),
    }
    return {k: v for k, v in fields.items() if v is not None}


def noise_overrides(args) -> dict:
    """The noise options given on the command line, as DetectorNoise fields."""
    fields = {
        "false_positive_rate": getattr(args, "false_positive_rate", None),
        "miss_rate": getattr(args, "miss_rate", None),
        "box_jitter_m": getattr(args, "box_jitter", None),
        "pose_noise": getattr(args, "pose_noise", None),
    }
    return {k: v for k, v in fields.items() if v is not None}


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
    noise: dict | None = None,
    search: dict | None = None,
) -> dict:
    """Every setting's ``trials`` trials through the executor; the table's rows, the trials
    (their figures and where they ran) and the run's execution facts (trials at once).
    ``noise``: DetectorNoise fields that replace those of every row's detector; ``search``:
    local search options of every row (:func:`agent_config`)."""
    from genmos.bench.executor import run_trials

    names = only or [s.name for s in SETTINGS]
    unknown = [n for n in names if n not in BY_NAME]
    if unknown:
        raise SystemExit(f"--only: unknown setting(s) {unknown}; choose from {list(BY_NAME)}")

    def noise_of(setting: Setting) -> DetectorNoise | None:
        if not noise:
            return setting.noise
        return replace(setting.noise or TRUTHFUL, **noise)

    jobs = [
        (BY_NAME[n], seed + i, placement, max_steps, noise_of(BY_NAME[n]), search or None)
        for n in names
        for i in range(trials)
    ]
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
                "false_finds": sum(r["false_finds"] for r in results),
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
    t.add_column("false finds", justify="right")
    for row in result["rows"]:
        p = BY_NAME[row["setting"]].paper

        def cell(value: str, k: int, fmt: str, p=p) -> str:
            return value if p is None else f"{value} | {format(p[k], fmt)}"

        t.add_row(
            row["setting"],
            cell(f"{row['length_m']:.2f}", 0, ".2f"),
            cell(f"{row['planning_s']:.2f}", 1, ".2f"),
            cell(f"{row['total_s']:.2f}", 2, ".2f"),
            cell(f"{row['success_rate']:.0%}", 3, ".0%"),
            str(row["false_finds"]),
        )
    console.print(t)
    console.print("the paper has no noisy row; a false find is never a success")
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
        noise=noise_overrides(args),
        search=search_overrides(args),
    )
    print_table(result, console)
    console.print(f"target placement: {args.placement}")
    return finish_bench(result, args.json, console)
