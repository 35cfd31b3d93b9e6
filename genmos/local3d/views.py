"""ViewSet: the discrete views at the view graph's nodes and what each one sees.

A Move to a node is followed by an implicit Look (paper IV-C). Orientations are discretised
per node (``view_graph.headings`` headings, 8 by default, x 5 tilts), optionally followed by a few *belief looks* per node: axes
aimed where the belief mass in line of sight of that node is (:func:`belief_look_directions`); for each view the occlusion-aware visible volume is computed
once, at a coarse *planning level* (judged from the ground voxels, :func:`pooled_view_table`,
when it is not the ground level), and kept as a byte row over the voxels of that level. The
planner's observation model is then a table look-up: cheap enough for thousands of POUCT
simulations per second, yet it respects occlusion (the reference's planning model ignored it).
The table is rebuilt only when the graph is resampled or the map changes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache, cached_property

import numpy as np
import scipy.sparse
from numba import njit, prange
from scipy.spatial.transform import Rotation

from genmos.geometry import Pose, yaw_pitch_pose
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import DEFAULT_HEADINGS, MAX_HEADINGS
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.view_graph import ViewGraph
from genmos.local3d.visibility import frustum_boxes, lines_clear, view_table
from genmos.planning.protocols import ViewTable

PITCHES = tuple(np.radians([-60.0, -30.0, 0.0, 30.0, 60.0]))  # positive looks down
HEADINGS = DEFAULT_HEADINGS  # view_graph.headings' default


def yaws(headings: int = HEADINGS) -> tuple[float, ...]:
    """The fixed headings of a node's views (rad): ``headings`` evenly spaced from +x (0)."""
    return tuple(np.radians(np.arange(headings) * (360.0 / headings)))


def directions_per_node(headings: int = HEADINGS) -> int:
    """Fixed views per node: every heading at every tilt."""
    return headings * len(PITCHES)


YAWS = yaws()
DIRECTIONS_PER_NODE = directions_per_node()
#: view scores within this relative margin of a node's best are tied (the first view wins)
TIE_RTOL = 1e-9


def check_headings(headings: int) -> int:
    """``headings`` if it is a whole number of headings in [1, :data:`MAX_HEADINGS`]; else a
    ValueError naming ``view_graph.headings`` (a caller building views directly gets the same
    message as a config file)."""
    if isinstance(headings, bool) or not isinstance(headings, (int, np.integer)):
        raise ValueError(
            f"view_graph.headings: expected a whole number of headings, got {headings!r}"
        )
    if not 1 <= headings <= MAX_HEADINGS:
        raise ValueError(
            f"view_graph.headings: expected 1-{MAX_HEADINGS} headings per node, got {headings} "
            f"(today's views use {HEADINGS}; 16 puts a heading between each of them)"
        )
    return int(headings)


def view_direction(yaw: float, pitch: float) -> np.ndarray:
    return np.array([np.cos(yaw) * np.cos(pitch), np.sin(yaw) * np.cos(pitch), -np.sin(pitch)])


def planning_level(grid: VoxelGrid, max_side: int = 32) -> int:
    """The finest level whose grid has at most ``max_side`` cells a side."""
    level = 0
    while grid.side(level) > max_side:
        level += 1
    return level


