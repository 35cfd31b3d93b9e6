"""Point clouds of box-built furniture, for benchmarks, tests and simulated worlds.

Real robots send point clouds of surfaces; these helpers make the same from axis-aligned boxes
(a table is a top and four legs, a shelf is boards and sides), so every scene in the repository
is a few lines of boxes.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

Box = tuple[tuple[float, float, float], tuple[float, float, float]]  # (min xyz, max xyz)


def box_surface_points(lo, hi, spacing: float = 0.02) -> np.ndarray:
    """Points on the six faces of the box [lo, hi], about ``spacing`` apart."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    n = np.maximum(np.ceil((hi - lo) / spacing).astype(int) + 1, 2)
    axes = [np.linspace(lo[i], hi[i], n[i]) for i in range(3)]
    faces = []
    for axis in range(3):
        others = [a for a in range(3) if a != axis]
        u, v = np.meshgrid(axes[others[0]], axes[others[1]], indexing="ij")
        for value in (lo[axis], hi[axis]):
            face = np.empty((u.size, 3))
            face[:, axis] = value
            face[:, others[0]] = u.ravel()
            face[:, others[1]] = v.ravel()
            faces.append(face)
    return np.concatenate(faces)


def boxes_points(boxes: Iterable[Box], spacing: float = 0.02) -> np.ndarray:
    return np.concatenate([box_surface_points(lo, hi, spacing) for lo, hi in boxes])


def table(
    x: float,
    y: float,
    width: float,
    depth: float,
    height: float,
    top: float = 0.04,
    leg: float = 0.05,
) -> list[Box]:
    """A table centred at (x, y): a top of ``top`` thickness at ``height`` and four legs."""
    x0, x1, y0, y1 = x - width / 2, x + width / 2, y - depth / 2, y + depth / 2
    boxes: list[Box] = [((x0, y0, height - top), (x1, y1, height))]
    for lx in (x0, x1 - leg):
        for ly in (y0, y1 - leg):
            boxes.append(((lx, ly, 0.0), (lx + leg, ly + leg, height - top)))
    return boxes


def shelf(
    x: float,
    y: float,
    width: float,
    depth: float,
    height: float,
    boards: int = 4,
    thick: float = 0.03,
) -> list[Box]:
    """An open shelf centred at (x, y): two sides and ``boards`` horizontal boards."""
    x0, x1, y0, y1 = x - width / 2, x + width / 2, y - depth / 2, y + depth / 2
    boxes: list[Box] = [
        ((x0, y0, 0.0), (x0 + thick, y1, height)),
        ((x1 - thick, y0, 0.0), (x1, y1, height)),
    ]
    for z in np.linspace(0.0, height - thick, boards):
        boxes.append(((x0, y0, float(z)), (x1, y1, float(z) + thick)))
    return boxes


def wall(lo, hi) -> list[Box]:
    return [(tuple(lo), tuple(hi))]
