"""The 2D field of view: a fan of cells within range and angle, occluded by obstacle cells.

A cell is seen if its centre is within ``[near, far]`` of the camera, within half the field of
view of the heading, and the segment to it touches no occluder cell before it (the first
occluder on a line is itself seen; the camera's own cell, or cells if it stands on an edge,
never block). Cells are closed
squares: a segment that passes exactly through the corner between two occluders (a diagonal
wall) is blocked. The cells a segment touches are found exactly, all segments at once: the
cells around every point where it crosses a grid line, and the cell in the middle of every
piece between two crossings (a fixed sampling step would let thin clips of a corner through).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from genmos.geometry import Pose
from genmos.global2d.region2d import SearchRegion2D

if TYPE_CHECKING:
    from genmos.local3d.camera import FrustumCamera

_EPS = 1e-9  # in cells: how close to a grid line a crossing point counts as on it


def heading(pose: Pose) -> float:
    """The heading (rad, from +x) of a camera pose's optical axis: its fan's ``yaw``."""
    f = pose.rotation[:, 2]
    return float(np.arctan2(f[1], f[0]))


def camera_fan(region: SearchRegion2D, camera: FrustumCamera, pose: Pose) -> np.ndarray:
    """Bool mask [ix, iy] of the cells in ``camera``'s 2D field of view from ``pose``: the
    :func:`fan_visible` along the pose's :func:`heading`, over the camera's horizontal field of
    view and its range."""
    hfov = float(np.degrees(2 * np.arctan(camera.tan_h)))
    return fan_visible(region, pose.position[:2], heading(pose), hfov, camera.far, camera.near)


def fan_visible(
    region: SearchRegion2D, xy, yaw: float, fov_deg: float, far: float, near: float = 0.0
) -> np.ndarray:
    """Bool mask [ix, iy] of the cells seen from (x, y) looking along ``yaw`` (rad)."""
    xy = np.asarray(xy, dtype=float)[:2]
    # only the cells whose centres can lie within ``far`` (a cell of margin each side): the
    # work stays the fan's, whatever the area
    shape = np.array(region.shape)
    lo = np.clip(np.floor((xy - far - region.origin) / region.cell_size) - 1, 0, shape)
    hi = np.clip(np.ceil((xy + far - region.origin) / region.cell_size) + 1, 0, shape)
    lo, hi = lo.astype(np.int64), hi.astype(np.int64)
    window = np.stack(
        np.meshgrid(np.arange(lo[0], hi[0]), np.arange(lo[1], hi[1]), indexing="ij"), -1
    )
    d = region.centers(window.reshape(-1, 2)).reshape(window.shape) - xy
    dist = np.linalg.norm(d, axis=2)
    ang = np.abs((np.arctan2(d[..., 1], d[..., 0]) - yaw + np.pi) % (2 * np.pi) - np.pi)
    cand = np.zeros(region.shape, dtype=bool)
    cand[lo[0] : hi[0], lo[1] : hi[1]] = (
        (dist >= near) & (dist <= far) & (ang <= np.radians(fov_deg) / 2)
    )
    cells = np.argwhere(cand)
    if len(cells) == 0 or not region.occluders.any():
        return cand
    p = (xy - region.origin) / region.cell_size  # in cell units
    q = cells + 0.5
    seg = q - p  # (K, 2)
    eps_t = _EPS / np.maximum(
        np.linalg.norm(seg, axis=1, keepdims=True), _EPS
    )  # crossings at the camera
    # t of every crossing of a grid line (x = k, y = k) between the ends, inf past the ends
    n_lines = int(np.ceil(np.abs(seg).max())) + 1
    ts = []
    for axis in (0, 1):
        k = np.floor(np.minimum(p[axis], q[:, axis]))[:, None] + 1 + np.arange(n_lines)[None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (k - p[axis]) / seg[:, axis : axis + 1]
        ts.append(np.where(np.isfinite(t) & (t > eps_t) & (t <= 1), t, np.inf))
    t = np.sort(
        np.concatenate([np.zeros((len(cells), 1)), *ts, np.ones((len(cells), 1))], axis=1), axis=1
    )
    t = t[:, : int(np.isfinite(t).sum(axis=1).max())]
    # cells met: the middle of each piece between crossings, and all cells around each crossing
    finite_t = np.isfinite(t)
    mids = np.where(
        finite_t[:, 1:], (t[:, :-1] + np.where(finite_t[:, 1:], t[:, 1:], 0.0)) / 2, np.nan
    )
    corners = np.where((t > 0) & (t < 1) & finite_t, t, np.nan)
    pts_mid = p + mids[..., None] * seg[:, None, :]
    pts_cross = p + corners[..., None] * seg[:, None, :]
    offsets = np.array([[-_EPS, -_EPS], [-_EPS, _EPS], [_EPS, -_EPS], [_EPS, _EPS]])
    pts = np.concatenate(
        [pts_mid, (pts_cross[:, :, None, :] + offsets).reshape(len(cells), -1, 2)], axis=1
    )
    valid = np.all(np.isfinite(pts), axis=2)
    idx = np.floor(np.where(valid[..., None], pts, -1.0)).astype(np.int64)
    inside = valid & np.all((idx >= 0) & (idx < shape), axis=2)
    idx = np.where(inside[..., None], idx, 0)
    occl = region.occluders[idx[..., 0], idx[..., 1]] & inside
    own = np.all(idx == cells[:, None, :], axis=2)
    starts = np.floor(p + offsets).astype(
        np.int64
    )  # the cells the camera is in (or on the edge of)
    at_start = np.any(np.all(idx[:, :, None, :] == starts[None, None], axis=3), axis=2)
    blocked = (occl & ~own & ~at_start).any(axis=1)
    out = np.zeros(region.shape, dtype=bool)
    out[tuple(cells[~blocked].T)] = True
    return out
