"""``genmos bench global``: the time of a global (2D) plan as the area grows.

The area is a tiled lobby (:func:`tiled_lobby`): N x N copies of the ``bench hier`` lobby's
room (its furniture and floor), with walls between the rooms that each have a 1 m door in the
middle, and solid walls around the whole. N = 1, 2, 4, 8 give 25, 100, 400 and 1,600 m^2. The
robot starts where ``bench hier`` starts it (in the south-west room); the target (never seen)
is the bench's cat, with the support prior. One plan is timed after the first observation
(it samples the topological graph), then ``plans`` more after moves to where the planner sent
the robot (Stays are answered with the region's points and timed too).
"""

from __future__ import annotations

import numpy as np

from genmos.scene import boxes_points

ROOM = 5.0  # m: the side of one lobby room
DOOR = 1.0  # m: the width of the door in the middle of each wall between two rooms
SIDES = (1, 2, 4, 8)  # rooms per side: 25, 100, 400, 1600 m^2


def _wall(lo, hi, along: int, door: bool) -> list:
    """One wall box (or two, around a door of DOOR m in its middle, along axis ``along``)."""
    if not door:
        return [(tuple(lo), tuple(hi))]
    mid = (lo[along] + hi[along]) / 2
    a_hi, b_lo = list(hi), list(lo)
    a_hi[along], b_lo[along] = mid - DOOR / 2, mid + DOOR / 2
    return [(tuple(lo), tuple(a_hi)), (tuple(b_lo), tuple(hi))]


def tiled_lobby_boxes(n: int) -> list:
    """The boxes of an ``n`` x ``n`` tiled lobby (see the module docstring)."""
    from genmos.sim.scenarios import lobby

    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"tiled lobby: n (rooms per side) must be an integer >= 1, got {n!r}")
    s = lobby()
    t, h = s.wall_thickness, s.wall_height
    furniture = [b for f in s.furniture for b in f.boxes]
    side = n * ROOM
    boxes = [((-t, -t, -0.05), (side + t, side + t, 0.0))]  # the floor
    for i in range(n):
        for j in range(n):
            off = np.array([i * ROOM, j * ROOM, 0.0])
            boxes += [(tuple(np.add(lo, off)), tuple(np.add(hi, off))) for lo, hi in furniture]
    for k in range(n + 1):  # walls on the lines x = k * ROOM and y = k * ROOM, room by room
        inner = 0 < k < n
        a, b = (
            (k * ROOM - t, k * ROOM + t) if inner else ((-t, 0.0) if k == 0 else (side, side + t))
        )
        for j in range(n):
            lo, hi = j * ROOM, (j + 1) * ROOM
            boxes += _wall((a, lo, 0.0), (b, hi, h), 1, inner)
            boxes += _wall((lo, a, 0.0), (hi, b, h), 0, inner)
    # the corners the outer walls leave open
    for cx in ((-t, 0.0), (side, side + t)):
        for cy in ((-t, 0.0), (side, side + t)):
            boxes.append(((cx[0], cy[0], 0.0), (cx[1], cy[1], h)))
    return boxes


def tiled_lobby(n: int, spacing: float = 0.03) -> tuple[np.ndarray, tuple]:
    """Points (sampled every ``spacing`` m on the boxes' surfaces) and the area box of an
    ``n`` x ``n`` tiled lobby."""
    points = boxes_points(tiled_lobby_boxes(n), spacing)
    return points, ((0.0, 0.0, 0.0), (n * ROOM, n * ROOM, 1.5))
