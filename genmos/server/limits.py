"""What keeps one client from holding the GenMOS server hostage: admission and plan slots.

- :class:`AdmissionInterceptor` admits GenMOS unary calls while they and the open ListenServer
  streams leave a worker thread free (a call may wait for a robot's lock or a plan slot,
  holding its worker); one more is refused at once with RESOURCE_EXHAUSTED and a message
  saying so. Health checks are never counted, so they always find a free worker; one more
  worker is kept for Reset, which stops a robot's plan and so must get through a busy server.
- :class:`PlanSlots` lets at most ``max_running`` plans compute at once (default: the number
  of cores: more would only share them); others wait in a bounded queue, and give up when
  their call is cancelled or its deadline passes.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Callable, Iterator

import grpc

from genmos import interrupt


class Busy(Exception):
    """The server has no room for this call now; the message says which bound and what to do."""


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
    progress (RESOURCE_EXHAUSTED)."""

    def __init__(
        self,
        max_in_flight: int,
        streams: Callable[[], int] = lambda: 0,
        service_prefix: str = "/genmos.v1.GenMOS/",
        priority: tuple[str, ...] = ("Reset",),
    ):
        self.max_in_flight = max_in_flight
        self.priority = tuple(service_prefix + m for m in priority)
        self.streams = streams
        self.prefix = service_prefix
        self._lock = threading.Lock()
        self.in_flight = 0

    def intercept_service(self, continuation, handler_call_details):
        handler = continuation(handler_call_details)
        if (
            handler is None
            or handler.unary_unary is None
            or not handler_call_details.method.startswith(self.prefix)
        ):
            return handler
        inner = handler.unary_unary
        reserve = 0 if handler_call_details.method in self.priority else 1

        def admitted(request, context):
            limit = self.max_in_flight - reserve - self.streams()
            with self._lock:
                full = self.in_flight >= limit
                if not full:
                    self.in_flight += 1
            if full:
                context.abort(
                    grpc.StatusCode.RESOURCE_EXHAUSTED,
                    f"the server is busy: {self.in_flight} calls in progress and "
                    f"{self.max_in_flight - reserve - limit} streams open (the most it allows "
                    "at once); "
                    "retry later",
                )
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
