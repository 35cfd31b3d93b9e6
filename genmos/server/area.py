"""Remote mode's search area and camera: what the server crops clouds to and plans with.

A robot on the wire typically sends everything its sensors have: a whole house for a search
of one room. Points outside the search area are not harmless: with ``occupancy_fill_height``
the space below every obstacle joins the search region, so furniture outside the room pulls
belief mass and viewpoints out of it. The server therefore crops every incoming cloud to the
agent's area and says in its reply how many points it dropped:

- the area is ``region_box`` of the UpdateSearchRegion that builds the agent, else the
  config's area (``area.bounds`` of a mission's agent sections, ``region`` of the echo agent),
  else the bounding box of that first cloud (then nothing of it is dropped);
- the box is inclusive, with no margin: a wall or a floor outside the box cannot hide a point
  of the box from a viewpoint inside it (the box is convex), so cropping loses nothing the
  search can use.

The camera: an agent config without ``search.camera`` is planned with genmos's default
frustum; :func:`agent_camera` says which, so CreateAgent's reply can tell the robot.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from genmos.geometry import Box3D
from genmos.local3d.camera import FrustumCamera


def _box(lo, hi) -> Box3D:
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return Box3D((lo + hi) / 2, hi - lo)


def configured_area(parsed: Any, region_box: Box3D | None = None) -> Box3D | None:
    """The area a parsed agent config (and an optional ``region_box`` override) names, or None
    when only the first point cloud can give it."""
    if region_box is not None:
        return region_box
    from genmos.server.agents import GenmosConfig

    if isinstance(parsed, GenmosConfig):
        bounds = parsed.spec.area.bounds
        return None if bounds is None else _box(bounds.min, bounds.max)
    from genmos.server.echo import EchoConfig

    if isinstance(parsed, EchoConfig):
        return _box(*parsed.region)
    return None


def check_pose_near(pose, area: Box3D | None, field: str = "camera_pose") -> None:
    """Refuse a camera pose far outside the search area (a unit or frame mistake: every later
    plan would fail). "Far" is more than the area's largest side, and at least 10 m, beyond any
    face of the box; without an area yet, only the wire's fixed bound applies."""
    if area is None:
        return
    # scalar math on three floats (numpy's per-call overhead showed in every observation)
    size, lo, hi = area.size.tolist(), area.min.tolist(), area.max.tolist()
    margin = max(10.0, *size)
    p = [float(c) for c in pose.position]
    outside = [max(a - c, 0.0) + max(c - b, 0.0) for a, b, c in zip(lo, hi, p, strict=True)]
    if math.hypot(*outside) > margin:
        position = np.asarray(p)
        from genmos.proto.convert import WireError

        raise WireError(
            f"{field}.position: {np.round(position, 3).tolist()} is {math.hypot(*outside):.1f} m "
            f"outside the search area {describe(area)} (at most {margin:g} m is accepted): send "
            "the pose in the world frame of the area, in metres"
        )


def bounding_box(points: np.ndarray | None) -> Box3D | None:
    """The smallest box holding ``points`` (a flat cloud gets a 1 mm thickness); None if empty."""
    if points is None or not len(points):
        return None
    lo, hi = points.min(axis=0), points.max(axis=0)
    return _box(lo, np.maximum(hi, lo + 1e-3))


def crop(points: np.ndarray | None, area: Box3D | None) -> tuple[np.ndarray | None, int]:
    """``(points inside area, number dropped)``; the box's faces count as inside."""
    if points is None or area is None or not len(points):
        return points, 0
    inside = np.all((points >= area.min) & (points <= area.max), axis=1)
    dropped = int(len(points) - inside.sum())
    return (points if dropped == 0 else points[inside]), dropped


def describe(box: Box3D) -> str:
    lo = ", ".join(f"{v:.2f}" for v in box.min)
    hi = ", ".join(f"{v:.2f}" for v in box.max)
    return f"[{lo}] .. [{hi}] m"


def agent_camera(parsed: Any) -> tuple[FrustumCamera | None, bool]:
    """``(camera the agent plans with, whether it is genmos's default)``; (None, False) for an
    agent without a camera model (the echo agent)."""
    from genmos.server.agents import GenmosConfig

    if not isinstance(parsed, GenmosConfig):
        return None, False
    from genmos.factory import frustum

    return frustum(parsed.spec), parsed.spec.search.camera is None
