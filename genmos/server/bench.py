"""What the gRPC server costs and how far it scales: ``genmos bench grpc`` and ``genmos bench server``.

``genmos bench grpc`` (``python -m genmos.server.bench``): the per-call overhead over in-process
calls. The same agent is driven twice with the same seed: directly (``agent.plan()`` /
``agent.update()``) and through a loopback server with :class:`~genmos.client.RemoteSearchAgent`.
The overhead of an RPC is the difference of the median call times. Two agents:

- ``echo``: almost no computation, so the figure is the protocol cost itself (serialisation,
  HTTP/2 over loopback, the session lock, validation);
- ``local``: the real LocalSearchAgent (16^3 octree, greedy planner), to put it in proportion.

ProcessObservation is also timed with a point cloud attached, to show the cost per point.

``genmos bench server --robots 1 4 16 64``: warm throughput and latency with many robots at
once. For each robot count a fresh ``genmos serve`` runs in its own process (so the figures
are the server's, not shared with the clients' interpreter); the robots are driven from
client processes (threads in each, one channel per robot), each a ``local16`` agent of its own
seed, plan then observe, as fast as the server answers. After a warm-up every robot waits at
one barrier, then takes ``--steps`` timed steps: throughput is the steps of all robots over the
wall time from the barrier to the last robot's end, latency the per-step time (PlanAction +
ProcessObservation) of every robot. RSS per robot is the server's resident memory (its
process and its worker processes) with the robots built and warm, less that before them (with
one warm robot per worker process, which has compiled the kernels there), over the robot
count. The server's CPU per step (its processes' CPU seconds over the timed steps) is the
figure to compare on a busy machine. Calls that failed are counted
by gRPC code or reply status, never hidden.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Callable, Sequence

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


def local16_mission(seed: int) -> dict:
    """The agent sections of the real LocalSearchAgent both benches drive: 16^3 at 0.2 m,
    greedy planner, one target, a 3.2 x 3.2 x 1.6 m area."""
    return {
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


def local16_floor() -> np.ndarray:
    """The floor of :func:`local16_mission` as a 17 x 17 point grid (float32 values)."""
    floor = np.stack(
        np.meshgrid(np.linspace(0, 3.2, 17), np.linspace(0, 3.2, 17), [0.0], indexing="ij"), -1
    )
    return floor.reshape(-1, 3).astype(np.float32).astype(np.float64)


def _local_pair(address: str, seed: int):
    from genmos.client import RemoteSearchAgent
    from genmos.factory import agent_spec, local_config
    from genmos.local3d.agent import LocalSearchAgent

    mission, floor = local16_mission(seed), local16_floor()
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


# -- genmos bench server: many robots at once ---------------------------------------------


def _descendants(pid: int) -> list[int]:
    """``pid`` and every process below it (Linux /proc; just ``pid`` elsewhere)."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        try:
            for task in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{task}/children") as f:
                    todo.extend(int(c) for c in f.read().split())
        except OSError:
            continue
    return out


def tree_rss_bytes(pid: int) -> int:
    """Resident memory of ``pid`` and its descendants (0 where /proc cannot tell)."""
    total = 0
    for p in _descendants(pid):
        try:
            with open(f"/proc/{p}/status") as f:
                for line in f:
                    if line.startswith("VmRSS:"):
                        total += int(line.split()[1]) * 1024
        except OSError:
            continue
    return total


