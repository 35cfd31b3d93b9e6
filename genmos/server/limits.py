"""What keeps one client from holding the GenMOS server hostage: admission and plan slots.

- :class:`AdmissionInterceptor` admits GenMOS unary calls while they and the open ListenServer
  streams leave a worker thread free (a call may wait for a robot's lock or a plan slot,
  holding its worker); one more is refused at once, in the protocol's own error form (an OK
  RPC whose reply has ``status = FAILED`` and a "the server is full" message), never a bare
  gRPC error. Health checks are never counted, so they always find a free worker; one more
  worker is kept for Reset, which stops a robot's plan and so must get through a busy server.
  The server sizes its pool from ``--max-robots`` (:func:`default_workers`), so that robots
  up to that bound, each making one call at a time, are never refused.
- :class:`PlanSlots` lets at most ``max_running`` plans compute at once (default: the number
  of cores: more would only share them); others wait in a bounded queue, and give up when
  their call is cancelled or its deadline passes.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Callable, Iterator, Mapping
from typing import Any

import grpc

from genmos import interrupt


class Busy(Exception):
    """The server has no room for this call now; the message says which bound and what to do."""


def default_workers(max_sessions: int, max_listeners: int) -> int:
    """RPC worker threads that hold one unary call per robot and every stream at once, plus
    one for health checks and one for Reset (threads are created only when calls need them)."""
    return max_sessions + max_listeners + 2


def default_plan_slots() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1)


class PlanSlots:
    """A counting semaphore for plans, with a bounded, cancellable wait."""

    def __init__(self, max_running: int, max_waiting: int, max_wait_s: float = 60.0):
        if max_running < 1 or max_waiting < 0:
            raise ValueError(
                f"plan slots: expected max_running >= 1 and max_waiting >= 0, "
                f"got {max_running} and {max_waiting}"
            )
        self.max_running, self.max_waiting, self.max_wait_s = max_running, max_waiting, max_wait_s
        self._cond = threading.Condition()
        self.running = 0
        self.waiting = 0

    @contextlib.contextmanager
    def slot(self, token: interrupt.CancelToken) -> Iterator[None]:
        """Hold a slot for the body; Busy if the queue is full or the wait too long, Cancelled
        if ``token`` is cancelled while waiting."""
        with self._cond:
            if self.running >= self.max_running:
                if self.waiting >= self.max_waiting:
                    raise Busy(
                        f"the server is busy: {self.running} plans running and {self.waiting} "
                        "waiting (the most it allows); retry later"
                    )
                self.waiting += 1
                try:
                    self._wait(token)
                finally:
                    self.waiting -= 1
            self.running += 1
        try:
            yield
        finally:
            with self._cond:
                self.running -= 1
                self._cond.notify()

    def _wait(self, token: interrupt.CancelToken) -> None:
        give_up = min(token.remaining(), self.max_wait_s)
        end = interrupt.CancelToken.after(give_up)
        while self.running >= self.max_running:
            token.check()
            if end.expired():
                raise Busy(
                    f"the server is busy: no plan slot freed within {give_up:.1f} s "
                    f"({self.max_running} plans at once); retry later"
                )
            self._cond.wait(min(0.05, end.remaining()))


class AdmissionInterceptor(grpc.ServerInterceptor):
    """Refuse a GenMOS unary call once ``max_in_flight`` less the ``streams()`` open are in
    progress: the method's reply with ``status = FAILED`` ("the server is full").

    ``replies``: method name (``PlanAction``) -> its reply message class; a method without one
    is refused with RESOURCE_EXHAUSTED (no such method in ``genmos.v1``)."""

    def __init__(
        self,
        max_in_flight: int,
        streams: Callable[[], int] = lambda: 0,
        service_prefix: str = "/genmos.v1.GenMOS/",
        priority: tuple[str, ...] = ("Reset",),
        replies: Mapping[str, Callable[..., Any]] | None = None,
        failed_status: int = 0,
    ):
        self.max_in_flight = max_in_flight
        self.priority = tuple(service_prefix + m for m in priority)
        self.streams = streams
        self.prefix = service_prefix
        self.replies = dict(replies or {})
        self.failed_status = failed_status
        self._lock = threading.Lock()
        self.in_flight = 0
        self.refused = 0

    def intercept_service(self, continuation, handler_call_details):
        handler = continuation(handler_call_details)
        method = handler_call_details.method
        if handler is None or handler.unary_unary is None or not method.startswith(self.prefix):
            return handler
        inner = handler.unary_unary
        reserve = 0 if method in self.priority else 1
        reply_cls = self.replies.get(method.removeprefix(self.prefix))

        def admitted(request, context):
            limit = self.max_in_flight - reserve - self.streams()
            with self._lock:
                full = self.in_flight >= limit
                if full:
                    self.refused += 1
                else:
                    self.in_flight += 1
            if full:
                text = (
                    f"the server is full: {self.in_flight} calls in progress and "
                    f"{self.max_in_flight - reserve - limit} streams open, the most it allows at "
                    "once (genmos serve --max-workers, --max-robots); retry later"
                )
                if reply_cls is None:
                    context.abort(grpc.StatusCode.RESOURCE_EXHAUSTED, text)
                reply = reply_cls(status=self.failed_status, message=text)
                robot_id = getattr(request, "robot_id", "")
                if robot_id and hasattr(reply, "robot_id"):
                    reply.robot_id = robot_id
                return reply
            try:
                return inner(request, context)
            finally:
                with self._lock:
                    self.in_flight -= 1

        return grpc.unary_unary_rpc_method_handler(
            admitted,
            request_deserializer=handler.request_deserializer,
            response_serializer=handler.response_serializer,
        )
