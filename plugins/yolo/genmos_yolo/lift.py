"""Lifting a 2D detection box to a 3D world box with the depth image and the intrinsics.

A 2D box also holds background: the floor or wall behind the object, and whatever lies
around its silhouette. The object is taken to be the nearest depth layer that holds a good
share of the box's pixels:

1. shrink the box (its corners are mostly background) and take the valid depths inside;
2. sort them and cut wherever consecutive depths jump by more than ``gap`` (relative to the
   depth), which splits the pixels into surface layers;
3. keep the nearest layer with at least ``min_fraction`` of the pixels (a few stray near pixels,
   e.g. a table edge, do not win);
4. back-project that layer's pixels and take the box of their central ``trim`` percentiles,
   padded by ``pad``.

All of it is vectorised numpy; the pixel convention is the SDKs' (x = (u - cx) z / fx).
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from genmos.geometry import Box3D, Pose


class LiftParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    shrink: float = Field(
        0.15, ge=0, lt=0.5, description="fraction cut off each side of the 2D box"
    )
    gap: float = Field(
        0.06, gt=0, description="depth jump (m at 1 m, grows with depth) that separates layers"
    )
    min_fraction: float = Field(
        0.2, gt=0, le=1, description="share of the box's pixels the object's layer must hold"
    )
    min_points: int = Field(8, ge=1)
    trim: float = Field(2.0, ge=0, lt=50, description="percentile trimmed at each end of each axis")
    pad: float = Field(0.02, ge=0, description="padding of the 3D box (m)")
    max_depth: float = Field(10.0, gt=0)


def foreground_mask(depths: np.ndarray, gap: float, min_fraction: float) -> np.ndarray:
    """Boolean mask over ``depths`` (1D, valid) of the nearest layer holding ``min_fraction``."""
    n = depths.size
    if n == 0:
        return np.zeros(0, bool)
    order = np.argsort(depths)
    d = depths[order]
    jumps = np.diff(d) > gap * np.maximum(d[:-1], 1.0)
    labels = np.concatenate([[0], np.cumsum(jumps)])  # layer index per sorted depth
    sizes = np.bincount(labels)
    big = np.nonzero(sizes >= min_fraction * n)[0]
    layer = big[0] if big.size else int(np.argmax(sizes))
    mask = np.zeros(n, bool)
    mask[order[labels == layer]] = True
    return mask


def _valid_patch(depth: np.ndarray, xyxy, p: LiftParams):
    """(patch, rows, cols, u0, v0) of the valid depths inside the shrunk 2D box, or None."""
    depth = np.asarray(depth)
    h, w = depth.shape
    x1, y1, x2, y2 = map(float, xyxy)
    dx, dy = (x2 - x1) * p.shrink, (y2 - y1) * p.shrink
    u0, u1 = int(np.clip(np.floor(x1 + dx), 0, w)), int(np.clip(np.ceil(x2 - dx), 0, w))
    v0, v1 = int(np.clip(np.floor(y1 + dy), 0, h)), int(np.clip(np.ceil(y2 - dy), 0, h))
    if u1 <= u0 or v1 <= v0:
        return None
    patch = depth[v0:v1, u0:u1].astype(np.float64)
    vv, uu = np.nonzero(np.isfinite(patch) & (patch > 0) & (patch <= p.max_depth))
    return patch, vv, uu, u0, v0


def has_depth(depth: np.ndarray, xyxy, params: LiftParams | None = None) -> bool:
    """Whether the shrunk 2D box holds at least ``min_points`` valid depths (else the object
    is beyond the depth camera's range, or the box is empty)."""
    p = params or LiftParams()
    got = _valid_patch(depth, xyxy, p)
    return got is not None and got[1].size >= p.min_points


def lift_box(
    depth: np.ndarray, K: np.ndarray, pose: Pose, xyxy, params: LiftParams | None = None
) -> Box3D | None:
    """The world box of the object inside the 2D box ``xyxy`` (pixels), or None without depth."""
    p = params or LiftParams()
    got = _valid_patch(depth, xyxy, p)
    if got is None:
        return None
    patch, vv, uu, u0, v0 = got
    if vv.size < p.min_points:
        return None
    z = patch[vv, uu]
    keep = foreground_mask(z, p.gap, p.min_fraction)
    if keep.sum() < p.min_points:
        return None
    z, u, v = z[keep], uu[keep] + u0, vv[keep] + v0
    pts = pose.transform(
        np.stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z], axis=1)
    )
    lo, hi = np.percentile(pts, [p.trim, 100 - p.trim], axis=0)
    return Box3D((lo + hi) / 2, np.maximum(hi - lo, 1e-3) + 2 * p.pad)


def ray_boxes(
    K: np.ndarray,
    pose: Pose,
    xyxy,
    size,
    shrink: float = 0.15,
) -> list[Box3D]:
    """World boxes covering where an object of ``size`` (m, its three sides) seen in the 2D box
    ``xyxy`` can be when the depth image has nothing there (beyond the depth camera's range).

    The object's largest extent in the image, ``m`` pixels, is at least its smallest side and
    at most its diagonal, so its distance lies in ``[f min(size) / m, f |size| / m]`` (``f``
    the focal length in pixels). That stretch of the (shrunk) box's rays is cut into pieces as
    long as the object's largest side; each piece's axis-aligned box is one box here, so
    together they follow the rays without the one big box a slanted ray would need."""
    size = np.asarray(size, dtype=np.float64)
    x1, y1, x2, y2 = map(float, xyxy)
    m = max(x2 - x1, y2 - y1)
    if m <= 0 or size.shape != (3,) or np.any(size <= 0):
        return []
    f = float(K[0, 0] + K[1, 1]) / 2
    z_lo, z_hi = f * float(size.min()) / m, f * float(np.linalg.norm(size)) / m
    dx, dy = (x2 - x1) * shrink, (y2 - y1) * shrink
    us = np.array([x1 + dx, x2 - dx, x2 - dx, x1 + dx])
    vs = np.array([y1 + dy, y1 + dy, y2 - dy, y2 - dy])
    pieces = max(1, int(np.ceil((z_hi - z_lo) / float(size.max()))))
    edges = np.linspace(z_lo, z_hi, pieces + 1)
    boxes = []
    for za, zb in zip(edges[:-1], edges[1:], strict=True):
        z = np.repeat([za, zb], 4)
        u, v = np.tile(us, 2), np.tile(vs, 2)
        pts = pose.transform(
            np.stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z], axis=1)
        )
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        boxes.append(Box3D((lo + hi) / 2, np.maximum(hi - lo, 1e-3)))
    return boxes
