"""Per-call overhead of the gRPC server over in-process calls (``python -m genmos.server.bench``).

The same agent is driven twice with the same seed: directly (``agent.plan()`` /
``agent.update()``) and through a loopback server with :class:`~genmos.client.RemoteSearchAgent`.
The overhead of an RPC is the difference of the median call times. Two agents:

- ``echo``: almost no computation, so the figure is the protocol cost itself (serialisation,
  HTTP/2 over loopback, the session lock, validation);
- ``local``: the real LocalSearchAgent (16^3 octree, greedy planner), to put it in proportion.

ProcessObservation is also timed with a point cloud attached, to show the cost per point.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np

from genmos.agent import MoveAction, Observation
from genmos.geometry import Box3D, Pose, look_at
from genmos.types import Detection


def _timed(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _drive(
    agent, steps: int, cloud: np.ndarray | None, seen_every: int = 0
) -> tuple[list[float], list[float]]:
    """Plan/update ``steps`` times; returns the plan and update call times (s)."""
    plans, updates = [], []
    pose = look_at([0.2, 0.2, 1.0], [1.6, 1.6, 0.5])
    for k in range(steps):
        box: list = []
        t0 = time.perf_counter()
        action = agent.plan()
        plans.append(time.perf_counter() - t0)
        if isinstance(action, MoveAction):
            pose = action.viewpoint
        if seen_every and k % seen_every == seen_every - 1:
            box = [
                Detection("decoy", Box3D([9.0, 9.0, 9.0], [0.1, 0.1, 0.1]))
            ]  # not a target: ignored
        obs = Observation(pose, box, point_cloud=cloud, action_id=action.action_id)
        updates.append(_timed(lambda obs=obs: agent.update(obs)))
    return plans, updates


def _summary(xs: list[float]) -> dict:
    xs = sorted(xs)
    return {
        "median_ms": 1e3 * statistics.median(xs),
        "p95_ms": 1e3 * xs[int(0.95 * (len(xs) - 1))],
        "n": len(xs),
    }


def _echo_pair(address: str, seed: int):
    from genmos.client import RemoteSearchAgent
    from genmos.server.echo import EchoAgent, EchoConfig

    config = {"targets": ["cup", "book"], "seed": seed}
    pose = Pose([0.0, 0.0, 1.0])
    local = EchoAgent(EchoConfig.from_dict(config), None, pose)
    remote = RemoteSearchAgent(address, f"bench-echo-{seed}", config, None, pose)
    return local, remote


def _local_pair(address: str, seed: int):
    from genmos.client import RemoteSearchAgent
    from genmos.factory import agent_spec, local_config
    from genmos.local3d.agent import LocalSearchAgent

    mission = {
        "targets": [{"id": "cup", "size": [0.12, 0.12, 0.12]}],
        "search": {
            "octree_size": 16,
            "resolution": 0.2,
            "origin": [0.0, 0.0, 0.0],
            "planner": {"kind": "greedy"},
            "view_graph": {"num_candidates": 200, "height_range": [0.3, 1.2]},
        },
        "area": {"bounds": {"min": [0, 0, 0], "max": [3.2, 3.2, 1.6]}, "point_cloud": "none"},
        "seed": seed,
    }
    floor = np.stack(
        np.meshgrid(np.linspace(0, 3.2, 17), np.linspace(0, 3.2, 17), [0.0], indexing="ij"), -1
    )
    floor = floor.reshape(-1, 3).astype(np.float32).astype(np.float64)
    pose = look_at([0.2, 0.2, 1.0], [1.6, 1.6, 0.5])
    local = LocalSearchAgent(local_config(agent_spec(mission)), floor, pose)
    remote = RemoteSearchAgent(address, f"bench-local-{seed}", mission, floor, pose)
    return local, remote


def run(steps: int = 300, seed: int = 0, cloud_points: int = 10_000) -> dict:
    from genmos.server.agents import EchoBuilder, GenmosBuilder
    from genmos.server.service import GenMOSServer

    results: dict[str, dict] = {}
    cloud = np.random.default_rng(seed).random((cloud_points, 3)) * 3.0
    cases = [
        ("echo", EchoBuilder(), _echo_pair, None),
        (f"echo+{cloud_points}pts", EchoBuilder(), _echo_pair, cloud),
    ]
    try:
        import genmos.factory  # noqa: F401
        import genmos.local3d.agent  # noqa: F401

        cases.append(("local16-greedy", GenmosBuilder(), _local_pair, None))
    except ModuleNotFoundError:
        pass
    for name, builder, pair, pc in cases:
        with GenMOSServer(port=0, agent=builder, max_workers=8) as server:
            local, remote = pair(server.address, seed)
            warm = max(steps // 10, 5)
            _drive(local, warm, pc)  # JIT compilation, caches
            _drive(remote, warm, pc)
            lp, lu = _drive(local, steps, pc)
            rp, ru = _drive(remote, steps, pc)
            remote.close()
        row = {
            "PlanAction": {"in_process": _summary(lp), "grpc": _summary(rp)},
            "ProcessObservation": {"in_process": _summary(lu), "grpc": _summary(ru)},
        }
        for rpc in row.values():
            rpc["overhead_ms"] = rpc["grpc"]["median_ms"] - rpc["in_process"]["median_ms"]
        results[name] = row
    return results


def print_table(results: dict) -> None:
    print(
        f"{'agent':<22} {'rpc':<19} {'in-process ms':>14} {'gRPC ms':>9} {'overhead ms':>12} {'gRPC p95':>9}"
    )
    for name, row in results.items():
        for rpc, r in row.items():
            print(
                f"{name:<22} {rpc:<19} {r['in_process']['median_ms']:>14.3f} {r['grpc']['median_ms']:>9.3f} "
                f"{r['overhead_ms']:>12.3f} {r['grpc']['p95_ms']:>9.3f}"
            )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m genmos.server.bench", description=__doc__.splitlines()[0]
    )
    p.add_argument(
        "--steps", type=int, default=300, help="timed plan/update pairs per agent (default 300)"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--cloud-points", type=int, default=10_000, help="points sent with each observation"
    )
    p.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    args = p.parse_args(argv)
    results = run(args.steps, args.seed, args.cloud_points)
    print_table(results)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
