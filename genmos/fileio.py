"""Writing files so that a reader never sees half of one: :func:`atomic_write_text`.

A report that is being rewritten when the process is stopped (a signal, a full disk, a crash)
must stay either the old file or the new one, never a truncated mix: the text goes to a
temporary file in the same folder, is flushed to disk, and replaces the target with
``os.replace`` (atomic on POSIX and Windows within one file system).
"""

from __future__ import annotations

import os
from pathlib import Path


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (see the module docstring); returns the path. The
    temporary file is removed if anything fails (``OSError`` is raised as is)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w", encoding=encoding) as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise
    return path