@dataclass
class ViewSet(ViewTable):
    """Views ``node * D + d`` for the graph's nodes, plus one last view: the current camera pose.

    Attributes:
        poses: camera pose of every view.
        node_of: node index of every view (the current view belongs to the nearest node).
        directions: unit view direction of every view (V, 3).
        visible: bool (V, n_voxels) over the flat voxels of ``level``.
        rows: the same as bytes-like rows (read-only views of ``visible``), one per view (fast
            scalar look-ups in planning).
        best_view: (K, n_voxels) index of the view at each node that best faces each voxel
            (one that sees it if any does, the most aligned otherwise).
    """

    poses: list[Pose]
    node_of: np.ndarray
    directions: np.ndarray
    visible: np.ndarray
    rows: list[bytes]
    best_view: np.ndarray
    level: int
    grid: VoxelGrid
    # visible and within the Find cone of the view axis, 8 cells a byte (np.packbits, little
    # bit order): read as find_visible and find_rows, written with set_find_row
    find_bits: np.ndarray | None = None
    _find_rows: list | None = field(default=None, init=False, repr=False)

    @property
    def find_visible(self) -> np.ndarray | None:
        """Bool (V, n_voxels): what each view holds within its Find cone (a read-only copy
        unpacked from :attr:`find_bits`; :meth:`set_find_row` changes a row)."""
        if self.find_bits is None:
            return None
        out = _unpack(self.find_bits, self.visible.shape[1]).view(bool)
        out.flags.writeable = False
        return out

    @property
    def find_rows(self) -> list | None:
        """:attr:`find_visible` as byte rows (indexed like bytes: the search model's scalar
        look-ups), made the first time they are read: a planner that never reads them (greedy,
        random) never holds a byte per cell."""
        if self._find_rows is None and self.find_bits is not None:
            table = _unpack(self.find_bits, self.visible.shape[1])
            self._find_rows = [memoryview(row).toreadonly() for row in table]
        return self._find_rows

    def set_find_row(self, v: int, row: np.ndarray) -> None:
        """Set view ``v``'s Find cells (bool over the voxels)."""
        row = np.asarray(row, dtype=bool)
        self.find_bits[v] = np.packbits(row, bitorder="little")
        if self._find_rows is not None:
            self._find_rows[v] = bytes(row.view(np.uint8))

    # The node views' rows never change after the build (only the current view's row is
    # refreshed), so what is derived from them is computed once per ViewSet.
    @cached_property
    def look_matrix(self) -> scipy.sparse.csr_matrix:
        """Sparse (node views, voxels): 1 where a view sees a voxel, 2 where it also holds it in
        its Find cone; ``look_matrix @ mass`` is what :func:`most_mass_views` (the dense
        reference) scores. Sparse and cached, because converting the bool table to floats on
        every call cost more than the planning. Built straight from the visible entries: a
        dense float copy of the table (481 views x 32^3) took longer than the rest."""
        vis = self.visible[:-1]
        rows, cols = np.nonzero(vis)
        data = np.ones(len(cols), dtype=np.float32)
        find = self.find_visible
        if find is not None:
            data += find[:-1][rows, cols]
        indptr = np.zeros(len(vis) + 1, dtype=np.int64)
        np.cumsum(vis.sum(axis=1), out=indptr[1:])
        return scipy.sparse.csr_matrix((data, cols, indptr), shape=vis.shape)

    def flat_index(self, ground_coords: np.ndarray) -> np.ndarray:
        """Flat planning-level voxel index of ground voxels (N, 3)."""
        c = np.asarray(ground_coords, dtype=np.int64).reshape(-1, 3) >> self.level
        s = self.grid.side(self.level)
        return (c[:, 0] * s + c[:, 1]) * s + c[:, 2]


def most_mass_views(
    visible: np.ndarray,
    mass: np.ndarray,
    n_nodes: int,
    exclude: np.ndarray | None = None,
    centred: np.ndarray | None = None,
) -> list[int]:
    """Per node, the index of its view (nodes own equal consecutive blocks of ``visible``, the
    last row being the current view) that sees the most of ``mass`` (flat, like a row).
    With ``centred`` (like ``visible``: what each view holds within its Find cone), the mass
    seen near the axis counts twice: of the views that see a detected target, the one that can
    Find it wins (all see the same mass once the belief sits on the target).
    Views where ``exclude`` (bool, one per node view) is set are chosen only if all are."""
    d = (len(visible) - 1) // n_nodes
    seen = (visible[: n_nodes * d] @ mass).astype(float)
    if centred is not None:
        seen += centred[: n_nodes * d] @ mass
    return best_view_per_node(seen, n_nodes, exclude)


