"""Agents in worker processes: the server's search work spread over the machine's cores.

The main process keeps everything a call needs before and after the work (gRPC, admission,
tokens and ownership, sessions and their locks, pending actions, streams, request logs, plan
slots); only the agents live in worker processes. :class:`WorkerPool` starts ``N`` processes
(spawned, never forked from a process that runs gRPC threads); each robot's agent is built on
the least loaded worker and stays there for the session's life. :class:`WorkerAgent` is the
:class:`~genmos.agent.SearchAgent` the session holds: each method is one message to its worker,
which runs its calls one at a time (one core each, no GIL shared with the main process).

- **Stopping work.** A call carries the deadline of the caller's :mod:`genmos.interrupt`
  token (``time.monotonic`` is one clock for every process of the machine); when the token is
  cancelled (client gone, Reset, server stop) a cancel message stops the plan at its next check.
- **A worker that dies** (killed, out of memory, a crash in native code) takes no one else
  down: its sessions' calls fail with a message that says so (Reset and CreateAgent again),
  and the pool starts a new process in its place for the robots that come next.
- **Memory.** An agent is dropped in its worker when its proxy is (a Reset, a replaced config).
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import multiprocessing as mp
import os
import signal
import threading
import time
import weakref
from collections.abc import Callable
from pathlib import Path
from typing import Any

from genmos import interrupt
from genmos.agent import search_exhausted
from genmos.server.sessions import SessionError

log = logging.getLogger("genmos.server.workers")

_POLL_S = 0.05  # how often a waiting call looks at its token (cancel, not the answer: woken)
_FAST_DEATH_S = 30.0  # a worker that dies sooner counts as failing to start
_MAX_FAST_DEATHS = 3  # then its slot is left empty (the other workers serve), not restarted


class WorkerDied(SessionError):
    """The worker process holding this robot's agent is gone; the message says what to do."""


# -- the worker process ---------------------------------------------------------------------


def _worker_main(conn, builder_name: str, data_dir: str | None) -> None:
    """A worker: builds agents and runs their calls in order; a reader thread takes cancels at
    once (the calls queue behind the running one)."""
    import queue

    from genmos.server.agents import BUILDERS
    from genmos.server.malloc import limit_arenas

    limit_arenas()  # as the main process (genmos.server.malloc)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the main process stops us (Ctrl-C hits both)
    builder = BUILDERS[builder_name](data_dir=None if data_dir is None else Path(data_dir))
    if builder_name != "echo":  # the kernels compiled (or loaded) before the first robot
        from genmos.local3d import warmup

        warmup.warm_up()
    conn.send(("ready", None))  # imports done, kernels compiled: the pool may serve
    agents: dict[int, Any] = {}
    tokens: dict[int, interrupt.CancelToken] = {}
    work: queue.SimpleQueue = queue.SimpleQueue()

    def reader() -> None:
        while True:
            try:
                msg = conn.recv()
            except (EOFError, OSError):  # the main process is gone: stop
                work.put(None)
                return
            if msg[0] == "cancel":
                token = tokens.get(msg[1])
                if token is not None:
                    token.cancel(msg[2])
                continue
            if msg[0] == "call":
                tokens[msg[1]] = interrupt.CancelToken(msg[5])
            work.put(msg)
            if msg[0] == "exit":
                return

    threading.Thread(target=reader, name="genmos-worker-reader", daemon=True).start()
    while (msg := work.get()) is not None and msg[0] != "exit":
        if msg[0] == "drop":
            agents.pop(msg[1], None)
            continue
        _, call_id, key, method, args, _deadline = msg
        token = tokens[call_id]  # kept until the call ends: a cancel finds it while it runs
        try:
            with interrupt.scope(token):
                token.check()
                if method == "build":
                    agents[key] = builder.build(*args)
                    result = None
                elif method == "exhausted":  # a property of the facade, not a method
                    result = search_exhausted(agents[key])
                else:
                    agent = agents[key]
                    result = getattr(agent, method)(*args)
            agent = agents[key]
            done = bool(agent.done)
            # after an update the runner asks whether anything is left to search: answered
            # here, so ProcessObservation needs no second round trip for it
            exhausted = search_exhausted(agent) if method == "update" else None
            reply = ("ok", call_id, result, agent.found(), done, exhausted)
        except BaseException as exc:  # every error goes back to the call that caused it
            reply = ("error", call_id, _portable(exc), None, None, None)
        finally:
            tokens.pop(call_id, None)
        try:
            conn.send(reply)
        except (OSError, ValueError):
            return
        except Exception as exc:  # a result that cannot be pickled: say so to the caller
            conn.send(("error", call_id, RuntimeError(f"{method}: {exc}"), None, None, None))


def _portable(exc: BaseException) -> BaseException:
    """``exc`` if it survives pickling, else a RuntimeError with its type and text."""
    import pickle

    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:
        return RuntimeError(f"{type(exc).__name__}: {exc}")


