"""The one trial executor of the benchmarks and sweeps: in-process, on a local Ray, or a cluster.

A *trial* is a pure function of its arguments (a setting and a seed) that returns a JSON-able
dict; :func:`run_trials` runs many of them and gives every one an :class:`TrialOutcome`, in the
order they were given, whatever order they finished in:

- ``workers=1`` (the default) runs them one after the other in this process; Ray is not
  imported at all.
- ``workers=N`` starts a local Ray instance with ``N`` CPUs for the run (no dashboard, no usage
  statistics, quiet logs) and shuts it down at the end; one trial holds one CPU, so at most
  ``N`` run at once.
- ``address="HOST:PORT"`` (or ``"auto"``) submits to an existing Ray cluster and only
  disconnects at the end; as many trials run at once as the cluster has CPUs.

If Ray is already initialised in this process (a test fixture, a notebook), that instance is
used and left running. A trial that raises, or whose worker dies, is run once more
(``retries=1``); if it fails again its outcome carries the error, it is never dropped. Ctrl-C
stops the run: running trials are cancelled, finished ones are kept, and the result says
``interrupted``. Every outcome records where it ran: the CPUs the trial holds, the machine's
CPU count and load average (``os.getloadavg``) before and after, host and process, wall time;
the run records how many trials ran at once (timing figures are wall time, so trials sharing
cores inflate them).
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

Trial = Callable[..., dict]
OnResult = Callable[["TrialOutcome"], None]


@dataclass
class TrialOutcome:
    """One trial's result (``value``) or its error, and where and how it ran (``meta``)."""

    index: int
    args: tuple
    value: dict | None = None
    error: str | None = None
    attempts: int = 0
    meta: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.error is None and self.value is not None


@dataclass
class RunResult:
    """All outcomes of a run (``None`` for trials not run because of Ctrl-C)."""

    outcomes: list[TrialOutcome | None]
    mode: str  # "serial" | "ray-local" | "ray-cluster"
    concurrency: int  # how many trials could run at once
    interrupted: bool = False
    wall_s: float = 0.0
    startup_s: float = 0.0  # Ray's start-up (or connection) time

    @property
    def finished(self) -> list[TrialOutcome]:
        return [o for o in self.outcomes if o is not None]

    @property
    def failed(self) -> list[TrialOutcome]:
        return [o for o in self.finished if not o.ok]

    def execution(self) -> dict:
        """The run's facts for a results file (how many trials ran at once, failures...)."""
        return {
            "mode": self.mode,
            "trials_at_once": self.concurrency,
            "trials": len(self.outcomes),
            "finished": len(self.finished),
            "failed": [
                {"args": _jsonable(o.args), "error": o.error, "attempts": o.attempts}
                for o in self.failed
            ],
            "interrupted": self.interrupted,
            "wall_s": round(self.wall_s, 3),
            "startup_s": round(self.startup_s, 3),
            "machine_cpus": os.cpu_count(),
        }


def _jsonable(args: tuple) -> list:
    out = []
    for a in args:
        out.append(a if isinstance(a, int | float | str | bool | type(None)) else repr(a))
    return out


def _load() -> tuple[float, float, float]:
    try:
        return tuple(round(x, 2) for x in os.getloadavg())
    except OSError:  # not available on this platform
        return (float("nan"),) * 3


def _usable_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def call_trial(fn: Trial, args: tuple, threads: int | None = None) -> dict:
    """Run one trial here and wrap it: ``{"value": ..., "meta": ...}`` or ``{"error": ...}``.

    This is what every worker runs (Ray tasks included); a trial's exception becomes an error
    record with the exception's type, message and the trial's last frames. ``threads`` caps
    numba's parallel loops (a Ray task holds one CPU: two trials on two cores must not each
    spread over both)."""
    numba_threads = _cap_numba(threads)
    load = _load()
    t0 = time.perf_counter()
    meta = {
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "trial_cpus": threads or _usable_cpus(),  # CPUs the trial holds (a Ray task: 1)
        "numba_threads": numba_threads,
        "machine_cpus": os.cpu_count(),
        "load_before": load,
    }
    try:
        value = fn(*args)
    except Exception as exc:
        frames = traceback.format_exception(exc, limit=-3)
        meta.update(wall_s=time.perf_counter() - t0, load_after=_load())
        return {"error": f"{type(exc).__name__}: {exc}", "trace": "".join(frames), "meta": meta}
    meta.update(wall_s=round(time.perf_counter() - t0, 4), load_after=_load())
    return {"value": value, "meta": meta}


