"""``genmos bench core``: speed of the 3D belief engine.

Scene: a 3.2 m cube with a table, a shelf and a wall given as a point cloud; octrees of 32, 64
and 128 voxels a side over it; a 60 deg camera (near 0.2 m, far 2.0 m) looking across the
furniture. Each figure is the median of repeated runs; a fresh belief is used for every timed
update, so the update includes splitting the untouched octree.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from statistics import median

import numpy as np

from genmos.geometry import Box3D, look_at
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import ViewGraphConfig
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.observation import Detection, DetectorModel, update_beliefs
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.octree_belief import OctreeBelief
from genmos.local3d.prior import occupancy_prior, region_belief, region_mask
from genmos.local3d.view_graph import sample_view_graph
from genmos.local3d.views import build_views, planning_level
from genmos.scene import boxes_points, shelf, table, wall

SIZES = (32, 64, 128)


def scene_points() -> np.ndarray:
    boxes = (
        table(2.0, 1.2, 1.2, 0.8, 0.75)
        + shelf(2.6, 2.6, 0.9, 0.4, 1.8)
        + wall((3.0, 0.0, 0.0), (3.1, 2.0, 2.4))
    )
    return boxes_points(boxes, spacing=0.015)


def _camera_poses(n: int) -> list:
    return [look_at([0.6, 0.8 + 0.15 * i, 1.1], [2.4, 1.6 + 0.1 * i, 0.6]) for i in range(n)]


def _timed(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return median(times) * 1e3


def _moving_poses(n: int, seed: int) -> list:
    """A camera walking and turning around the room: ``n`` poses from one seeded path."""
    rng = np.random.default_rng(seed)
    eyes = rng.uniform([0.3, 0.3, 0.6], [2.9, 2.9, 1.5], (n, 3))
    targets = rng.uniform([0.2, 0.2, 0.0], [3.0, 3.0, 1.2], (n, 3))
    return [
        look_at(e, t) for e, t in zip(eyes, targets, strict=True) if np.linalg.norm(e - t) > 0.3
    ]


def steady_update_ms(size: int, updates: int = 100, repeats: int = 5, seed: int = 0) -> dict:
    """One belief update after ``updates`` earlier ones from a moving camera, against a fresh one.

    A belief that has been updated from many poses holds many more leaves than a fresh one; this
    measures what an update costs then, and how large the belief has grown.
    """
    camera = FrustumCamera(60, 1.0, 0.2, 2.0)
    grid = VoxelGrid((0.0, 0.0, 0.0), 3.2 / size, size)
    occ = OccupancyOctree(grid)
    occ.add_points(scene_points())
    prior = region_belief(region_mask(grid), [occupancy_prior(occ)])
    model = DetectorModel(alpha=1e7, beta=0.1)
    poses = _moving_poses(updates + repeats + 4, seed)
    beliefs = {"book": prior.copy(), "cup": prior.copy()}
    for pose in poses[:updates]:
        update_beliefs(beliefs, camera.visible_volume(pose, grid, occ), [], model)
    steady, fresh = [], []
    for pose in poses[updates : updates + repeats]:
        for store, bs in ((steady, beliefs), (fresh, {"book": prior.copy(), "cup": prior.copy()})):
            t0 = time.perf_counter()
            update_beliefs(bs, camera.visible_volume(pose, grid, occ), [], model)
            store.append(time.perf_counter() - t0)
    return {
        "steady_ms": median(steady) * 1e3,
        "fresh_ms": median(fresh) * 1e3,
        "belief_mb": beliefs["book"].nbytes / 2**20,
        "dense_mb": size**3 * 8 / 2**20,
    }


def resample_ms(size: int, repeats: int = 3, seed: int = 0) -> dict:
    """A view-graph resample at ``size``^3, as the local agent makes one: the graph sampled
    from the belief (``first_ms`` includes inflating the obstacles, once per map change) and
    every view's visible volume at the planning level (``later_ms``: the median of later ones,
    over the unchanged map)."""
    camera = FrustumCamera(60, 1.0, 0.2, 2.0)
    grid = VoxelGrid((0.0, 0.0, 0.0), 3.2 / size, size)
    occ = OccupancyOctree(grid)
    occ.add_points(scene_points())
    mask = region_mask(grid)
    beliefs = [region_belief(mask, [occupancy_prior(occ)])]
    config = ViewGraphConfig(num_nodes=12, height_range=(0.3, 2.2), inflation=0.1)
    rng = np.random.default_rng(seed)
    start = look_at([0.4, 0.4, 1.2], [2.0, 2.0, 0.5])
    level = planning_level(grid)

    def resample() -> float:
        t0 = time.perf_counter()
        graph = sample_view_graph(grid, occ, beliefs, start.position, config, rng, mask)
        build_views(graph, camera, grid, occ, start, level)
        return time.perf_counter() - t0

    first = resample()
    later = [resample() for _ in range(repeats)]
    return {"first_ms": first * 1e3, "later_ms": median(later) * 1e3}


def busy_neighbour_visible_ms(sizes=(16, 32, 64), repeats: int = 25) -> dict:
    """Median visible-volume time per octree size, idle and beside a process spinning one core.

    The neighbour is started and stopped here (a Python busy loop), as a robot's own software
    would keep a core busy beside genmos.
    """
    camera = FrustumCamera(60, 1.0, 0.2, 2.0)
    points = scene_points()
    setups = []
    for m in sizes:
        grid = VoxelGrid((0.0, 0.0, 0.0), 3.2 / m, m)
        occ = OccupancyOctree(grid)
        occ.add_points(points)
        occ.dense(0)
        camera.visible_volume(_camera_poses(1)[0], grid, occ)  # compile / warm up
        setups.append((m, grid, occ))
    poses = _camera_poses(repeats)

    def measure() -> dict:
        out = {}
        for m, grid, occ in setups:
            times = []
            for pose in poses:
                t0 = time.perf_counter()
                camera.visible_volume(pose, grid, occ)
                times.append(time.perf_counter() - t0)
            out[str(m)] = median(times) * 1e3
        return out

    idle = measure()
    neighbour = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.5)
        busy = measure()
    finally:
        neighbour.kill()
        neighbour.wait()
    return {"idle": idle, "busy": busy}


def run(repeats: int = 7, large: bool = False) -> dict:
    camera = FrustumCamera(60, 1.0, 0.2, 2.0)
    points = scene_points()
    model = DetectorModel(alpha=1e7, beta=0.1)
    result: dict = {"belief_update_ms": {}, "visible_volume_ms": {}}
    poses = _camera_poses(repeats)
    for m in SIZES:
        grid = VoxelGrid((0.0, 0.0, 0.0), 3.2 / m, m)
        occ = OccupancyOctree(grid)
        occ.add_points(points)
        occ.dense(0)  # the occupancy grid is built once per map, not per frame
        prior = region_belief(region_mask(grid), [occupancy_prior(occ)])
        camera.visible_volume(poses[0], grid, occ)  # compile / warm up the kernel
        vv = []
        for pose in poses:
            t0 = time.perf_counter()
            camera.visible_volume(pose, grid, occ)
            vv.append(time.perf_counter() - t0)
        result["visible_volume_ms"][str(m)] = median(vv) * 1e3
        det = Detection("book", Box3D([2.0, 1.2, 0.82], [0.14, 0.08, 0.10]))
        times = []
        for i in range(repeats):
            beliefs = {"book": prior.copy(), "cup": prior.copy()}
            t0 = time.perf_counter()
            volume = camera.visible_volume(poses[i], grid, occ)
            update_beliefs(beliefs, volume, [det], model)
            times.append(time.perf_counter() - t0)
        result["belief_update_ms"][str(m)] = median(times) * 1e3

    xyz = np.stack(np.meshgrid(*[np.arange(64)] * 3, indexing="ij"), -1).reshape(-1, 3)
    values = np.random.default_rng(0).random(len(xyz)) + 0.5
    result["octree_full_insert_64_ms"] = _timed(
        lambda: OctreeBelief(64).set_values(0, xyz, values), repeats
    )

    belief = prior  # the 128^3 occupancy prior, after the loop
    rng = np.random.default_rng(0)
    n = 1_000_000
    belief.sample(rng, 1000)
    result["sample_batch_per_s"] = n / (_timed(lambda: belief.sample(rng, n), 5) / 1e3)
    k = 20000
    result["sample_single_us"] = (
        _timed(lambda: [belief.sample_one(rng) for _ in range(k)], 5) / k * 1e3
    )
    result["untouched_256_mb"] = OctreeBelief(256).nbytes / 2**20
    result["steady_update"] = {str(m): steady_update_ms(m) for m in SIZES}
    result["busy_neighbour_visible_ms"] = busy_neighbour_visible_ms()
    if large:  # minutes: 100 updates and the view graph at 256^3
        result["steady_update"]["256"] = steady_update_ms(256, repeats=3)
        result["resample"] = {str(m): resample_ms(m) for m in (*SIZES, 256)}
    return result


def print_table(result: dict, console) -> None:
    from rich.table import Table

    t = Table(title="genmos bench core (medians)")
    t.add_column("measure")
    for m in SIZES:
        t.add_column(f"{m}^3", justify="right")
    t.add_column("target", justify="right")
    t.add_row(
        "belief update (visible volume + 2 targets), ms",
        *[f"{result['belief_update_ms'][str(m)]:.1f}" for m in SIZES],
        "5 / 30 / 250",
    )
    t.add_row(
        "visible volume (occlusion-aware), ms",
        *[f"{result['visible_volume_ms'][str(m)]:.1f}" for m in SIZES],
        "",
    )
    t.add_row(
        "update after 100 updates, ms",
        *[f"{result['steady_update'][str(m)]['steady_ms']:.1f}" for m in SIZES],
        "<= 1.2x fresh",
    )
    t.add_row(
        "  the same on a fresh belief, ms",
        *[f"{result['steady_update'][str(m)]['fresh_ms']:.1f}" for m in SIZES],
        "",
    )
    t.add_row(
        "belief after 100 updates, MB (dense float64)",
        *[
            f"{result['steady_update'][str(m)]['belief_mb']:.2f} "
            f"({result['steady_update'][str(m)]['dense_mb']:.2f})"
            for m in SIZES
        ],
        "<= dense",
    )
    console.print(t)
    b = Table(title="visible volume beside a busy process (medians, ms)")
    b.add_column("octree")
    b.add_column("idle", justify="right")
    b.add_column("busy neighbour", justify="right")
    b.add_column("ratio", justify="right")
    b.add_column("target", justify="right")
    busy = result["busy_neighbour_visible_ms"]
    for m, idle_ms in busy["idle"].items():
        b.add_row(
            f"{m}^3",
            f"{idle_ms:.2f}",
            f"{busy['busy'][m]:.2f}",
            f"{busy['busy'][m] / idle_ms:.2f}x",
            "<= 2x",
        )
    console.print(b)
    s = Table()
    s.add_column("measure")
    s.add_column("value", justify="right")
    s.add_column("target", justify="right")
    s.add_row("full 64^3 insert, ms", f"{result['octree_full_insert_64_ms']:.1f}", "<= 50")
    s.add_row("batched samples / s", f"{result['sample_batch_per_s']:,.0f}", ">= 1,000,000")
    s.add_row("single sample, us", f"{result['sample_single_us']:.2f}", "<= 10")
    s.add_row("untouched 256^3 belief, MB", f"{result['untouched_256_mb']:.6f}", "< 10")
    if "resample" in result:  # --large
        big = result["steady_update"]["256"]
        s.add_row("256^3 update after 100 updates, ms", f"{big['steady_ms']:.0f}", "<= 1000")
        s.add_row("  the same on a fresh belief, ms", f"{big['fresh_ms']:.0f}", "")
        s.add_row(
            "  belief after 100 updates, MB (dense)",
            f"{big['belief_mb']:.1f} ({big['dense_mb']:.1f})",
            "<= dense",
        )
        for m, r in result["resample"].items():
            s.add_row(
                f"view-graph resample {m}^3, ms: first (later)",
                f"{r['first_ms']:.0f} ({r['later_ms']:.0f})",
                "later <= 1000" if m == "256" else "",
            )
    console.print(s)


def main(args) -> int:
    from rich.console import Console

    console = Console()
    with console.status("measuring the belief engine..."):
        result = run(repeats=args.repeats, large=getattr(args, "large", False))
    print_table(result, console)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
        console.print(f"wrote {args.json}")
    return 0
