"""Point clouds a mission gets from outside: a file it names, or what the robot driver returns.

Each reader checks what it got and says where it came from: a file that is not a cloud
(``area.point_cloud: /etc/passwd``), an empty, 0-byte or all-NaN cloud ("the cloud has no
finite points", which would otherwise run silently with an empty map), a corrupt file (named,
not blamed on the robot), and a driver that returns something other than points (a string is
never taken for a path). ``genmos validate`` calls :func:`check_file`; the mission tree calls
:func:`from_file` and :func:`from_driver`; :func:`checked_pose` and :func:`checked_camera` check
the driver's other returns the same way. :func:`from_frame` gives the points a camera frame's
depth image shows (``area.point_cloud: explore``: the map grows from them).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from genmos.geometry import Pose
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.occupancy import PointCloudError, load_points
from genmos.plugins.interfaces import RobotError

SUFFIXES = (".npy", ".pcd", ".ply", ".xyz", ".xyzn", ".xyzrgb", ".pts")


FRAME_VOXEL = 0.05  # m: a frame's points are kept once per voxel of this side


def from_frame(frame, voxel: float = FRAME_VOXEL) -> np.ndarray | None:
    """The world points (N, 3) a frame's depth image shows (one per ``voxel``), or None for a
    frame without depth (a driver that sends none gives explore no map to grow)."""
    from genmos.sim.render import backproject, voxel_downsample

    depth = getattr(frame, "depth", None)
    if depth is None:
        return None
    return voxel_downsample(backproject(depth, np.asarray(frame.intrinsics), frame.pose), voxel)


def _no_points(n_read: int) -> str:
    what = f"{n_read} points read, none finite" if n_read else "no points in it"
    return f"the cloud has no finite points ({what}); give a point cloud of the area"


def from_file(path: str | os.PathLike) -> np.ndarray:
    """The finite (N, 3) points of a cloud file (N >= 1); :class:`PointCloudError` starting with
    the file's path otherwise (missing, not a cloud, corrupt, empty, all NaN)."""
    path = Path(path)
    try:
        is_file = path.is_file()
    except (OSError, ValueError) as exc:  # a name too long, a NUL byte
        raise PointCloudError(f"{path}: not a usable path: {exc}") from None
    if not is_file:
        raise PointCloudError(
            f"{path}: no such file; give a .npy/.pcd/.ply file, 'robot', 'none' or 'explore'"
        )
    if path.suffix.lower() not in SUFFIXES:
        raise PointCloudError(
            f"{path}: not a point cloud file (expected one of {', '.join(SUFFIXES)})"
        )
    if path.stat().st_size == 0:
        raise PointCloudError(f"{path}: the file is empty (0 bytes); {_no_points(0)}")
    try:
        if path.suffix.lower() == ".npy":
            raw = np.load(path, allow_pickle=False)
            n_read = int(raw.shape[0]) if raw.ndim >= 1 else 0
            points = load_points(raw)
        else:
            points = load_points(path)
            n_read = len(points)
    except PointCloudError as exc:
        raise PointCloudError(f"{path}: {str(exc).replace(repr(str(path)), 'the file')}") from None
    except Exception as exc:  # numpy / open3d on a corrupt or foreign file
        raise PointCloudError(
            f"{path}: cannot read a point cloud: {type(exc).__name__}: {exc}"
        ) from None
    if not len(points):
        raise PointCloudError(f"{path}: {_no_points(n_read)}")
    return points


def check_file(path: str | os.PathLike) -> str | None:
    """What :func:`from_file` would refuse, as one message (None: the file is a usable cloud)."""
    try:
        from_file(path)
    except PointCloudError as exc:
        return str(exc)
    return None


def from_driver(
    value: Any, plugin: str, method: str = "point_cloud()", *, require_points: bool = False
) -> np.ndarray:
    """A driver's ``point_cloud()`` return as finite (N, 3) points; :class:`RobotError` naming the
    plugin and method for anything else (a path string, a wrong shape, no finite points when
    ``require_points``: the map of the whole area)."""
    head = f"robot plugin {plugin!r}: {method}"
    if isinstance(value, str | bytes | os.PathLike):
        raise RobotError(
            f"{head} returned a {type(value).__name__}, not an (N, 3) array of world points "
            "(a driver returns points, not a file name)"
        )
    if value is None:
        raise RobotError(f"{head} returned None, not an (N, 3) array of world points")
    try:
        points = load_points(value)
    except (PointCloudError, TypeError, ValueError) as exc:
        raise RobotError(
            f"{head} returned a {type(value).__name__} that is not an (N, 3) array of points: {exc}"
        ) from None
    if require_points and not len(points):
        n = int(np.shape(value)[0]) if np.ndim(value) >= 1 else 0
        raise RobotError(
            f"{head}: {_no_points(n)} (or set area.point_cloud: none with area.bounds to search "
            "without a map)"
        )
    return points


def checked_pose(value: Any, plugin: str, method: str = "camera_pose()") -> Pose:
    if not isinstance(value, Pose):
        raise RobotError(
            f"robot plugin {plugin!r}: {method} returned a {type(value).__name__}, not a Pose"
        )
    return value  # a Pose is finite and normalised by construction


def checked_camera(value: Any, plugin: str) -> FrustumCamera:
    if not isinstance(value, FrustumCamera):
        raise RobotError(
            f"robot plugin {plugin!r}: camera_model() returned a {type(value).__name__}, "
            "not a FrustumCamera"
        )
    return value