def _cap_numba(threads: int | None) -> int | None:
    try:
        import numba
    except ModuleNotFoundError:
        return None
    if threads is not None:
        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    return numba.get_num_threads()


def run_trials(
    fn: Trial,
    jobs: Sequence[tuple],
    *,
    workers: int = 1,
    address: str | None = None,
    retries: int = 1,
    on_result: OnResult | None = None,
    progress: bool | str = False,
) -> RunResult:
    """Run ``fn(*args)`` for every ``args`` in ``jobs`` (see the module docstring).

    ``fn`` must be a module-level function (Ray ships it by reference). ``on_result`` is called
    in this process as each trial finishes (after its last attempt), e.g. to append it to a
    file. ``progress`` shows a rich progress bar (a string: its label).
    """
    if workers < 1:
        raise ValueError(f"--workers: expected 1 or more, got {workers}")
    jobs = [tuple(j) for j in jobs]
    label = progress if isinstance(progress, str) else "trials"

    def bar() -> _Bar:  # made once Ray is up: its start-up is not the trials' time
        return _Bar(len(jobs), label, bool(progress))

    t0 = time.perf_counter()
    if address is None and workers == 1:
        result = _run_serial(fn, jobs, retries, on_result, bar)
    else:
        result = _run_ray(fn, jobs, workers, address, retries, on_result, bar)
    result.wall_s = time.perf_counter() - t0
    return result


def _outcome(index: int, args: tuple, record: dict, attempts: int, at_once: int) -> TrialOutcome:
    meta = {**record.get("meta", {}), "trials_at_once": at_once}
    if "error" in record:
        return TrialOutcome(index, args, None, record["error"], attempts, meta)
    return TrialOutcome(index, args, record["value"], None, attempts, meta)


def _run_serial(fn, jobs, retries, on_result, make_bar) -> RunResult:
    outcomes: list[TrialOutcome | None] = [None] * len(jobs)
    result = RunResult(outcomes, "serial", 1)
    bar = make_bar()
    try:
        for i, args in enumerate(jobs):
            attempt, record = 1, call_trial(fn, args)
            while "error" in record and attempt <= retries:
                attempt, record = attempt + 1, call_trial(fn, args)
            outcomes[i] = _outcome(i, args, record, attempt, 1)
            bar.advance(outcomes[i])
            if on_result:
                on_result(outcomes[i])
    except KeyboardInterrupt:
        result.interrupted = True
    finally:
        bar.close()
    return result


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """--workers and --ray: how trials run (genmos.bench.executor)."""
    parser.add_argument(
        "--workers",
        type=_positive_int,
        default=1,
        metavar="N",
        help="trials at once: 1 (default) runs them here, N > 1 on a local Ray with N CPUs "
        "(paper, hier, sweep)",
    )
    parser.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="submit the trials to a running Ray cluster (e.g. 10.0.0.5:6379 or auto); "
        "see docs/sweeps.md",
    )


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {value}")
    return value


# --- Ray -----------------------------------------------------------------------------------------

# Set before Ray is imported: no usage statistics, no dashboard agent downloads, quiet start-up.
RAY_ENV = {
    "RAY_USAGE_STATS_ENABLED": "0",
    "RAY_DISABLE_IMPORT_WARNING": "1",
    "RAY_DEDUP_LOGS": "0",
}


def start_ray(workers: int, address: str | None) -> tuple[Any, bool, int]:
    """(ray module, whether we started it, CPUs available to trials)."""
    for key, value in RAY_ENV.items():
        os.environ.setdefault(key, value)
    try:
        import ray
    except ModuleNotFoundError:
        raise SystemExit(
            "--workers > 1 and --ray need the 'ray' package: pip install ray"
        ) from None
    import logging

    ours = False
    if not ray.is_initialized():
        common = {"logging_level": logging.ERROR, "log_to_driver": False}
        if address is None:
            # Ray's servers listen on the node's address (it has no loopback-only mode); its
            # token authentication (on by default since 2.5x) guards them
            ray.init(num_cpus=workers, include_dashboard=False, **common)
        else:
            _check_reachable(address)
            try:
                ray.init(address=address, **common)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise SystemExit(
                    f"--ray {address}: cannot connect to the Ray cluster: {exc}"
                ) from None
        ours = True
    return ray, ours, max(1, int(ray.cluster_resources().get("CPU", 1)))