# -- the main process's side ----------------------------------------------------------------


class _Reply:
    """One call's answer: a lock held until the reply reader sets it (a bare lock: an Event is
    a Condition, a deque and two locks, made and signalled for every call)."""

    __slots__ = ("_done", "value")

    def __init__(self):
        self._done = threading.Lock()
        self._done.acquire()
        self.value: tuple | None = None

    def set(self, value: tuple | None) -> None:
        """Once per reply (the reader pops it from the pending calls first)."""
        self.value = value
        self._done.release()

    def wait(self, timeout: float) -> bool:
        """True once the reply is set (then at once on every later wait)."""
        if self._done.acquire(timeout=timeout):
            self._done.release()
            return True
        return False


class Worker:
    """One worker process, its pipe and the thread that hands its replies to the calls."""

    def __init__(self, index: int, builder_name: str, data_dir: str | None, ctx):
        self.index = index
        self.agents = 0
        self.started = time.monotonic()
        self.fast_deaths = 0  # of this slot's workers in a row that died soon after starting
        self._conn, child = ctx.Pipe()
        self.process = ctx.Process(
            target=_worker_main,
            args=(child, builder_name, data_dir),
            name=f"genmos-worker-{index}",
            daemon=True,
        )
        self.process.start()
        child.close()
        self._send_lock = threading.Lock()
        self._pending: dict[int, _Reply] = {}
        self._lock = threading.Lock()
        self.dead_reason = ""
        self.ready = threading.Event()  # set by the worker once it can build agents
        self.on_death: Callable[[Worker], None] = lambda w: None
        threading.Thread(
            target=self._read, name=f"genmos-worker-{index}-replies", daemon=True
        ).start()

    @property
    def alive(self) -> bool:
        return not self.dead_reason

    def _read(self) -> None:
        while True:
            try:
                msg = self._conn.recv()
            except (EOFError, OSError):
                break
            if msg[0] == "ready":
                self.ready.set()
                continue
            with self._lock:
                reply = self._pending.pop(msg[1], None)
            if reply is not None:
                reply.set(msg)
        self.process.join(5)
        code = self.process.exitcode
        with self._lock:
            if not self.dead_reason:
                self.dead_reason = (
                    f"worker process {self.index} (pid {self.process.pid}) "
                    f"{'was stopped' if code is None else f'exited with code {code}'}"
                )
            pending, self._pending = self._pending, {}
        for reply in pending.values():
            reply.set(None)  # the worker is gone
        self.on_death(self)

    def send(self, msg: tuple) -> None:
        with self._send_lock:
            self._conn.send(msg)

    def call(self, call_id: int, key: int, method: str, args: tuple) -> tuple:
        """Run ``method`` on the agent ``key`` (``build``: make it); (result, found, done,
        exhausted), exhausted None unless ``method`` is ``update``."""
        token = interrupt.current()
        reply = _Reply()
        with self._lock:
            if self.dead_reason:
                raise WorkerDied(self._lost())
            self._pending[call_id] = reply
        try:
            self.send(("call", call_id, key, method, args, token.deadline))
        except (OSError, ValueError):
            with self._lock:
                self._pending.pop(call_id, None)
            raise WorkerDied(self._lost()) from None
        cancel_sent = False
        while not reply.wait(_POLL_S):
            if token.cancelled and not cancel_sent:
                cancel_sent = True
                with contextlib.suppress(OSError, ValueError):
                    self.send(("cancel", call_id, token.reason))
        if reply.value is None:
            raise WorkerDied(self._lost())
        kind, _, result, found, done, exhausted = reply.value
        if kind == "error":
            raise result
        return result, found, done, exhausted

    def drop(self, key: int) -> None:
        if self.alive:
            with contextlib.suppress(OSError, ValueError):
                self.send(("drop", key))

    def _lost(self) -> str:
        return (
            f"the robot's agent was lost: its {self.dead_reason} (the server starts a new "
            "one): Reset the robot and send CreateAgent again"
        )

    def ask_exit(self) -> None:
        """Ask the worker to exit once its queued calls are done (they were cancelled)."""
        with self._lock:
            self.dead_reason = self.dead_reason or f"worker process {self.index} was stopped"
        with contextlib.suppress(OSError, ValueError):
            self.send(("exit",))

    def join(self, until: float) -> None:
        self.process.join(max(0.0, until - time.monotonic()))
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(2)
        with contextlib.suppress(OSError):
            self._conn.close()


