"""The 2D field of view: a fan of cells within range and angle, occluded by obstacle cells.

A cell is seen if its centre is within ``[near, far]`` of the camera, within half the field of
view of the heading, and the segment to it crosses no occluder cell before it (the first
occluder on a line is itself seen). The segments are sampled at a quarter cell, all at once.
"""

from __future__ import annotations

import numpy as np

from genmos.global2d.region2d import SearchRegion2D


def fan_visible(region: SearchRegion2D, xy, yaw: float, fov_deg: float, far: float,
                near: float = 0.0) -> np.ndarray:
    """Bool mask [ix, iy] of the cells seen from (x, y) looking along ``yaw`` (rad)."""
    xy = np.asarray(xy, dtype=float)[:2]
    centers = region.centers().reshape(region.shape + (2,))
    d = centers - xy
    dist = np.linalg.norm(d, axis=2)
    ang = np.abs((np.arctan2(d[..., 1], d[..., 0]) - yaw + np.pi) % (2 * np.pi) - np.pi)
    cand = (dist >= near) & (dist <= far) & (ang <= np.radians(fov_deg) / 2)
    cells = np.argwhere(cand)
    if len(cells) == 0:
        return cand
    steps = int(np.ceil(far / (region.cell_size / 4))) + 1
    t = np.linspace(0.0, 1.0, steps)[None, :, None]
    ends = region.centers(cells)
    pts = xy + t * (ends - xy)[:, None, :]  # (K, S, 2)
    idx = np.floor((pts - region.origin) / region.cell_size).astype(np.int64)
    inside = np.all((idx >= 0) & (idx < np.array(region.shape)), axis=2)
    idx = np.where(inside[..., None], idx, 0)
    occl = region.occluders[idx[..., 0], idx[..., 1]] & inside
    own = np.all(idx == cells[:, None, :], axis=2)
    start = np.floor((xy - region.origin) / region.cell_size).astype(np.int64)
    at_start = np.all(idx == start, axis=2)
    blocked = (occl & ~own & ~at_start).any(axis=1)
    out = np.zeros(region.shape, dtype=bool)
    out[tuple(cells[~blocked].T)] = True
    return out