def best_view_per_node(
    seen: np.ndarray, n_nodes: int, exclude: np.ndarray | None = None
) -> list[int]:
    """Per node, the index of its view with the highest score ``seen`` (one per node view, nodes
    owning equal consecutive blocks); views where ``exclude`` is set only if all of a node's are.

    Scores within :data:`TIE_RTOL` of a node's best are tied and the first view wins: scores are
    sums of belief mass, whose last bits depend on how the belief is stored (leaves or voxels),
    and a seeded search must not turn another way because of them."""
    seen = np.array(seen, dtype=float)
    d = len(seen) // n_nodes
    if exclude is not None:
        seen[np.asarray(exclude[: n_nodes * d], bool)] = -np.inf
    seen = seen.reshape(n_nodes, d)
    top = seen.max(axis=1, keepdims=True)
    tied = seen >= np.where(np.isfinite(top), top - TIE_RTOL * np.abs(top), top)
    return (np.arange(n_nodes) * d + np.argmax(tied, axis=1)).tolist()


def near_current(views, angle_deg: float = 20.0) -> np.ndarray:
    """Bool per node view: at the current view's node and within ``angle_deg`` of its axis.
    A turn in place to one of these would look again at what was just seen."""
    cur = views.current
    same = (views.node_of[:cur] == views.node_of[cur]) & (
        views.directions[:cur] @ views.directions[cur] > np.cos(np.radians(angle_deg))
    )
    return same


def find_cone(
    directions: np.ndarray, positions: np.ndarray, centers: np.ndarray, angle_deg: float
) -> np.ndarray:
    """Bool (V, n): voxel centres within ``angle_deg`` of each view's axis (views at ``positions``).

    Written as matrix products (axis . (c - p) >= cos * |c - p|) so that no (V, n, 3) array is
    made: with 481 views over 32^3 voxels that array alone was 380 MB. A centre at a view's own
    position is not in its cone."""
    directions = np.asarray(directions, float)
    positions = np.asarray(positions, float)
    centers = np.asarray(centers, float)
    proj = directions @ centers.T - np.einsum("vc,vc->v", directions, positions)[:, None]
    d2 = (
        np.einsum("nc,nc->n", centers, centers)[None, :]
        - 2.0 * positions @ centers.T
        + np.einsum("vc,vc->v", positions, positions)[:, None]
    )
    dist = np.sqrt(np.maximum(d2, 0.0))
    return (proj >= np.cos(np.radians(angle_deg)) * dist) & (dist > 1e-9)


MAX_LOOK_PITCH = max(PITCHES)  # belief looks tilt no further than the fixed views


def belief_look_directions(
    positions: np.ndarray,
    centers: np.ndarray,
    mass: np.ndarray,
    occ: np.ndarray,
    lo: np.ndarray,
    vs: float,
    camera: FrustumCamera,
    m: int,
    candidates: int = 64,
) -> np.ndarray:
    """(K, m, 3) unit view axes per node, aimed where the belief mass is: greedily, the axis
    (toward one of the ``candidates`` heaviest voxels) whose cone of the camera's half field of
    view holds the most ``mass`` (flat over ``centers``, the voxels of the occupancy ``occ``)
    among the voxels in range and in line of sight of the node not covered by an earlier look.
    A node with no mass left repeats its last look (the first: straight ahead along +x). Tilts
    are clipped to :data:`MAX_LOOK_PITCH`. Vectorised per node (a (candidates, voxels) cosine
    matrix); the lines of sight come from the line-of-sight kernel."""
    positions = np.asarray(positions, dtype=np.float64)
    out = np.zeros((len(positions), m, 3))
    out[..., 0] = 1.0
    cos_half = np.cos(np.arctan(min(camera.tan_h, camera.tan_v)))
    nonzero = np.flatnonzero(mass > 0)
    side = occ.shape[0]
    coords = np.stack(np.unravel_index(nonzero, (side,) * 3), axis=1).astype(np.int64)
    for k, p in enumerate(positions):  # K ~ 12 nodes, each vectorised
        offset = centers[nonzero] - p
        dist = np.linalg.norm(offset, axis=1)
        ok = (dist >= max(camera.near, 1e-9)) & (dist <= camera.far)
        if ok.any():
            ok[ok] = lines_clear(occ, lo, vs, p, np.ascontiguousarray(coords[ok]), True)
        u, w = offset[ok] / dist[ok, None], mass[nonzero][ok].astype(np.float64)
        last = out[k, 0].copy()
        for j in range(m):
            if not np.any(w > 0):
                out[k, j] = last
                continue
            top = np.argsort(-w, kind="stable")[:candidates]
            covered = (u[top] @ u.T) >= cos_half  # (candidates, voxels)
            best = top[int(np.argmax(covered.astype(np.float64) @ w))]
            axis = _clip_pitch(u[best])
            w = np.where(u @ axis >= cos_half, 0.0, w)
            out[k, j] = last = axis
    return out


