"""Stop requests from signals: SIGINT (Ctrl-C), SIGTERM and SIGHUP as a flag, never an exception.

``genmos run`` installs a :class:`StopRequest` for the whole run. A signal handler that raised
(Python's default KeyboardInterrupt, or the default SIGTERM that kills the process) could land
anywhere: inside the report being written, inside the driver's ``close()``. These handlers only
record the signal; the mission runner polls :attr:`StopRequest.requested` between ticks and ends
the run as interrupted, then the report is written and the robot released as on any other exit.
A second signal (impatient Ctrl-C) is recorded and acknowledged but cannot cut the shutdown
short: the report and the robot's release come first. Pictures are the only optional part; the
report writer skips the remaining ones once a later signal arrives (or, on SIGTERM / SIGHUP,
does not draw them at all).
"""

from __future__ import annotations

import signal
import sys
import threading
from typing import Any

SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")


class StopRequest:
    """The signals received while installed (a context manager; handlers only in the main
    thread, where Python runs them; elsewhere it is a plain flag set by :meth:`request`)."""

    def __init__(self, *, quiet: bool = False):
        self.received: list[str] = []
        self.event = threading.Event()
        self.quiet = quiet
        self._previous: dict[int, Any] = {}

    def request(self, name: str) -> None:
        """Record a stop request (what the handlers call; tests and embedders may too)."""
        self.received.append(name)
        self.event.set()

    @property
    def requested(self) -> bool:
        return self.event.is_set()

    @property
    def name(self) -> str | None:
        """The first signal's name (``SIGTERM``), None if none came."""
        return self.received[0] if self.received else None

    def describe(self) -> str:
        """How the run was stopped, for messages: ``SIGINT (Ctrl-C)``, ``SIGTERM``..."""
        return "SIGINT (Ctrl-C)" if self.name == "SIGINT" else str(self.name)

    def exit_code(self) -> int:
        """128 + the first signal's number (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP)."""
        return 128 + int(getattr(signal, self.name)) if self.name else 0

    def _handle(self, signum: int, frame) -> None:
        name = signal.Signals(signum).name
        first = not self.received
        self.request(name)
        if self.quiet:
            return
        if first:
            note = "stopping: the report will be written and the robot released"
        else:
            note = "already stopping (writing the report, releasing the robot)"
        try:
            print(f"\ngenmos: {name}: {note}", file=sys.stderr, flush=True)
        except (OSError, ValueError, RuntimeError):  # stderr closed or busy: the flag is enough
            pass

    def __enter__(self) -> StopRequest:
        if threading.current_thread() is threading.main_thread():
            for name in SIGNALS:
                signum = getattr(signal, name, None)
                if signum is not None:
                    self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for signum, previous in self._previous.items():
            signal.signal(signum, previous)
        self._previous.clear()
