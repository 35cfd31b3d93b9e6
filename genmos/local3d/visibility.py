"""The line-of-sight kernel: which voxels of a frustum the camera really sees.

For every voxel (at some level) whose centre lies in the frustum, a 3D DDA (Amanatides & Woo)
walks the voxels between the camera and that centre; the voxel is visible unless one of them is
occupied. One line of sight per voxel makes the result deterministic and complete: no random
rays, no holes at the far plane. The first occupied voxel on a line (a surface) is itself
visible; the camera's own voxel never occludes. The fractional form (:func:`frustum_share`)
walks the lines to the eight octant centres of each voxel instead and gives the share that
are clear: a small target half hidden behind an edge is seen half.

Walking a line per voxel is a loop that numpy cannot express, so this module is compiled with
numba (``parallel=True`` over slabs of the frustum's bounding box). Keep it tiny; the only
other compiled kernel is the view set's :func:`~genmos.local3d.views.node_facing`.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def _clear(occ, c0, c1, c2, i, j, k, surface):
    """True if no occupied voxel lies strictly between the camera at (c0, c1, c2) and voxel (i, j, k)
    on the line to the voxel's centre (:func:`_clear_to` that centre).
    """
    return _clear_to(occ, c0, c1, c2, i + 0.5, j + 0.5, k + 0.5, i, j, k, surface)


@njit(cache=True, inline="always")
def _clear_to(occ, c0, c1, c2, e0, e1, e2, i, j, k, surface):
    """True if no occupied voxel lies on the line from the camera at (c0, c1, c2) to the point
    (e0, e1, e2) of voxel (i, j, k) (voxel units) before the line enters that voxel.

    With ``surface``, an occupied target voxel seen from a camera at or above its layer is also
    seen when the line is blocked only by occupied voxels touching it, or by *top-surface* voxels
    of its own layer (occupied, with free space above): a surface seen at a grazing angle. An
    object resting on a floor or a table top shares the surface's voxel at coarse resolutions,
    and the surface voxels on the way would otherwise hide it from every low viewpoint (under a
    couch, the floor layer blocked every line the camera had). A taller obstacle in that layer
    still blocks (its voxel has occupied space above), and a shelf board still hides what rests
    on it from a camera below it. Free target voxels are never affected.
    """
    n0, n1, n2 = occ.shape
    # the exemptions hold for a camera at or above the target's layer: a board or a table top
    # hides what rests on it from below
    on_surface = (
        surface and c2 >= k and 0 <= i < n0 and 0 <= j < n1 and 0 <= k < n2 and occ[i, j, k]
    )
    x, y, z = int(np.floor(c0)), int(np.floor(c1)), int(np.floor(c2))
    d0, d1, d2 = e0 - c0, e1 - c1, e2 - c2
    s0 = 1 if d0 > 0 else -1
    s1 = 1 if d1 > 0 else -1
    s2 = 1 if d2 > 0 else -1
    inf = np.inf
    t0 = ((x + 1 - c0) / d0 if d0 > 0 else (c0 - x) / -d0) if d0 != 0 else inf
    t1 = ((y + 1 - c1) / d1 if d1 > 0 else (c1 - y) / -d1) if d1 != 0 else inf
    t2 = ((z + 1 - c2) / d2 if d2 > 0 else (c2 - z) / -d2) if d2 != 0 else inf
    e0 = abs(1.0 / d0) if d0 != 0 else inf
    e1 = abs(1.0 / d1) if d1 != 0 else inf
    e2 = abs(1.0 / d2) if d2 != 0 else inf
    steps = abs(i - x) + abs(j - y) + abs(k - z)
    for _ in range(steps):
        if t0 <= t1 and t0 <= t2:
            x += s0
            t0 += e0
        elif t1 <= t2:
            y += s1
            t1 += e1
        else:
            z += s2
            t2 += e2
        if x == i and y == j and z == k:
            return True
        if 0 <= x < n0 and 0 <= y < n1 and 0 <= z < n2 and occ[x, y, z]:
            if on_surface:
                if abs(x - i) <= 1 and abs(y - j) <= 1 and abs(z - k) <= 1:
                    continue
                if z == k and (z + 1 >= n2 or not occ[x, y, z + 1]):
                    continue  # a top-surface voxel of the target's own layer, seen from above
            return False
    return True


@njit(cache=True, inline="always")
def _in_frustum(r, px, py, pz, tan_h, tan_v, near, far):
    """Whether the offset (px, py, pz) from the camera lies in the frustum (``r``: world to camera)."""
    zc = r[2, 0] * px + r[2, 1] * py + r[2, 2] * pz
    if zc < near or zc > far:
        return False
    if abs(r[0, 0] * px + r[0, 1] * py + r[0, 2] * pz) > zc * tan_h:
        return False
    return abs(r[1, 0] * px + r[1, 1] * py + r[1, 2] * pz) <= zc * tan_v


# A frustum box of fewer voxels than this is walked on one thread: waking the thread pool costs
# more than it saves there, and a pool thread that shares its core with another busy process
# makes every small call wait for it.
SERIAL_BELOW = 32_768


def frustum_mask(
    occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, bhi, occlusion, surface=False
):
    """uint8 mask over the box [blo, bhi) of voxels in the frustum (and in line of sight):
    1 seen, 2 seen only through the ``surface`` exemption of :func:`_clear` (a grazing view).

    Args:
        occ: bool occupancy at the chosen level, indexed [x, y, z].
        lo: world position of the grid's minimum corner; vs: voxel size at this level (m).
        cam: camera position (world); rot_wc: world-to-camera rotation (optical frame rows).
        tan_h, tan_v: tangents of the half field of view, horizontal and vertical.
        blo, bhi: the box of voxels to test (the frustum's bounding box, clipped to the grid).
        occlusion: if False, only the frustum test is made.
        surface: see :func:`_clear`.

    Boxes of fewer than :data:`SERIAL_BELOW` voxels run on one thread, larger ones in parallel
    over x slabs; both give the same mask.
    """
    kernel = _frustum_mask_serial if np.prod(bhi - blo) < SERIAL_BELOW else _frustum_mask_parallel
    return kernel(occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, bhi, occlusion, surface)


@njit(cache=True, inline="always")
def _mask_slab(out, a, occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, occlusion, surface):
    """Fill slab ``a`` (x = blo[0] + a) of :func:`frustum_mask`'s output."""
    ny, nz = out.shape[1], out.shape[2]
    c0, c1, c2 = (cam[0] - lo[0]) / vs, (cam[1] - lo[1]) / vs, (cam[2] - lo[2]) / vs
    i = blo[0] + a
    px = lo[0] + (i + 0.5) * vs - cam[0]
    for b in range(ny):
        j = blo[1] + b
        py = lo[1] + (j + 0.5) * vs - cam[1]
        for c in range(nz):
            k = blo[2] + c
            pz = lo[2] + (k + 0.5) * vs - cam[2]
            if not _in_frustum(rot_wc, px, py, pz, tan_h, tan_v, near, far):
                continue
            if not occlusion or _clear(occ, c0, c1, c2, i, j, k, False):
                out[a, b, c] = 1
            elif surface and c2 >= k and occ[i, j, k] and _clear(occ, c0, c1, c2, i, j, k, True):
                out[a, b, c] = 2  # seen only at a grazing angle (the surface exemption)


@njit(cache=True, parallel=True)
def _frustum_mask_parallel(
    occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, bhi, occlusion, surface
):
    out = np.zeros((bhi[0] - blo[0], bhi[1] - blo[1], bhi[2] - blo[2]), dtype=np.uint8)
    for a in prange(out.shape[0]):
        _mask_slab(
            out, a, occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, occlusion, surface
        )
    return out


@njit(cache=True)
def _frustum_mask_serial(
    occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, bhi, occlusion, surface
):
    out = np.zeros((bhi[0] - blo[0], bhi[1] - blo[1], bhi[2] - blo[2]), dtype=np.uint8)
    for a in range(out.shape[0]):
        _mask_slab(
            out, a, occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, occlusion, surface
        )
    return out


# Where a voxel's sub-rays end (voxel units from its minimum corner): the centres of its eight
# octants, a lattice at half the voxel's side. The fractional line of sight judges a voxel by
# the share of these lines that are clear: a small target half hidden behind an edge is then
# seen half, as a detector at that resolution would (one line to the centre says all or none).
SUB_RAY_ENDS = np.array(
    [[a, b, c] for a in (0.25, 0.75) for b in (0.25, 0.75) for c in (0.25, 0.75)]
)


def frustum_share(occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, bhi, surface=False):
    """The fractional form of :func:`frustum_mask` over the box [blo, bhi): per voxel whose
    centre is in the frustum, the share (float32 in [0, 1]) of its :data:`SUB_RAY_ENDS` lines
    that are clear (0 outside the frustum or hidden), and a bool per voxel: seen only through
    the ``surface`` exemption of :func:`_clear_to` (no line is clear without it). With
    ``surface``, a voxel the exemption applies to counts the lines clear with it. Same box rule
    and threading as :func:`frustum_mask`.
    """
    parallel = np.prod(bhi - blo) >= SERIAL_BELOW
    kernel = _frustum_share_parallel if parallel else _frustum_share_serial
    return kernel(
        occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, bhi, surface, SUB_RAY_ENDS
    )


@njit(cache=True, inline="always")
def _share_slab(
    out, graze, a, occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, surface, ends
):
    """Fill slab ``a`` (x = blo[0] + a) of :func:`frustum_share`'s outputs."""
    ny, nz = out.shape[1], out.shape[2]
    n = ends.shape[0]
    c0, c1, c2 = (cam[0] - lo[0]) / vs, (cam[1] - lo[1]) / vs, (cam[2] - lo[2]) / vs
    i = blo[0] + a
    px = lo[0] + (i + 0.5) * vs - cam[0]
    for b in range(ny):
        j = blo[1] + b
        py = lo[1] + (j + 0.5) * vs - cam[1]
        for c in range(nz):
            k = blo[2] + c
            pz = lo[2] + (k + 0.5) * vs - cam[2]
            if not _in_frustum(rot_wc, px, py, pz, tan_h, tan_v, near, far):
                continue
            clear = 0
            for s in range(n):
                e0, e1, e2 = i + ends[s, 0], j + ends[s, 1], k + ends[s, 2]
                if _clear_to(occ, c0, c1, c2, e0, e1, e2, i, j, k, False):
                    clear += 1
            if surface and c2 >= k and occ[i, j, k]:
                # a surface voxel: its lower octants lie in the surface's own layer, so the
                # exemption counts for every line (as it does for the centre's); seen only
                # through it, the voxel is grazing
                relaxed = 0
                for s in range(n):
                    e0, e1, e2 = i + ends[s, 0], j + ends[s, 1], k + ends[s, 2]
                    if _clear_to(occ, c0, c1, c2, e0, e1, e2, i, j, k, True):
                        relaxed += 1
                graze[a, b, c] = clear == 0 and relaxed > 0
                clear = relaxed
            out[a, b, c] = clear / n


@njit(cache=True, parallel=True)
def _frustum_share_parallel(
    occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, bhi, surface, ends
):
    shape = (bhi[0] - blo[0], bhi[1] - blo[1], bhi[2] - blo[2])
    out = np.zeros(shape, dtype=np.float32)
    graze = np.zeros(shape, dtype=np.bool_)
    for a in prange(shape[0]):
        _share_slab(
            out, graze, a, occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, surface, ends
        )
    return out, graze


@njit(cache=True)
def _frustum_share_serial(
    occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, bhi, surface, ends
):
    shape = (bhi[0] - blo[0], bhi[1] - blo[1], bhi[2] - blo[2])
    out = np.zeros(shape, dtype=np.float32)
    graze = np.zeros(shape, dtype=np.bool_)
    for a in range(shape[0]):
        _share_slab(
            out, graze, a, occ, lo, vs, cam, rot_wc, tan_h, tan_v, near, far, blo, surface, ends
        )
    return out, graze


@njit(cache=True)
def lines_clear(occ, lo, vs, cam, targets, surface=False):
    """For each target voxel (K, 3), whether the camera at ``cam`` has a clear line of sight."""
    c0, c1, c2 = (cam[0] - lo[0]) / vs, (cam[1] - lo[1]) / vs, (cam[2] - lo[2]) / vs
    out = np.zeros(targets.shape[0], dtype=np.bool_)
    for n in range(targets.shape[0]):  # compiled; a few targets per call
        out[n] = _clear(occ, c0, c1, c2, targets[n, 0], targets[n, 1], targets[n, 2], surface)
    return out


@njit(cache=True, parallel=True)
def view_table(occ, lo, vs, cams, rots, tan_h, tan_v, near, far, blo, bhi, surface=False):
    """uint8 (V, n) table: row v marks the voxels (flat C order over ``occ``) seen by view v.

    The batched form of :func:`frustum_mask` for many camera poses (``cams`` (V, 3) positions,
    ``rots`` (V, 3, 3) world-to-camera rotations; ``blo``, ``bhi`` (V, 3): each frustum's box of
    voxels, clipped to the grid, as :func:`frustum_boxes` gives), parallel over views.
    """
    n0, n1, n2 = occ.shape
    out = np.zeros((cams.shape[0], n0 * n1 * n2), dtype=np.uint8)
    for v in prange(cams.shape[0]):
        r = rots[v]
        c0, c1, c2 = (cams[v, 0] - lo[0]) / vs, (cams[v, 1] - lo[1]) / vs, (cams[v, 2] - lo[2]) / vs
        for i in range(blo[v, 0], bhi[v, 0]):
            px = lo[0] + (i + 0.5) * vs - cams[v, 0]
            for j in range(blo[v, 1], bhi[v, 1]):
                py = lo[1] + (j + 0.5) * vs - cams[v, 1]
                for k in range(blo[v, 2], bhi[v, 2]):
                    pz = lo[2] + (k + 0.5) * vs - cams[v, 2]
                    if not _in_frustum(r, px, py, pz, tan_h, tan_v, near, far):
                        continue
                    if _clear(occ, c0, c1, c2, i, j, k, surface):
                        out[v, (i * n1 + j) * n2 + k] = 1
    return out


def frustum_boxes(corners, lo, vs, side):
    """Each frustum's box of voxels [blo, bhi) (two (V, 3) int64 arrays), clipped to a grid of
    ``side`` voxels a side: the voxels whose centres can lie in the frustum, from its world
    ``corners`` (V, 8, 3). The box reaches at least half a voxel past every corner."""
    blo = np.floor((corners.min(axis=1) - lo) / vs).astype(np.int64)
    bhi = np.ceil((corners.max(axis=1) - lo) / vs).astype(np.int64) + 1
    return np.clip(blo, 0, side), np.clip(bhi, 0, side)


@njit(cache=True, parallel=True)
def visible_mass(occ, lo, vs, points, mass, near, far, surface=True):
    """For each point (P, 3, world), the sum of ``mass`` (flat C order over ``occ``) over the
    voxels whose centre lies between ``near`` and ``far`` of it with a clear line of sight: what
    a camera there could see by turning, whatever its heading. Parallel over points."""
    n0, n1, n2 = occ.shape
    out = np.zeros(points.shape[0])
    near2, far2 = near * near, far * far
    for p in prange(points.shape[0]):
        c0 = (points[p, 0] - lo[0]) / vs
        c1 = (points[p, 1] - lo[1]) / vs
        c2 = (points[p, 2] - lo[2]) / vs
        total = 0.0
        for i in range(n0):
            dx = lo[0] + (i + 0.5) * vs - points[p, 0]
            for j in range(n1):
                dy = lo[1] + (j + 0.5) * vs - points[p, 1]
                for k in range(n2):
                    m = mass[(i * n1 + j) * n2 + k]
                    if m <= 0.0:
                        continue
                    dz = lo[2] + (k + 0.5) * vs - points[p, 2]
                    d2 = dx * dx + dy * dy + dz * dz
                    if d2 < near2 or d2 > far2:
                        continue
                    if _clear(occ, c0, c1, c2, i, j, k, surface):
                        total += m
        out[p] = total
    return out