def _clip_pitch(axis: np.ndarray) -> np.ndarray:
    """The unit axis of the same heading tilted at most :data:`MAX_LOOK_PITCH`."""
    pitch = float(np.clip(-np.arcsin(np.clip(axis[2], -1.0, 1.0)), -MAX_LOOK_PITCH, MAX_LOOK_PITCH))
    return view_direction(float(np.arctan2(axis[1], axis[0])), pitch)


@cache
def node_orientations(headings: int = HEADINGS) -> tuple[np.ndarray, np.ndarray]:
    """Quaternions (D, 4) and unit directions (D, 3) of the views at a node, in view order
    (every tilt, every heading of :func:`yaws`). The same at every node: computed once per
    number of headings, not once a node."""
    quats, dirs = [], []
    for pitch in PITCHES:
        for yaw in yaws(headings):
            quats.append(yaw_pitch_pose((0.0, 0.0, 0.0), yaw, pitch).quaternion)
            dirs.append(view_direction(yaw, pitch))
    quats, dirs = np.array(quats), np.array(dirs)
    quats.flags.writeable = dirs.flags.writeable = False
    return quats, dirs


def build_views(
    graph: ViewGraph,
    camera: FrustumCamera,
    grid: VoxelGrid,
    occupancy: OccupancyOctree,
    current_pose: Pose,
    level: int,
    find_angle_deg: float = 90.0,
    looks: np.ndarray | None = None,
    headings: int = HEADINGS,
) -> ViewSet:
    """Compute every view's visible volume at ``level`` (occlusion-aware).

    Each node has ``directions_per_node(headings)`` fixed views (:func:`node_orientations`).
    ``looks`` (K, m, 3): unit axes of m more views at each node (after its fixed ones), e.g.
    :func:`belief_look_directions`; every node then has ``directions_per_node(headings) + m``
    views."""
    side = grid.side(level)
    occ = occupancy.dense(level)
    quats, node_dirs = node_orientations(check_headings(headings))
    d = directions_per_node(headings)
    poses = [Pose(p, q) for p in graph.positions for q in quats]
    node_of = np.repeat(np.arange(len(graph)), d)
    dirs = np.tile(node_dirs, (len(graph), 1))
    # every node has the same d orientations: d rotation matrices, not one per view
    node_rots = Rotation.from_quat([p.quaternion for p in poses[:d]]).as_matrix()
    rots = np.tile(node_rots.transpose(0, 2, 1), (len(graph), 1, 1))
    if looks is not None and looks.shape[1] > 0:
        poses, node_of, dirs, rots, d = _with_looks(graph, poses, dirs, rots, looks, d)
    poses.append(current_pose)
    node_of = np.append(node_of, graph.nearest(current_pose.position))
    dirs = np.vstack([dirs, current_pose.rotation[:, 2]])
    rots = np.concatenate([rots, current_pose.rotation.T[None]])
    cams = np.array([p.position for p in poses])
    local = camera.corners(Pose(np.zeros(3)))  # the camera frame's corners
    world = np.einsum("cj,vjk->vck", local, rots) + cams[:, None, :]
    if level == 0:
        blo, bhi = frustum_boxes(world, grid.lo, grid.voxel_size(level), side)
        table = view_table(
            np.ascontiguousarray(occ),
            grid.lo,
            grid.voxel_size(level),
            cams,
            rots,
            camera.tan_h,
            camera.tan_v,
            camera.near,
            camera.far,
            blo,
            bhi,
            True,
        )
    else:
        table = pooled_view_table(occupancy, grid, level, cams, rots, world, camera)
    visible = table.view(bool)
    centers = grid.center(np.argwhere(np.ones((side,) * 3, bool)), level)
    best, cone = node_facing(
        dirs, np.ascontiguousarray(graph.positions, dtype=np.float64), d, centers, visible,
        float(np.cos(np.radians(find_angle_deg))),
    )  # fmt: skip
    # Rows are read-only views of the tables (indexed like bytes), not copies: the copies were
    # a third of a server session's memory.
    rows = [memoryview(row).toreadonly() for row in table]
    find_visible = np.empty_like(visible)
    np.logical_and(visible[:-1], cone, out=find_visible[:-1])  # the node views
    np.logical_and(
        visible[-1], find_cone(dirs[-1:], cams[-1:], centers, find_angle_deg)[0],
        out=find_visible[-1],
    )  # fmt: skip
    find_bits = np.packbits(find_visible, axis=1, bitorder="little")
    return ViewSet(poses, node_of, dirs, visible, rows, best, level, grid, find_bits)


