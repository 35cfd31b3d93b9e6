"""Warnings about values that are valid but probably a unit mistake (not errors: they may be
meant). ``genmos validate`` and ``genmos run`` print them; see :func:`warnings_for`.

The units of a mission are metres, seconds and degrees (deg/s); the usual slips are sizes in
centimetres (a target larger than the whole area), angles in radians (``fov_deg: 1.05``,
``turn_speed: 0.87``) and a resolution in centimetres or a whole room per voxel.
"""

from __future__ import annotations

from genmos.mission.schema import Mission

MIN_FOV_DEG = 5.0  # a camera narrower than this is likely radians (60 deg = 1.05 rad)
MAX_RESOLUTION_M = 1.0  # a voxel side beyond this is likely centimetres or a typo
MIN_TURN_DEG_S = 5.0  # a turn speed below this is likely rad/s (0.87 rad/s = 49.8 deg/s)


def _fmt(values) -> str:
    return "[" + ", ".join(f"{v:g}" for v in values) + "]"


def warnings_for(mission: Mission) -> list[str]:
    """One line per suspicious value, ``path: what looks wrong; what it probably should be``."""
    out = []
    s = mission.search
    b = mission.area.bounds
    if b is not None:
        extent = [hi - lo for lo, hi in zip(b.min, b.max)]
        for i, t in enumerate(mission.targets):
            axes = [a for a, size, room in zip("xyz", t.size, extent) if size > room]
            if axes:
                out.append(
                    f"targets[{i}].size: {_fmt(t.size)} m is larger than the area "
                    f"({_fmt(extent)} m) on {', '.join(axes)}; sizes are in metres "
                    "(centimetres?)"
                )
    if s.camera is not None and s.camera.fov_deg < MIN_FOV_DEG:
        out.append(
            f"search.camera.fov_deg: {s.camera.fov_deg:g} deg is a very narrow camera; fov_deg "
            f"is in degrees ({s.camera.fov_deg:g} rad would be "
            f"{s.camera.fov_deg * 57.29577951308232:.3g} deg)"
        )
    resolutions = [("search.resolution", s.resolution)] if s.mode == "local" else []
    if s.hierarchical is not None:
        resolutions.append(
            ("search.hierarchical.local_resolution", s.hierarchical.local_resolution)
        )
    for path, res in resolutions:
        if res > MAX_RESOLUTION_M:
            out.append(
                f"{path}: {res:g} m per voxel is coarser than {MAX_RESOLUTION_M:g} m; the "
                "resolution is in metres (0.1 is 10 cm)"
            )
    turn = s.motion.turn_speed
    if turn < MIN_TURN_DEG_S:
        out.append(
            f"search.motion.turn_speed: {turn:g} deg/s is very slow; turn_speed is in deg/s "
            f"({turn:g} rad/s would be {turn * 57.29577951308232:.3g} deg/s)"
        )
    return out
