"""The server's request log: one structured line per RPC, as text or as JSON.

:class:`RequestLogInterceptor` wraps every handler of the server and logs, when the call ends,
the RPC's name, the robot id of the request, the gRPC status code, the reply's genmos status
(SUCCESSFUL / PENDING / FAILED), the milliseconds the handler took and, when the call failed,
its message. A ListenServer stream is logged once, when it ends, with the messages it sent.

Levels: a call that succeeded logs at INFO, an application error (an OK RPC whose reply says
FAILED) at WARNING, a gRPC error code (a handler that raised or aborted, e.g. an authentication
interceptor inside this one) at ERROR; health checks and reflection log at DEBUG. So
``genmos serve --log-level warning`` shows only the calls that failed.

:func:`configure` sets up the process's logging for ``genmos serve``: ``--log-level`` and
``--log-json`` (one JSON object per line, the RPC fields as keys) from
:func:`add_arguments`.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any

import grpc

from genmos.proto import genmos_pb2 as pb

log = logging.getLogger("genmos.server.rpc")

GENMOS_SERVICE = pb.DESCRIPTOR.services_by_name["GenMOS"].full_name
LEVELS = ("debug", "info", "warning", "error")
MAX_MESSAGE_CHARS = 2000  # a failure's message in the log, at most


def _status_name(reply: Any) -> str | None:
    status = getattr(reply, "status", None)
    if not isinstance(status, int):
        return None
    try:
        return pb.Status.Name(status)
    except ValueError:
        return str(status)


def _code_of(context: grpc.ServicerContext) -> grpc.StatusCode | None:
    code = getattr(context, "code", None)  # set by context.abort / set_code
    try:
        value = code() if callable(code) else None
    except Exception:  # noqa: BLE001 - an old grpc without code(): treat as unset
        value = None
    return value if isinstance(value, grpc.StatusCode) else None


class RequestLogInterceptor(grpc.ServerInterceptor):
    """Logs one record per RPC on ``genmos.server.rpc``; the fields are in ``record.rpc``."""

    def __init__(self, logger: logging.Logger = log):
        self.logger = logger

    def intercept_service(self, continuation, handler_call_details):
        handler = continuation(handler_call_details)
        if handler is None:
            return None
        service, _, method = handler_call_details.method.lstrip("/").rpartition("/")
        quiet = service != GENMOS_SERVICE
        if handler.unary_unary is not None:
            return handler._replace(
                unary_unary=self._wrap_unary(handler.unary_unary, method, quiet)
            )
        if handler.unary_stream is not None:
            return handler._replace(
                unary_stream=self._wrap_stream(handler.unary_stream, method, quiet)
            )
        return handler  # no client-streaming RPCs in this service

    def _wrap_unary(self, behavior: Callable, method: str, quiet: bool) -> Callable:
        def wrapper(request, context):
            t0 = time.perf_counter()
            try:
                reply = behavior(request, context)
            except BaseException as exc:
                self._emit(method, request, context, t0, None, quiet, exc)
                raise
            self._emit(method, request, context, t0, reply, quiet, None)
            return reply

        return wrapper

    def _wrap_stream(self, behavior: Callable, method: str, quiet: bool) -> Callable:
        def wrapper(request, context) -> Iterator:
            t0 = time.perf_counter()
            sent, last, error = 0, None, None
            try:
                for message in behavior(request, context):
                    sent += 1
                    last = message
                    yield message
            except BaseException as exc:
                error = exc
                raise
            finally:
                # A stream whose only message is FAILED could not be opened: report its reason.
                first_failed = sent == 1 and _status_name(last) == "FAILED"
                self._emit(
                    method,
                    request,
                    context,
                    t0,
                    last if first_failed else None,
                    quiet,
                    error if not isinstance(error, GeneratorExit) else None,
                    messages=sent,
                )

        return wrapper

    def _emit(self, method, request, context, t0, reply, quiet, exc, messages=None) -> None:
        ms = (time.perf_counter() - t0) * 1000.0
        code = _code_of(context)
        if exc is not None and code in (None, grpc.StatusCode.OK):
            code = grpc.StatusCode.UNKNOWN  # an exception the handler let through
        code = code or grpc.StatusCode.OK
        status = _status_name(reply)
        fields: dict[str, Any] = {
            "rpc": method,
            "robot_id": getattr(request, "robot_id", None),
            "code": code.name,
            "status": status,
            "ms": round(ms, 3),
        }
        if messages is not None:
            fields["messages"] = messages
        failed = code is not grpc.StatusCode.OK or status == "FAILED"
        if failed:
            text = getattr(reply, "message", "") if reply is not None else ""
            if not text:
                details = getattr(context, "details", None)
                try:
                    text = details() if callable(details) else ""
                except Exception:  # noqa: BLE001
                    text = ""
                if isinstance(text, bytes):
                    text = text.decode("utf-8", "replace")
            if not text and exc is not None:
                text = f"{type(exc).__name__}: {exc}"
            fields["error"] = str(text or "")[:MAX_MESSAGE_CHARS]
        if code is not grpc.StatusCode.OK:
            level = logging.ERROR
        elif status == "FAILED":
            level = logging.WARNING
        else:
            level = logging.INFO
        if quiet and not failed:
            level = logging.DEBUG
        if self.logger.isEnabledFor(level):
            self.logger.log(level, format_fields(fields), extra={"rpc": fields})


def _quote(value: Any) -> str:
    text = str(value)
    if text and all(c.isalnum() or c in "-_.:/@" for c in text):
        return text
    return json.dumps(text, ensure_ascii=False)


def format_fields(fields: dict[str, Any]) -> str:
    """``rpc=PlanAction robot_id=spot-1 code=OK status=SUCCESSFUL ms=1.2`` (logfmt; None left out)."""
    return " ".join(f"{k}={_quote(v)}" for k, v in fields.items() if v is not None)


class JsonFormatter(logging.Formatter):
    """One JSON object per record: time, level, logger, msg, and the RPC fields when present."""

    def format(self, record: logging.LogRecord) -> str:
        out: dict[str, Any] = {
            "time": self.formatTime(record, "%Y-%m-%dT%H:%M:%S") + f".{int(record.msecs):03d}",
            "level": record.levelname.lower(),
            "logger": record.name,
        }
        fields = getattr(record, "rpc", None)
        if isinstance(fields, dict):
            out.update({k: v for k, v in fields.items() if v is not None})
        else:
            out["msg"] = record.getMessage()
        if record.exc_info:
            out["exception"] = self.formatException(record.exc_info)
        return json.dumps(out, ensure_ascii=False, default=str)


TEXT_FORMAT = "%(asctime)s %(levelname)s %(name)s %(message)s"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--log-level`` and ``--log-json`` for ``genmos serve``."""
    parser.add_argument(
        "--log-level",
        choices=LEVELS,
        default="info",
        help="least severe log line to show: info logs every call, warning only the failed ones "
        "(default info)",
    )
    parser.add_argument(
        "--log-json",
        action="store_true",
        help="log one JSON object per line (keys: time, level, logger, rpc, robot_id, code, "
        "status, ms, error) instead of text",
    )


def configure(level: str = "info", as_json: bool = False, stream=None) -> logging.Handler:
    """Route the process's log records to ``stream`` (default stderr): genmos's from ``level``
    up, other libraries' (numba, grpc, ...) from WARNING up, so that ``debug`` shows genmos's
    details without a compiler's."""
    handler = logging.StreamHandler(stream or sys.stderr)
    handler.setFormatter(JsonFormatter() if as_json else logging.Formatter(TEXT_FORMAT))
    root = logging.getLogger()
    for old in list(root.handlers):
        root.removeHandler(old)
    root.addHandler(handler)
    value = getattr(logging, level.upper())
    logging.getLogger("genmos").setLevel(value)
    root.setLevel(max(value, logging.WARNING))
    return handler