POOL_VIEWS = 64  # views whose ground-level rows are held at once while pooling them


def pooled_view_table(
    occupancy: OccupancyOctree,
    grid: VoxelGrid,
    level: int,
    cams: np.ndarray,
    rots: np.ndarray,
    corners: np.ndarray,
    camera: FrustumCamera,
) -> np.ndarray:
    """uint8 (V, n) rows over the voxels of ``level`` > 0: a voxel is seen by a view when the
    view sees every free ground voxel inside it (a voxel with none free: when it sees any).

    The planner charges a view with the whole mass of each planning voxel it marks, and the
    belief update clears only the ground voxels the camera sees: a planning voxel judged by
    its centre against the coarse occupancy counts as seen while the ground voxels holding its
    mass (beside a table top, behind a board) stay hidden, so a local search goes back to the
    same views for mass it never clears. Judged from the ground rows, a view is charged only
    with what its update will clear. Views are taken :data:`POOL_VIEWS` at a time, so the
    ground rows held at once stay a few tens of MB whatever the octree's size."""
    occ0 = np.ascontiguousarray(occupancy.dense(0))
    side0, side, k = grid.side(0), grid.side(level), 1 << level
    blo, bhi = frustum_boxes(corners, grid.lo, grid.voxel_size(0), side0)
    out = np.zeros((len(cams), side**3), dtype=np.uint8)
    for a in range(0, len(cams), POOL_VIEWS):
        b = min(a + POOL_VIEWS, len(cams))
        rows = view_table(
            occ0, grid.lo, grid.voxel_size(0), cams[a:b], rots[a:b], camera.tan_h, camera.tan_v,
            camera.near, camera.far, blo[a:b], bhi[a:b], True,
        )  # fmt: skip
        _pool_rows(rows, occ0, blo[a:b], bhi[a:b], k, out[a:b])
    return out


