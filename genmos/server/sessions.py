"""Per-robot sessions of the GenMOS server: one agent per robot_id, each behind its own lock.

A :class:`Session` holds a robot's parsed config, its agent once built, the action planned and
not yet reported finished, the last reported pose, and the ListenServer subscriptions that
receive its events. The :class:`SessionRegistry` maps robot ids to sessions under a short-lived
lock of its own, so a long ``plan()`` of one robot never blocks another robot's calls.

Subscriptions wait on a condition variable (no spinning); a bounded deque keeps a slow
listener from growing memory (the oldest events are dropped and counted).
"""

from __future__ import annotations

import contextlib
import hmac
import re
import threading
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from genmos.agent import Action, SearchAgent
from genmos.geometry import Box3D, Pose
from genmos.interrupt import CancelToken

ROBOT_ID = re.compile(r"^[A-Za-z0-9_.:@/-]{1,128}$")


class SessionError(Exception):
    """A request cannot be served for this robot; the message says why and what to do."""


@dataclass(frozen=True)
class ServerEvent:
    """Something the server tells a robot on its ListenServer stream."""

    kind: str  # "region_request" | "found" | "reset" | "info"
    message: str
    action_id: str = ""
    payload: Any = None


class Subscription:
    """One ListenServer stream's inbox: bounded, woken by put() or close(), never polled busily."""

    def __init__(self, maxlen: int = 256):
        self._cond = threading.Condition()
        self._items: deque[ServerEvent] = deque(maxlen=maxlen)
        self.closed = False
        self.dropped = 0

    def put(self, event: ServerEvent) -> None:
        with self._cond:
            if self.closed:
                return
            if len(self._items) == self._items.maxlen:
                self.dropped += 1
            self._items.append(event)
            self._cond.notify_all()

    def close(self) -> None:
        with self._cond:
            self.closed = True
            self._cond.notify_all()

    def get(self, timeout: float) -> ServerEvent | None:
        """The next event; None after ``timeout`` s or once closed (queued events come first)."""
        with self._cond:
            if not self._items and not self.closed:
                self._cond.wait(timeout)
            return self._items.popleft() if self._items else None


@dataclass(eq=False)
class Session:
    """A robot's state on the server. Mutate only while holding :meth:`locked`."""

    robot_id: str
    parsed: Any
    owner: str = ""  # the principal (genmos.server.auth) that created it; only it may use it
    memory_bytes: int = 0  # the estimate of its agent (genmos.server.memory)
    agent: SearchAgent | None = None
    state: str = "pending"  # pending | ready | failed
    message: str = "config accepted: waiting for the first UpdateSearchRegion"
    pending: Action | None = None  # planned, not yet reported finished
    pose: Pose | None = None
    area: Box3D | None = None  # what incoming clouds are cropped to (genmos.server.area)
    announced: set[str] = field(default_factory=set)  # found targets already streamed
    closed: bool = False
    plan_token: CancelToken | None = None  # the running plan's, set while planning
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    _subs: list[Subscription] = field(default_factory=list, repr=False)
    _subs_lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    @contextlib.contextmanager
    def locked(self, timeout: float) -> Iterator[Session]:
        if not self._lock.acquire(timeout=timeout):
            raise SessionError(
                f"robot_id {self.robot_id!r} is busy with another call for more than {timeout:.0f} s; retry later"
            )
        try:
            if self.closed:
                raise SessionError(f"robot_id {self.robot_id!r} was reset: call CreateAgent again")
            yield self
        finally:
            self._lock.release()

    def require_agent(self) -> SearchAgent:
        if self.agent is None:
            if self.state == "failed":
                raise SessionError(
                    f"robot_id {self.robot_id!r} has no agent: creation failed: {self.message}"
                )
            raise SessionError(
                f"robot_id {self.robot_id!r} has no agent yet: send UpdateSearchRegion with its point cloud first"
            )
        return self.agent

    def publish(self, event: ServerEvent) -> None:
        with self._subs_lock:
            subs = list(self._subs)
        for sub in subs:
            sub.put(event)

    def subscriptions(self) -> int:
        with self._subs_lock:
            return len(self._subs)


