"""Where a run writes: its report folder, from ``--report``, the mission's ``output`` or its name.

A mission's ``name`` is free text (``name: kitchen run 3``); used as a folder name it must stay
one folder inside ``reports/``: :func:`safe_name` keeps letters, digits, ``_ - .`` and spaces and
replaces everything else (path separators, ``..``, control characters) so that ``name: ../../x``
writes ``reports/_.._x``, never outside. ``output`` and ``--report`` name a folder on purpose and
are used as given, but resolved to an absolute path that ``genmos run`` prints.
"""

from __future__ import annotations

import re
from pathlib import Path

_UNSAFE = re.compile(r"[^A-Za-z0-9_.\- ]")
MAX_NAME = 100


def safe_name(name: str) -> str:
    """``name`` as a single, harmless folder name (see the module docstring)."""
    text = _UNSAFE.sub("_", str(name)).strip(" .")[:MAX_NAME].strip(" ")
    return text if text and set(text) != {"."} else "mission"


def report_dir(
    name: str, output: str | None = None, override: str | None = None, cwd: Path | None = None
) -> Path:
    """The absolute report folder: ``override`` (``--report``), else ``output``, else
    ``reports/<safe_name(name)>``; relative paths are taken from ``cwd`` (default: the working
    directory)."""
    base = Path.cwd() if cwd is None else Path(cwd)
    if override:
        chosen = Path(override).expanduser()
    elif output:
        chosen = Path(output).expanduser()
    else:
        chosen = Path("reports") / safe_name(name)
    return (base / chosen).resolve()


def absolute_file(path: str, base: str | Path) -> str:
    """``path`` made absolute from ``base`` (a mission file's folder); ``ValueError`` with the
    reason for a path the system cannot use (a NUL byte, a name too long)."""
    if "\x00" in path:
        raise ValueError("the path contains a NUL byte")
    p = Path(path)
    try:
        return str(p) if p.is_absolute() else str((Path(base) / p).resolve())
    except OSError as exc:
        raise ValueError(f"not a usable path: {exc.strerror or exc}") from None