@njit(cache=True, parallel=True)
def _pool_rows(rows, occ0, blo, bhi, k, out):
    """Into ``out`` (V, n) at the level ``k`` ground voxels a side: 1 where a planning voxel
    within the view's frustum box holds a seen ground voxel and every free one is seen (or
    none is free); ``rows`` (V, n0) are the views' ground rows."""
    n1, n2 = occ0.shape[1], occ0.shape[2]
    s1, s2 = n1 // k, n2 // k
    for v in prange(rows.shape[0]):
        for ci in range(blo[v, 0] // k, (bhi[v, 0] + k - 1) // k):
            for cj in range(blo[v, 1] // k, (bhi[v, 1] + k - 1) // k):
                for ck in range(blo[v, 2] // k, (bhi[v, 2] + k - 1) // k):
                    seen, hidden = False, False
                    for a in range(ci * k, ci * k + k):
                        for b in range(cj * k, cj * k + k):
                            for c in range(ck * k, ck * k + k):
                                if rows[v, (a * n1 + b) * n2 + c]:
                                    seen = True
                                elif not occ0[a, b, c]:
                                    hidden = True
                    if seen and not hidden:
                        out[v, (ci * s1 + cj) * s2 + ck] = 1


def _unpack(bits: np.ndarray, n: int) -> np.ndarray:
    """uint8 (V, n) 0/1 of packed rows (np.packbits, little bit order)."""
    return np.unpackbits(bits, axis=1, count=n, bitorder="little")


def _with_looks(graph, poses, dirs, rots, looks, d):
    """The node views with ``looks`` (K, m, 3) appended to each node's block of ``d`` fixed
    ones: (poses, node_of, dirs, rots, views per node)."""
    k, m = looks.shape[:2]
    extra = [
        yaw_pitch_pose(
            graph.positions[n],
            float(np.arctan2(a[1], a[0])),
            float(-np.arcsin(np.clip(a[2], -1.0, 1.0))),
        )
        for n in range(k)
        for a in looks[n]
    ]  # K * m poses (a few dozen)
    extra_rots = np.array([p.rotation.T for p in extra]).reshape(k, m, 3, 3)
    extra_dirs = np.array([p.rotation[:, 2] for p in extra]).reshape(k, m, 3)
    poses = [
        q for n in range(k) for q in (*poses[n * d : (n + 1) * d], *extra[n * m : (n + 1) * m])
    ]
    dirs = np.concatenate([dirs.reshape(k, d, 3), extra_dirs], axis=1).reshape(-1, 3)
    rots = np.concatenate([rots.reshape(k, d, 3, 3), extra_rots], axis=1).reshape(-1, 3, 3)
    return poses, np.repeat(np.arange(k), d + m), dirs, rots, d + m


@njit(cache=True, parallel=True)
def node_facing(dirs, positions, d, centers, visible, cos_find):
    """Per node, the view that best faces each voxel, and each node view's Find cone.

    For node ``k`` (at ``positions[k]``, views ``k * d .. k * d + d - 1`` with unit axes
    ``dirs``) and voxel centre ``c``: ``best[k, c]`` is the view that sees ``c`` with the axis
    most aligned to ``c - p`` (the most aligned of all when none sees it), the first such view
    when several are equally aligned; ``cone[v, c]`` says ``c`` lies within the angle whose
    cosine is ``cos_find`` of view ``v``'s axis (a centre at the node itself is in no cone).
    One pass over the voxels per view, in a fixed order of arithmetic: the same result
    whatever the memory layout (a matrix product's summation order can depend on alignment).
    Parallel over nodes.
    """
    k, n = positions.shape[0], centers.shape[0]
    best = np.empty((k, n), dtype=np.int32)
    cone = np.zeros((k * d, n), dtype=np.bool_)
    for node in prange(k):
        p0, p1, p2 = positions[node, 0], positions[node, 1], positions[node, 2]
        u = np.empty((n, 3))
        at_node = np.empty(n, dtype=np.bool_)
        for c in range(n):
            u0, u1, u2 = centers[c, 0] - p0, centers[c, 1] - p1, centers[c, 2] - p2
            dist = np.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
            s = max(dist, 1e-9)
            u[c, 0], u[c, 1], u[c, 2] = u0 / s, u1 / s, u2 / s
            at_node[c] = dist <= 1e-9
        top = np.full(n, -np.inf)
        arg = np.zeros(n, dtype=np.int32)
        for r in range(d):
            v = node * d + r
            a0, a1, a2 = dirs[v, 0], dirs[v, 1], dirs[v, 2]
            seen, row = visible[v], cone[v]
            for c in range(n):
                cos = a0 * u[c, 0] + a1 * u[c, 1] + a2 * u[c, 2]
                score = cos + 2.0 if seen[c] else cos
                if score > top[c] + 1e-12:  # near-equal alignments: the first view
                    top[c] = score
                    arg[c] = r
                row[c] = cos >= cos_find and not at_node[c]
        for c in range(n):
            best[node, c] = node * d + arg[c]
    return best, cone