def _check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """Fail fast on a cluster address nobody answers at (Ray itself retries for minutes)."""
    if address == "auto":
        return
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise SystemExit(f"--ray: expected HOST:PORT of the Ray head (or auto), got {address!r}")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise SystemExit(
            f"--ray {address}: nothing answers there ({exc.strerror or exc}); start the head "
            "with `ray start --head --port=6379` (docs/sweeps.md)"
        ) from None


def _run_ray(fn, jobs, workers, address, retries, on_result, make_bar) -> RunResult:
    t0 = time.perf_counter()
    ray, ours, cpus = start_ray(workers, address)
    startup = time.perf_counter() - t0
    mode = "ray-cluster" if address is not None else "ray-local"
    outcomes: list[TrialOutcome | None] = [None] * len(jobs)
    result = RunResult(outcomes, mode, min(cpus, max(1, len(jobs))), startup_s=startup)
    # retries are ours (max_retries=0): a raised exception and a dead worker are retried alike,
    # and the number of attempts is known
    pending: dict[Any, tuple[int, int]] = {}  # ref -> (index, attempt)
    bar = make_bar()
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(call_trial)
        fn_ref = ray.put(fn)
        for i, args in enumerate(jobs):
            pending[task.remote(fn_ref, args, 1)] = (i, 1)
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            ref = done[0]
            i, attempt = pending.pop(ref)
            try:
                record = ray.get(ref)
            except Exception as exc:  # the worker died or the task was cancelled
                record = {"error": f"{type(exc).__name__}: {_first_line(exc)}"}
            if "error" in record and attempt <= retries:
                pending[task.remote(fn_ref, jobs[i], 1)] = (i, attempt + 1)
                continue
            outcomes[i] = _outcome(i, jobs[i], record, attempt, result.concurrency)
            bar.advance(outcomes[i])
            if on_result:
                on_result(outcomes[i])
    except KeyboardInterrupt:
        result.interrupted = True
        for ref in pending:
            try:
                ray.cancel(ref, force=True)
            except Exception:  # already finished or gone: nothing to stop
                pass
    finally:
        bar.close()
        if ours:
            ray.shutdown()
    return result


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[-1] if text else ""


# --- progress ------------------------------------------------------------------------------------


class _Bar:
    """A rich progress bar over all trials (nothing when disabled)."""

    def __init__(self, total: int, label: str, enabled: bool):
        self.label, self.failed = label, 0
        self.progress = None
        if enabled:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self.progress = Progress(
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TimeElapsedColumn(),
                TimeRemainingColumn(),
                console=Console(stderr=True),
            )
            self.progress.start()
            self.task = self.progress.add_task(label, total=total)

    def advance(self, outcome: TrialOutcome) -> None:
        self.failed += not outcome.ok
        if self.progress is not None:
            extra = f" ({self.failed} failed)" if self.failed else ""
            self.progress.update(self.task, advance=1, description=f"{self.label}{extra}")

    def close(self) -> None:
        if self.progress is not None:
            self.progress.stop()


def print_execution(execution: dict, console) -> bool:
    """Say how the trials ran (mode, trials at once, failures); True if any failed or stopped."""
    console.print(
        f"{execution['finished']} of {execution['trials']} trials in {execution['wall_s']:.1f} s "
        f"({execution['mode']}, {execution['trials_at_once']} at once on "
        f"{execution['machine_cpus']} CPUs here; Ray start-up {execution['startup_s']:.1f} s)"
    )
    if execution["mode"] != "ray-cluster" and execution["trials_at_once"] > (
        execution["machine_cpus"] or 1
    ):
        console.print(
            f"  [yellow]{execution['trials_at_once']} trials at once on "
            f"{execution['machine_cpus']} CPUs[/yellow]: they share cores"
        )
    if execution["trials_at_once"] > 1:
        console.print(
            "  timing figures are wall time: trials sharing cores inflate them "
            "(timing benchmarks: one trial per core)"
        )
    for f in execution["failed"]:
        console.print(
            f"  [red]failed[/red] {f['args']} after {f['attempts']} attempt(s): {f['error']}"
        )
    if execution["interrupted"]:
        console.print("  [yellow]interrupted[/yellow] (Ctrl-C): the finished trials are kept")
    return bool(execution["failed"]) or execution["interrupted"]


def finish_bench(result: dict, json_path: str | None, console) -> int:
    """A bench command's ending: say how the trials ran, write the whole result (per-trial
    entries included) to ``json_path`` if given; the exit status (1 if any trial failed or the
    run was stopped)."""
    bad = print_execution(result["execution"], console)
    if json_path:
        with open(json_path, "w") as f:
            json.dump(result, f, indent=2)
        console.print(f"wrote {json_path}")
    return 1 if bad else 0
