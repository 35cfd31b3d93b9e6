"""``genmos bench global``: the time of a global (2D) plan as the area grows.

The area is a tiled lobby (:func:`tiled_lobby`): N x N copies of the ``bench hier`` lobby's
room (its furniture and floor), with walls between the rooms that each have a 1 m door in the
middle, and solid walls around the whole. N = 1, 2, 4, 8 give 25, 100, 400 and 1,600 m^2. The
robot starts where ``bench hier`` starts it (in the south-west room); the target (never seen)
is the bench's cat, with the support prior, and Stays are priced out so that every plan is a
global one. The first plan after the first observation is timed (it samples the topological
graph), then ``plans`` more, each after a move to where the planner sent the robot. The
points are sampled every 0.05 m (``bench hier``: 0.03 m), which only the set-up feels.

Beside the plans, the hierarchy's own map of the area (:mod:`genmos.global2d.areamap`: a box of
voxels at the local search's resolution whatever the area, its occupancy in sparse chunks): its
voxel side, its build time from the points and its memory (chunks and dense box), and the
search's construction time and the memory of its belief of record (the 3D beliefs and the
voxel-to-cell tables).
"""

from __future__ import annotations

import json
import time
from statistics import median

import numpy as np

from genmos.geometry import yaw_pitch_pose
from genmos.scene import boxes_points

ROOM = 5.0  # m: the side of one lobby room
DOOR = 1.0  # m: the width of the door in the middle of each wall between two rooms
SIDES = (1, 2, 4, 8)  # rooms per side: 25, 100, 400, 1600 m^2


def _wall(lo, hi, along: int, door: bool) -> list:
    """One wall box (or two, around a door of DOOR m in its middle, along axis ``along``)."""
    if not door:
        return [(tuple(lo), tuple(hi))]
    mid = (lo[along] + hi[along]) / 2
    a_hi, b_lo = list(hi), list(lo)
    a_hi[along], b_lo[along] = mid - DOOR / 2, mid + DOOR / 2
    return [(tuple(lo), tuple(a_hi)), (tuple(b_lo), tuple(hi))]


def tiled_lobby_boxes(n: int) -> list:
    """The boxes of an ``n`` x ``n`` tiled lobby (see the module docstring)."""
    from genmos.sim.worldfile import get_scenario

    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"tiled lobby: n (rooms per side) must be an integer >= 1, got {n!r}")
    s = get_scenario("lobby")
    t, h = s.wall_thickness, s.wall_height
    furniture = [b for f in s.furniture for b in f.boxes]
    side = n * ROOM
    boxes = [((-t, -t, -0.05), (side + t, side + t, 0.0))]  # the floor
    for i in range(n):
        for j in range(n):
            off = np.array([i * ROOM, j * ROOM, 0.0])
            boxes += [(tuple(np.add(lo, off)), tuple(np.add(hi, off))) for lo, hi in furniture]
    for k in range(n + 1):  # walls on the lines x = k * ROOM and y = k * ROOM, room by room
        inner = 0 < k < n
        a, b = (
            (k * ROOM - t, k * ROOM + t) if inner else ((-t, 0.0) if k == 0 else (side, side + t))
        )
        for j in range(n):
            lo, hi = j * ROOM, (j + 1) * ROOM
            boxes += _wall((a, lo, 0.0), (b, hi, h), 1, inner)
            boxes += _wall((lo, a, 0.0), (hi, b, h), 0, inner)
    # the corners the outer walls leave open
    for cx in ((-t, 0.0), (side, side + t)):
        for cy in ((-t, 0.0), (side, side + t)):
            boxes.append(((cx[0], cy[0], 0.0), (cx[1], cy[1], h)))
    return boxes


def tiled_lobby(n: int, spacing: float = 0.03) -> tuple[np.ndarray, tuple]:
    """Points (sampled every ``spacing`` m on the boxes' surfaces) and the area box of an
    ``n`` x ``n`` tiled lobby."""
    points = boxes_points(tiled_lobby_boxes(n), spacing)
    return points, ((0.0, 0.0, 0.0), (n * ROOM, n * ROOM, 1.5))


