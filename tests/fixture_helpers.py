"""Small helpers several test modules share: a connected robot driver for a fixture, and
``genmos serve`` run as a user runs it."""

from __future__ import annotations

import contextlib
import re
import subprocess
import sys
from collections.abc import Iterator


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
