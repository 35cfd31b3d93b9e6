"""A simulated robot's motion between two camera poses: how long a move takes and where its
camera is on the way (the frames a streaming camera takes while the robot walks and turns).

A move is charged its path's length at the travel speed plus its rotation (the angle between
the two orientations) at the turn speed, the two one after the other in time; on the way, the
camera is modelled as going along the floor path by arc length and turning (a slerp from the
start orientation to the end's) both spread over the whole duration: a simple, honest model of a
robot that walks and turns at once, with the same total time as walking then turning. Pure
functions of poses and numbers, so that every planner's moves are timed and seen alike.
"""

from __future__ import annotations

import math

import numpy as np

from genmos.geometry import Pose

EPS_S = 1e-9  # frames closer than this to the move's end are the end's own frame


def turn_angle(a: Pose, b: Pose) -> float:
    """The rotation angle (rad, 0 to pi) between the orientations of ``a`` and ``b``."""
    dot = abs(float(np.dot(a.quaternion, b.quaternion)))
    return 2.0 * math.acos(min(dot, 1.0))


def move_duration(length_m: float, a: Pose, b: Pose, speed: float, turn_speed: float) -> float:
    """Robot time (s) of a move from ``a`` to ``b`` along a path of ``length_m`` m: the travel
    at ``speed`` (m/s) plus the turn at ``turn_speed`` (rad/s)."""
    return float(length_m) / speed + turn_angle(a, b) / turn_speed


def path_length(path: np.ndarray) -> float:
    """Length (m) of a polyline of (x, y) points (N, 2)."""
    path = np.asarray(path, float).reshape(-1, 2)
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def point_along(path: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """The (x, y) points (K, 2) at ``fraction`` (K,) of the polyline's arc length (0: its
    first point, 1: its last); a polyline of zero length: its first point."""
    path = np.asarray(path, float).reshape(-1, 2)
    fraction = np.clip(np.asarray(fraction, float).reshape(-1), 0.0, 1.0)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    if len(path) < 2 or cum[-1] <= 0.0:
        return np.repeat(path[:1], len(fraction), axis=0)
    s = fraction * cum[-1]
    return np.column_stack([np.interp(s, cum, path[:, 0]), np.interp(s, cum, path[:, 1])])


def slerp(q0: np.ndarray, q1: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """Unit quaternions (K, 4), (x, y, z, w), at ``fraction`` (K,) of the shortest rotation
    from ``q0`` to ``q1``."""
    q0 = np.asarray(q0, float) / np.linalg.norm(q0)
    q1 = np.asarray(q1, float) / np.linalg.norm(q1)
    t = np.asarray(fraction, float).reshape(-1, 1)
    dot = float(np.dot(q0, q1))
    if dot < 0.0:  # q and -q are one orientation: take the short way
        q1, dot = -q1, -dot
    if dot > 1.0 - 1e-9:
        out = q0 + t * (q1 - q0)
    else:
        theta = math.acos(dot)
        out = (np.sin((1.0 - t) * theta) * q0 + np.sin(t * theta) * q1) / math.sin(theta)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def frame_times(duration_s: float, every_s: float) -> np.ndarray:
    """The robot times (s since the move started) of a streaming camera's frames along a move
    of ``duration_s``: every ``every_s``, strictly before the end (the end's frame is the
    move's own). ``ceil(duration / every) - 1`` frames; none when ``every_s`` is 0."""
    if every_s < 0 or not math.isfinite(every_s):
        raise ValueError(f"every_s: expected seconds >= 0, got {every_s!r}")
    if every_s == 0 or duration_s <= EPS_S:
        return np.zeros(0)
    n = max(math.ceil(duration_s / every_s - EPS_S) - 1, 0)
    t = every_s * np.arange(1, n + 1, dtype=float)
    return t[t < duration_s - EPS_S]


def move_frames(
    a: Pose,
    b: Pose,
    path: np.ndarray,
    *,
    speed: float,
    turn_speed: float,
    every_s: float,
    length_m: float | None = None,
) -> list[tuple[float, Pose]]:
    """The intermediate frames of a move from camera pose ``a`` to ``b``: (robot time since the
    move started, camera pose) every ``every_s`` of the move's robot time, strictly before its
    end. ``path``: the floor path's polyline of (x, y) from ``a`` to ``b``; ``length_m``: the
    length charged for it (default the polyline's; a floor's raster path may be charged more
    than the straight polyline drawn for it). The camera goes along ``path`` by arc length, its
    height from ``a``'s to ``b``'s, and turns by slerp, all in proportion to the time."""
    length = path_length(path) if length_m is None else float(length_m)
    duration = move_duration(length, a, b, speed, turn_speed)
    t = frame_times(duration, every_s)
    if len(t) == 0:
        return []
    f = t / duration
    xy = point_along(path, f)
    z = a.position[2] + f * (b.position[2] - a.position[2])
    q = slerp(a.quaternion, b.quaternion, f)
    return [
        (float(ti), Pose(np.array([x, y, zi]), qi))
        for ti, (x, y), zi, qi in zip(t, xy, z, q, strict=True)
    ]