class SessionRegistry:
    """robot_id -> Session, with bounds on robots and on open ListenServer streams."""

    def __init__(
        self,
        max_sessions: int = 256,
        max_listeners: int = 16,
        max_listeners_per_robot: int = 4,
        max_total_bytes: int | None = None,
    ):
        self._lock = threading.Lock()
        self.max_total_bytes = max_total_bytes
        self._sessions: dict[str, Session] = {}
        self.max_sessions = max_sessions
        self.max_listeners = max_listeners
        self.max_listeners_per_robot = max_listeners_per_robot
        self._listeners = 0

    @staticmethod
    def check_robot_id(robot_id: str) -> str:
        if not robot_id:
            raise SessionError("robot_id: required (a name for the robot, e.g. 'spot-1')")
        if not ROBOT_ID.match(robot_id):
            raise SessionError(
                f"robot_id {robot_id[:64]!r}: expected 1-128 characters from letters, digits and _.:@/-"
            )
        return robot_id

    def create(self, robot_id: str, parsed: Any, owner: str = "", memory_bytes: int = 0) -> Session:
        """A new pending session; replaces a pending or failed one, refuses a live agent."""
        self.check_robot_id(robot_id)
        with self._lock:
            old = self._sessions.get(robot_id)
            if old is not None:
                self._check_owner(old, owner)
            if old is not None and old.state == "ready":
                raise SessionError(
                    f"robot_id {robot_id!r} already has an agent: call Reset first to replace it"
                )
            if old is None and len(self._sessions) >= self.max_sessions:
                raise SessionError(
                    f"the server is full: it already serves {self.max_sessions} robots (genmos serve "
                    "--max-robots): Reset one or start another server"
                )
            if self.max_total_bytes is not None:
                others = sum(s.memory_bytes for s in self._sessions.values() if s is not old)
                if others + memory_bytes > self.max_total_bytes:
                    mib = 1 << 20
                    raise SessionError(
                        f"the server's robots would need about {(others + memory_bytes) / mib:,.0f} "
                        f"MiB together ({memory_bytes / mib:,.0f} MiB for this one), more than its "
                        f"{self.max_total_bytes / mib:,.0f} MiB for all sessions (--max-total-mb): "
                        "Reset a robot, use a smaller octree, or use another server"
                    )
            session = Session(robot_id, parsed, owner=owner, memory_bytes=memory_bytes)
            self._sessions[robot_id] = session
        if old is not None:
            self._retire(old, "the robot's config was replaced by a new CreateAgent")
        return session

    def get(self, robot_id: str, owner: str | None = None) -> Session:
        """The robot's session; with ``owner``, only if that principal created it."""
        self.check_robot_id(robot_id)
        with self._lock:
            session = self._sessions.get(robot_id)
        if session is None:
            raise SessionError(f"robot_id {robot_id!r} is unknown: call CreateAgent first")
        if owner is not None:
            self._check_owner(session, owner)
        return session

    @staticmethod
    def _check_owner(session: Session, owner: str) -> None:
        if not hmac.compare_digest(session.owner, owner):
            raise SessionError(
                f"robot_id {session.robot_id!r} belongs to another client's credential: use "
                "the token or certificate that created it, or another robot_id"
            )

    def remove(self, robot_id: str, timeout: float, owner: str | None = None) -> Session:
        """Forget the robot, wait for its in-flight call, end its streams."""
        session = self.get(robot_id, owner)
        with self._lock:
            if self._sessions.get(robot_id) is session:
                del self._sessions[robot_id]
        self._retire(session, "the session was reset", timeout)
        return session

    def _retire(self, session: Session, why: str, timeout: float = 30.0) -> None:
        token = session.plan_token
        if token is not None:  # stop a running plan: its result would be thrown away
            token.cancel(why)
        got = session._lock.acquire(timeout=timeout)
        session.closed = True
        if got:
            session._lock.release()
        release = getattr(session.agent, "release", None)  # an agent in a worker process
        if release is not None:
            release()
        session.publish(ServerEvent("reset", why))
        with session._subs_lock:
            subs, session._subs = session._subs, []
        for sub in subs:
            sub.close()

    def subscribe(self, session: Session) -> Subscription:
        with self._lock, session._subs_lock:
            if session.closed:
                raise SessionError(
                    f"robot_id {session.robot_id!r} was reset: call CreateAgent again"
                )
            if self._listeners >= self.max_listeners:
                raise SessionError(
                    f"the server already has {self.max_listeners} ListenServer streams open: close one first"
                )
            if len(session._subs) >= self.max_listeners_per_robot:
                raise SessionError(
                    f"robot_id {session.robot_id!r} already has {self.max_listeners_per_robot} "
                    "ListenServer streams open: close one first"
                )
            sub = Subscription()
            session._subs.append(sub)
            self._listeners += 1
            return sub

    def unsubscribe(self, session: Session, sub: Subscription) -> None:
        sub.close()
        with self._lock, session._subs_lock:
            if sub in session._subs:
                session._subs.remove(sub)
            self._listeners -= 1

    @property
    def listeners(self) -> int:
        with self._lock:
            return self._listeners

    def robot_ids(self) -> list[str]:
        with self._lock:
            return sorted(self._sessions)

    def close_all(self) -> None:
        with self._lock:
            sessions, self._sessions = list(self._sessions.values()), {}
        for session in sessions:
            self._retire(session, "the server is stopping", timeout=1.0)