class WorkerAgent:
    """A robot's agent in a worker process (the SearchAgent facade, one message a call);
    ``found()`` and ``done`` are the worker's answers of the last call, ``exhausted`` that of
    the last ``update`` (no round trip; after any other call it asks the worker)."""

    def __init__(self, pool: WorkerPool, worker: Worker, key: int):
        self._pool, self._worker, self._key = pool, worker, key
        self._found: dict = {}
        self._done = False
        self._exhausted: bool | None = None
        self._release = weakref.finalize(self, pool.release, worker, key)

    def release(self) -> None:
        """Drop the agent in its worker now (once; also when this proxy is collected)."""
        self._release()

    def _call(self, method: str, *args):
        result, self._found, self._done, self._exhausted = self._worker.call(
            next(self._pool.ids), self._key, method, args
        )
        return result

    @property
    def worker_pid(self) -> int | None:
        return self._worker.process.pid

    def plan(self):
        return self._call("plan")

    def update(self, observation):
        return self._call("update", observation)

    def update_search_region(self, point_cloud, camera_pose) -> None:
        return self._call("update_search_region", point_cloud, camera_pose)

    def set_planner(self, planner) -> None:
        return self._call("set_planner", planner)

    def found(self) -> dict:
        return dict(self._found)

    @property
    def done(self) -> bool:
        return self._done

    @property
    def exhausted(self) -> bool:
        if self._exhausted is None:
            return self._call("exhausted")
        return self._exhausted

    def beliefs(self) -> dict:
        return self._call("beliefs")

    def object_belief(self, object_id: str, level: int = 0):
        return self._call("object_belief", object_id, level)

    def belief_grid(self):
        return self._call("belief_grid")


def default_workers() -> int:
    """One worker per core this process may use."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1)


class WorkerPool:
    """``n`` worker processes for agents of one builder (by its name in ``BUILDERS``)."""

    def __init__(
        self,
        n: int,
        builder_name: str,
        data_dir: str | Path | None = None,
        start_timeout_s: float = 120.0,
    ):
        if n < 1:
            raise ValueError(f"workers: expected >= 1, got {n}")
        self._ctx = mp.get_context("spawn")
        self.builder_name = builder_name
        self.data_dir = None if data_dir is None else str(data_dir)
        self.ids = itertools.count(1)  # call ids and agent keys (thread-safe in CPython)
        self._lock = threading.Lock()
        self._stopping = False
        self.restarts = 0
        self.workers = [self._start(i) for i in range(n)]
        end = time.monotonic() + start_timeout_s
        for w in self.workers:  # serve once they can build (a slow one: calls queue on it)
            while not w.ready.wait(0.1) and w.alive and time.monotonic() < end:
                pass

    def _start(self, index: int) -> Worker:
        worker = Worker(index, self.builder_name, self.data_dir, self._ctx)
        worker.on_death = self._replace
        return worker

    def _replace(self, dead: Worker) -> None:
        with self._lock:
            if self._stopping or self.workers[dead.index] is not dead:
                return
            fast = dead.fast_deaths + 1 if time.monotonic() - dead.started < _FAST_DEATH_S else 0
            if fast >= _MAX_FAST_DEATHS:
                log.error("%s, the %dth to die on start: not restarting it", dead.dead_reason, fast)
                return
            log.error("%s: starting a new worker in its place", dead.dead_reason)
            self.restarts += 1
            worker = self._start(dead.index)
            worker.fast_deaths = fast
            self.workers[dead.index] = worker

    def build(self, parsed, point_cloud, camera_pose, region_box) -> WorkerAgent:
        """Build an agent on the least loaded live worker (the robot stays there)."""
        with self._lock:
            live = [w for w in self.workers if w.alive] or self.workers
            worker = min(live, key=lambda w: (w.agents, w.index))
            worker.agents += 1
        key = next(self.ids)
        try:
            worker.call(
                next(self.ids), key, "build", (parsed, point_cloud, camera_pose, region_box)
            )
        except BaseException:
            self.release(worker, key)
            raise
        return WorkerAgent(self, worker, key)

    def release(self, worker: Worker, key: int) -> None:
        with self._lock:
            worker.agents -= 1
        worker.drop(key)

    def pids(self) -> list[int]:
        return [w.process.pid for w in self.workers]

    def close(self, timeout: float = 3.0) -> None:
        """Stop every worker: ``timeout`` s for their calls to end, then terminate."""
        with self._lock:
            self._stopping = True
            workers = list(self.workers)
        for w in workers:
            w.ask_exit()
        until = time.monotonic() + timeout
        for w in workers:
            w.join(until)


class PooledBuilder:
    """An :class:`~genmos.server.agents.AgentBuilder` that parses in the main process and
    builds in the pool: the server's builder when it runs with worker processes."""

    def __init__(self, inner, pool: WorkerPool):
        self.inner, self.pool = inner, pool

    def parse(self, config):
        return self.inner.parse(config)

    def with_planner(self, parsed, planner):
        return self.inner.with_planner(parsed, planner)

    def estimate_bytes(self, parsed) -> int:
        return self.inner.estimate_bytes(parsed)

    def build(self, parsed, point_cloud, camera_pose, region_box) -> WorkerAgent:
        return self.pool.build(parsed, point_cloud, camera_pose, region_box)
