"""The error of a file (or dict) that does not validate: every problem found, one line each.

Mission, world and sweep files report all their problems at once, each line starting with the
file and line where it is (``kitchen.yaml:12: targets.0.name: ...``); :class:`Problems` is their
common base, and each kind of file subclasses it with its ``kind``.
"""

from __future__ import annotations


class Problems(ValueError):
    """A ``kind`` of file (or dict) that does not validate; ``errors`` holds one line a problem."""

    kind = "file"

    def __init__(self, errors: list[str], source: str | None = None):
        self.errors = list(errors)
        self.source = source
        head = f"{source}: " if source else ""
        super().__init__(
            head + f"{len(errors)} error(s) in the {self.kind}:\n  " + "\n  ".join(self.errors)
        )