def tree_cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of ``pid`` and its descendants so far (0 where unknown)."""
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    total = 0.0
    for p in _descendants(pid):
        try:
            with open(f"/proc/{p}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick
        except (OSError, IndexError, ValueError):
            continue
    return total


class ServerProcess:
    """``genmos serve --port 0`` in a child process: ``with ServerProcess(args) as s: s.address``."""

    def __init__(self, args: Sequence[str] = (), start_timeout_s: float = 120.0):
        self.args = list(args)
        self.start_timeout_s = start_timeout_s
        self.proc: subprocess.Popen | None = None
        self.address = ""
        self._stderr = tempfile.TemporaryFile()

    def __enter__(self) -> ServerProcess:
        cmd = [sys.executable, "-m", "genmos.cli", "serve", "--port", "0", *self.args]
        self.proc = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=self._stderr, text=True, start_new_session=True
        )
        end = time.monotonic() + self.start_timeout_s
        assert self.proc.stdout is not None
        while time.monotonic() < end:
            line = self.proc.stdout.readline()
            if not line:
                break
            m = re.search(r"listening on (\S+)", line)
            if m:
                self.address = m.group(1)
                return self
        self.__exit__()
        raise RuntimeError(f"genmos serve did not start: {self.stderr_tail()}")

    def stderr_tail(self, n: int = 2000) -> str:
        self._stderr.seek(0)
        return self._stderr.read().decode(errors="replace")[-n:]

    @property
    def pid(self) -> int:
        assert self.proc is not None
        return self.proc.pid

    def __exit__(self, *exc) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(10)


def _error_key(exc: BaseException) -> str:
    code = getattr(exc, "code", None)
    status = getattr(exc, "status", None)
    if code is not None:
        return code.name
    return status or type(exc).__name__


def _robot_steps(c, rid: str, steps: int, pose: Pose, errors: Counter) -> tuple[list, Pose]:
    """``steps`` plan/observe steps of one robot; per-step seconds of the ones that succeeded."""
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        try:
            action = c.plan_action(rid).action
            if isinstance(action, MoveAction):
                pose = action.viewpoint
            c.process_observation(rid, Observation(pose, [], action_id=action.action_id))
        except Exception as exc:  # counted and reported: a failed call is a result here
            errors[_error_key(exc)] += 1
            continue
        times.append(time.perf_counter() - t0)
    return times, pose


def _client_process(address, robots, agent, warm, steps, ready, go, results) -> None:
    """One client process: a thread per robot (its own channel): build, warm up, wait at the
    barriers, take the timed steps; puts one result dict on ``results``."""
    from genmos.client import GenMOSClient

    out = {"times": [], "start": [], "end": [], "errors": Counter()}
    lock = threading.Lock()

    def robot(rid: str, seed: int) -> None:
        errors: Counter = Counter()
        times: list = []
        start = end = None
        pose = look_at([0.2, 0.2, 1.0], [1.6, 1.6, 0.5])
        built = False
        with GenMOSClient(address, timeout_s=300) as c:
            try:
                if agent == "echo":
                    c.create_agent(rid, {"targets": ["cup"], "seed": seed})
                    c.update_search_region(rid, None, pose)
                else:
                    c.create_agent(rid, local16_mission(seed))
                    c.update_search_region(rid, local16_floor(), pose)
                built = True
                _, pose = _robot_steps(c, rid, warm, pose, errors)
            except Exception as exc:
                errors[_error_key(exc)] += 1
            ready.wait(600)
            go.wait(600)
            if built:
                start = time.monotonic()
                times, pose = _robot_steps(c, rid, steps, pose, errors)
                end = time.monotonic()
                with contextlib.suppress(Exception):
                    c.reset(rid)
        with lock:
            out["times"] += times
            out["errors"].update(errors)
            if start is not None:
                out["start"].append(start)
                out["end"].append(end)

    threads = [threading.Thread(target=robot, args=r) for r in robots]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    out["errors"] = dict(out["errors"])
    results.put(out)


def _percentile(xs: list[float], q: float) -> float:
    return float(np.percentile(xs, q)) if xs else float("nan")


def run_server(
    robot_counts: Sequence[int] = (1, 4, 16, 64),
    *,
    steps: int = 50,
    warm: int = 5,
    seed: int = 0,
    clients: int = 2,
    agent: str = "genmos",
    server_args: Sequence[str] = (),
    workers: Sequence[int | None] = (None,),
) -> list[dict]:
    """One row per robot count and server ``--workers`` (None: its default), the modes of a
    count back to back: throughput, latency, RSS per robot, server cores, failures."""
    import multiprocessing as mp

    from genmos.client import GenMOSClient

    ctx = mp.get_context("spawn")  # never fork a process that may hold gRPC threads
    rows = []
    for n, w in [(n, w) for n in robot_counts for w in workers]:
        args = ["--agent", agent, "--log-level", "warning", *server_args]
        args += [] if w is None else ["--workers", str(w)]
        if n + 8 > 256 and "--max-robots" not in server_args:
            args += ["--max-robots", str(n + 8)]
        with ServerProcess(args) as server:
            # one warm robot per worker process (each takes the least loaded): the kernels
            # compiled and the caches filled everywhere before the memory is read
            from genmos.server.workers import default_workers

            with GenMOSClient(server.address, timeout_s=300) as c:
                pose = look_at([0.2, 0.2, 1.0], [1.6, 1.6, 0.5])
                for j in range(default_workers() if w is None else w):
                    rid = f"bench-warm-{j}"
                    if agent == "echo":
                        c.create_agent(rid, {"targets": ["cup"], "seed": seed + 1_000_000 + j})
                        c.update_search_region(rid, None, pose)
                    else:
                        c.create_agent(rid, local16_mission(seed + 1_000_000 + j))
                        c.update_search_region(rid, local16_floor(), pose)
                    _robot_steps(c, rid, warm, pose, Counter())
            rss0 = tree_rss_bytes(server.pid)
            k = max(1, min(clients, n))
            ready, go, results = ctx.Barrier(n + 1), ctx.Barrier(n + 1), ctx.Queue()
            shares = [[(f"bench-{i}", seed + i) for i in range(j, n, k)] for j in range(k)]
            procs = [
                ctx.Process(
                    target=_client_process,
                    args=(server.address, share, agent, warm, steps, ready, go, results),
                )
                for share in shares
            ]
            for p in procs:
                p.start()
            ready.wait(900)
            rss1 = tree_rss_bytes(server.pid)
            cpu0 = tree_cpu_seconds(server.pid)
            go.wait(60)
            outs = [results.get(timeout=3600) for _ in procs]
            cpu1 = tree_cpu_seconds(server.pid)
            for p in procs:
                p.join(60)
        times = [t for o in outs for t in o["times"]]
        starts = [t for o in outs for t in o["start"]]
        ends = [t for o in outs for t in o["end"]]
        wall = max(ends) - min(starts) if starts else float("nan")
        errors: Counter = Counter()
        for o in outs:
            errors.update(o["errors"])
        rows.append(
            {
                "robots": n,
                "workers": w,
                "steps": len(times),
                "steps_per_s": len(times) / wall if wall > 0 else float("nan"),
                "p50_ms": 1e3 * _percentile(times, 50),
                "p99_ms": 1e3 * _percentile(times, 99),
                "rss_mb_per_robot": (rss1 - rss0) / n / MIB_BYTES,
                "rss_mb": rss1 / MIB_BYTES,
                "server_cores": (cpu1 - cpu0) / wall if wall > 0 else float("nan"),
                # CPU of the server's processes per step: comparable on a busy machine, where
                # the steps per second follow what the other processes leave
                "server_cpu_ms_per_step": 1e3 * (cpu1 - cpu0) / len(times)
                if times
                else float("nan"),
                "failed": dict(errors),
            }
        )
    return rows


MIB_BYTES = 1 << 20


def print_server_table(rows: list[dict]) -> None:
    print(
        f"{'robots':>6} {'workers':>7} {'steps/s':>8} {'p50 ms':>8} {'p99 ms':>8} {'MB/robot':>9} "
        f"{'RSS MB':>7} {'cores':>6} {'cpu ms':>7}  failed"
    )
    for r in rows:
        failed = ", ".join(f"{k} {v}" for k, v in sorted(r["failed"].items())) or "-"
        print(
            f"{r['robots']:>6} {r['workers'] or 'default':>7} {r['steps_per_s']:>8.1f} {r['p50_ms']:>8.2f} {r['p99_ms']:>8.2f} "
            f"{r['rss_mb_per_robot']:>9.2f} {r['rss_mb']:>7.1f} {r['server_cores']:>6.2f} "
            f"{r['server_cpu_ms_per_step']:>7.2f}  {failed}"
        )


def main_server(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="genmos bench server",
        description="warm throughput, latency and memory of genmos serve with many robots",
    )
    p.add_argument("--robots", type=int, nargs="+", default=[1, 4, 16, 64], metavar="N")
    p.add_argument("--steps", type=int, default=50, help="timed steps per robot (default 50)")
    p.add_argument("--warm", type=int, default=5, help="untimed steps per robot first")
    p.add_argument("--seed", type=int, default=0, help="robot i takes seed + i")
    p.add_argument(
        "--clients", type=int, default=2, help="client processes driving the robots (default 2)"
    )
    p.add_argument("--agent", choices=["genmos", "echo"], default="genmos")
    p.add_argument(
        "--server-arg",
        action="append",
        default=[],
        metavar="ARG",
        help="passed to genmos serve (repeat it: --server-arg=--max-workers --server-arg=64)",
    )
    p.add_argument(
        "--server-workers",
        type=int,
        nargs="+",
        default=[None],
        metavar="N",
        help="genmos serve --workers, each in turn for every robot count (e.g. 1 2: in-process, "
        "then two worker processes, back to back; default: the server's default)",
    )
    p.add_argument("--json", metavar="PATH", help="also write the rows as JSON")
    args = p.parse_args(argv)
    bad = [n for n in args.robots + [w for w in args.server_workers if w is not None] if n < 1]
    if bad or args.steps < 1 or args.warm < 0 or args.clients < 1:
        p.error("--robots, --server-workers, --steps, --clients: expected >= 1 (--warm >= 0)")
    rows = run_server(
        args.robots,
        steps=args.steps,
        warm=args.warm,
        seed=args.seed,
        clients=args.clients,
        agent=args.agent,
        server_args=args.server_arg,
        workers=args.server_workers,
    )
    print_server_table(rows)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)
    return 0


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