def time_map(
    points: np.ndarray, area: tuple, local_resolution: float, map_resolution: float
) -> dict:
    """Build time (ms) and memory (MB) of the hierarchy's map of ``points`` over ``area``
    (:mod:`genmos.global2d.areamap`: its box of voxels at the local resolution, or at
    ``map_resolution`` rounded up to the local voxels times a power of two): the chunks from
    the points, then the dense box of occupancy the camera looks through."""
    from genmos.global2d.areamap import AreaMap, map_grid

    t0 = time.perf_counter()
    grid = map_grid(area[0], area[1], map_resolution, local_resolution)
    occ = AreaMap(grid)
    occ.add_points(points)
    occ.dense(0)
    t1 = time.perf_counter()
    return {
        "map_voxel_m": grid.resolution,
        "map_shape": list(grid.shape),
        "map_build_ms": 1000 * (t1 - t0),
        "map_mb": occ.nbytes / 1e6,
        "map_chunks": len(occ.chunks.chunks),
    }


def time_plans(n: int, plans: int = 5, spacing: float = 0.05, seed: int = 0) -> dict:
    """Times (ms) of the first global plan and the next ``plans`` global plans in an ``n`` x
    ``n`` tiled lobby, with the ``bench hier`` configuration (Stays priced out, so that every
    plan is a global one and the robot moves on)."""
    from dataclasses import replace

    from genmos.agent import MoveAction, Observation
    from genmos.bench import hier
    from genmos.global2d.hierarchy import HierarchicalSearch

    points, area = tiled_lobby(n, spacing)
    cfg = replace(hier.config(seed), area_box=area, stay_cost=1e9)
    pose = yaw_pitch_pose([2.8, 0.45, 1.0], np.radians(90), np.radians(20))
    t0 = time.perf_counter()
    agent = HierarchicalSearch(cfg, points, pose)
    build_ms = 1000 * (time.perf_counter() - t0)
    agent.update(Observation(pose, []))
    times = []
    for _ in range(plans + 1):
        t0 = time.perf_counter()
        action = agent.plan()
        times.append(1000 * (time.perf_counter() - t0))
        if isinstance(action, MoveAction):
            pose = action.viewpoint
        agent.update(Observation(pose, [], action_id=action.action_id, elapsed_s=1.0))
    return {
        "rooms_per_side": n,
        "area_m2": (n * ROOM) ** 2,
        "first_plan_ms": times[0],
        "next_plan_ms": median(times[1:]) if plans else float("nan"),
        "graph_samples": agent.graph_samples,
        "plans": plans + 1,
        "search_build_ms": build_ms,
        "record_mb": (agent.area_belief.nbytes + agent.columns.nbytes) / 1e6,
        "search_map_voxel_m": agent.map_grid.resolution,
        **time_map(points, area, cfg.local.resolution, cfg.map_resolution),
    }


def main(args) -> int:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    sides = args.sides or SIDES
    if any(n < 1 for n in sides) or args.repeats < 0:
        console.print(
            "genmos bench global: --sides takes rooms per side, each at least 1 (e.g. --sides 1 "
            "2 4 8), and --repeats at least 0"
        )
        return 2
    rows = []
    for n in sides:
        rows.append(time_plans(n, args.repeats, seed=args.seed))
        console.print(f"{rows[-1]['area_m2']:.0f} m^2 done", style="dim")
    t = Table(title="genmos bench global: one global plan in a tiled lobby (ms)")
    cols = (
        "area m^2",
        "first plan ms",
        "next plan ms (median)",
        "graph samples",
        "map: voxel m / build ms / MB",
        "search: build ms / belief of record MB",
    )
    for col in cols:
        t.add_column(col, justify="right")
    for r in rows:
        t.add_row(
            f"{r['area_m2']:.0f}",
            f"{r['first_plan_ms']:.0f}",
            f"{r['next_plan_ms']:.0f}",
            f"{r['graph_samples']} / {r['plans']}",
            f"{r['map_voxel_m']:.2f} / {r['map_build_ms']:.0f} / {r['map_mb']:.1f}",
            f"{r['search_build_ms']:.0f} / {r['record_mb']:.1f}",
        )
    console.print(t)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"sides": list(sides), "results": rows}, f, indent=2)
        console.print(f"wrote {args.json}")
    return 0
