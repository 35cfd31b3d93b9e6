"""Small helpers several test modules share: a connected robot driver for a fixture,
``genmos serve`` run as a user runs it, and a plan request run in a background thread."""

from __future__ import annotations

import contextlib
import re
import subprocess
import sys
import threading
import time
from collections.abc import Iterator

from genmos.client import GenMOSClient, GenMOSError


def connected(driver) -> Iterator:
    """A fixture body: ``yield from connected(driver)`` connects it, yields it, closes it."""
    driver.connect()
    yield driver
    driver.close()


@contextlib.contextmanager
def serve_process(*args: str) -> Iterator[tuple[subprocess.Popen, str]]:
    """``genmos serve --port 0 --agent echo --max-workers 4 ARGS`` in a subprocess, once it
    prints its address: (the process, ``127.0.0.1:PORT``); killed on leaving if still running."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "genmos.cli", "serve", "--port", "0", "--agent", "echo"]
        + ["--max-workers", "4", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        m = re.search(r"listening on (127\.0\.0\.1:\d+)", line)
        assert m, (
            f"unexpected first line {line!r}; "
            f"stderr: {proc.stderr.read() if proc.poll() is not None else ''}"
        )
        yield proc, m.group(1)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def plan_in_thread(address: str, rid: str, timeout_s: float = 30) -> tuple[threading.Thread, dict]:
    """PlanAction for ``rid`` on its own client in a daemon thread: (the thread, a dict that gets
    ``action`` or ``error`` and the ``seconds`` it took)."""
    out: dict = {}

    def run():
        t0 = time.monotonic()
        try:
            with GenMOSClient(address, timeout_s=timeout_s) as c:
                out["action"] = c.plan_action(rid)
        except GenMOSError as exc:
            out["error"] = exc
        out["seconds"] = time.monotonic() - t0

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread, out
