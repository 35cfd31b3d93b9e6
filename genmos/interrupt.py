"""Stopping long work from outside: a cancel flag and a deadline that a plan checks.

A :class:`CancelToken` is handed to running work through a context variable (:func:`scope`),
so the code that starts the work (a gRPC handler, a mission step) and the code that does it (a
planner, deep under an agent's ``plan()``) need no argument threaded through every layer.

- :meth:`CancelToken.cancel` (a Reset, a client that gave up, SIGTERM): the work raises
  :class:`Cancelled` at its next check; its result would be thrown away anyway.
- the deadline (a client's RPC deadline, a mission's remaining time budget): the work stops at
  its next check and returns the best it has (a planner: the best action of its tree so far).

Thread-safe; a token may be cancelled from any thread (e.g. a gRPC termination callback).
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import threading
import time
from collections.abc import Iterator


class Cancelled(Exception):
    """The work was cancelled; the message says by whom."""


class CancelToken:
    """A cancel flag plus an optional deadline on the :func:`time.monotonic` clock."""

    def __init__(self, deadline: float | None = None):
        self._event = threading.Event()
        self.reason = ""
        self.deadline = deadline

    @classmethod
    def after(cls, seconds: float | None) -> CancelToken:
        """A token whose deadline is ``seconds`` from now (None or inf: no deadline)."""
        if seconds is None or math.isinf(seconds):
            return cls()
        return cls(time.monotonic() + max(0.0, float(seconds)))

    def cancel(self, reason: str = "cancelled") -> None:
        if not self._event.is_set():
            self.reason = reason
            self._event.set()

    @property
    def cancelled(self) -> bool:
        return self._event.is_set()

    def remaining(self) -> float:
        """Seconds to the deadline (inf without one, 0 once passed)."""
        if self.deadline is None:
            return math.inf
        return max(0.0, self.deadline - time.monotonic())

    def expired(self) -> bool:
        return self.deadline is not None and time.monotonic() >= self.deadline

    def check(self) -> None:
        """Raise :class:`Cancelled` if cancelled (a passed deadline does not raise)."""
        if self._event.is_set():
            raise Cancelled(self.reason)

    def tighten(self, deadline: float | None) -> None:
        """Keep the earlier of this token's deadline and ``deadline``."""
        if deadline is not None and (self.deadline is None or deadline < self.deadline):
            self.deadline = deadline


_NEVER = CancelToken()
_current: contextvars.ContextVar[CancelToken] = contextvars.ContextVar("genmos_cancel")


def current() -> CancelToken:
    """The token of the work running in this context (a token that never stops if none)."""
    return _current.get(_NEVER)


@contextlib.contextmanager
def scope(token: CancelToken) -> Iterator[CancelToken]:
    """Run the body under ``token``; an enclosing token's deadline and cancel still apply."""
    outer = _current.get(None)
    if outer is not None and outer is not token:
        token.tighten(outer.deadline)
        if outer.cancelled:
            token.cancel(outer.reason)
    reset = _current.set(token)
    try:
        yield token
    finally:
        _current.reset(reset)
