"""How a Find is judged against the truth a simulator knows: within 0.2 m, or a false find.

A search declares a target found at a position (its detection's centre). In simulation the
driver knows where the target really is (``driver.ground_truth()``, the benchmarks' worlds), so
every Find can be checked: one more than :data:`FIND_TOLERANCE_M` from the truth is a
``false find`` (a false detection that led to a Find), never a success. The mission report, the
step log and the benchmarks all judge with :func:`judge_find`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Literal

import numpy as np

FIND_TOLERANCE_M = 0.2  # a Find within this distance of the truth is right
Verdict = Literal["found", "false find"]


def find_error(position, truth) -> float:
    """Distance (m) from a declared position to the true one."""
    return float(np.linalg.norm(np.asarray(position, float) - np.asarray(truth, float)))


def judge_find(position, truth) -> Verdict:
    """``found`` when ``position`` is within :data:`FIND_TOLERANCE_M` of ``truth``, else
    ``false find``."""
    return "found" if find_error(position, truth) <= FIND_TOLERANCE_M else "false find"


def false_finds(found: Mapping[str, object], truth: Mapping[str, object] | None) -> list[str]:
    """The ids of ``found`` (id -> an object with ``position``, or a position) whose Find is
    false against ``truth`` (targets the truth does not know are not judged)."""
    if not truth:
        return []
    out = []
    for oid, f in found.items():
        if oid in truth:
            position = getattr(f, "position", f)
            if judge_find(position, truth[oid]) == "false find":
                out.append(oid)
    return sorted(out)
