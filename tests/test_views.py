"""ViewSet: the discrete views at the view graph's nodes and the occlusion-aware table rows.

Every row of the table must equal what :meth:`FrustumCamera.visible_volume` says the same pose
sees at the ground level (occlusion included, with the grazing-angle ``surface`` rule the
agent's belief update uses), or, at a coarser planning level, that answer pooled (a planning
voxel seen when all its free ground voxels are); the per-node best view must see a voxel when
any view of the node does.
"""

from __future__ import annotations

import numpy as np
import pytest

from genmos.geometry import look_at
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.view_graph import connect, free_space
from genmos.local3d.views import (
    DIRECTIONS_PER_NODE,
    PITCHES,
    YAWS,
    ViewSet,
    best_view_per_node,
    build_views,
    most_mass_views,
    near_current,
    planning_level,
    view_direction,
)

CAMERA = FrustumCamera(fov=60.0, aspect=1.0, near=0.2, far=2.0)
D = DIRECTIONS_PER_NODE


def wall_scene(size: int, resolution: float) -> tuple[VoxelGrid, OccupancyOctree]:
    """A 3.2 m cube with a wall across x = 1.6..1.8 m, for y in 0.8..2.4 m, up to 2.4 m."""
    grid = VoxelGrid((0.0, 0.0, 0.0), resolution, size)
    occ = OccupancyOctree(grid)
    lo, hi = grid.to_voxel(np.array([[1.6, 0.8, 0.0], [1.79, 2.39, 2.39]]))[0]
    box = np.stack(np.meshgrid(*[np.arange(a, b + 1) for a, b in zip(lo, hi)], indexing="ij"), -1)
    occ.add_voxels(box.reshape(-1, 3))
    return grid, occ


WEST, EAST, SOUTH = [0.9, 1.7, 1.1], [2.9, 1.7, 1.1], [1.7, 0.3, 1.1]


def views_for(grid: VoxelGrid, occ: OccupancyOctree, level: int) -> ViewSet:
    positions = np.array([WEST, EAST, SOUTH])
    graph = connect(positions, (1, 2), occ, free_space(grid, occ, 0.0))
    current = look_at(WEST, [2.0, 1.7, 1.1])
    return build_views(graph, CAMERA, grid, occ, current, level)


@pytest.fixture(scope="module")
def fine():
    grid, occ = wall_scene(16, 0.2)
    return grid, occ, views_for(grid, occ, planning_level(grid))


@pytest.fixture(scope="module")
def coarse():
    grid, occ = wall_scene(32, 0.1)
    return grid, occ, views_for(grid, occ, 1)


def visible_mask(grid, occ, pose, level, surface: bool = True) -> np.ndarray:
    coords = CAMERA.visible_volume(pose, grid, occ, level=level, surface=surface).coords
    side = grid.side(level)
    mask = np.zeros((side,) * 3, dtype=bool)
    mask[tuple(coords.T)] = True
    return mask.ravel()


def test_planning_level_is_the_finest_with_at_most_32_a_side():
    assert [planning_level(VoxelGrid((0, 0, 0), 0.1, s)) for s in (16, 32, 64, 128)] == [0, 0, 1, 2]
    assert planning_level(VoxelGrid((0, 0, 0), 0.1, 64), max_side=16) == 2


def test_rows_equal_the_visible_volume_at_the_ground_level(fine):
    grid, occ, views = fine
    side = grid.side(views.level)
    assert views.visible.shape == (3 * D + 1, side**3)
    assert views.visible.any(axis=1).sum() > 3 * D // 2, "most views see something"
    occupied = occ.dense(views.level).ravel()
    grazing = 0
    for v, pose in enumerate(views.poses):
        truth = visible_mask(grid, occ, pose, views.level)
        assert np.array_equal(views.visible[v], truth), f"view {v} differs from visible_volume"
        assert views.rows[v] == truth.astype(np.uint8).tobytes()
        # the surface rule only adds occupied voxels (seen at a grazing angle); free ones are
        # exactly the strict line-of-sight answer
        strict = visible_mask(grid, occ, pose, views.level, surface=False)
        assert not np.any(strict & ~truth) and not np.any((truth & ~strict) & ~occupied)
        grazing += int((truth & ~strict).sum())
    assert grazing > 0, "the wall must show some grazing-angle surface voxels"


def pooled_by_loops(grid, occ, pose, level) -> np.ndarray:
    """A planning voxel is seen when every free ground voxel in it is (any, if none is free),
    by a loop over the planning voxels of the ground view's answer."""
    seen0 = visible_mask(grid, occ, pose, 0).reshape((grid.side(0),) * 3)
    occ0, k, side = occ.dense(0), 1 << level, grid.side(level)
    out = np.zeros((side,) * 3, dtype=bool)
    for i, j, m in np.argwhere(seen0.reshape(side, k, side, k, side, k).any(axis=(1, 3, 5))):
        block = (slice(i * k, (i + 1) * k), slice(j * k, (j + 1) * k), slice(m * k, (m + 1) * k))
        free = ~occ0[block]
        out[i, j, m] = bool(seen0[block][free].all()) if free.any() else True
    return out.ravel()


def test_rows_at_a_coarse_level_are_the_ground_views_pooled(coarse):
    grid, occ, views = coarse
    assert views.level == 1 and views.visible.shape == (3 * D + 1, grid.side(1) ** 3)
    assert views.visible.any(axis=1).sum() > 3 * D // 2, "most views see something"
    for v, pose in enumerate(views.poses):
        truth = pooled_by_loops(grid, occ, pose, 1)
        assert np.array_equal(views.visible[v], truth), f"view {v} differs from the pooled view"
        assert views.rows[v] == truth.astype(np.uint8).tobytes()


def slab_scene():
    """A 6.4 m cube of 0.1 m voxels (planned at 0.2 m) with a table top: one voxel thick at
    0.7-0.8 m over 2.0-4.0 m x 2.0-4.0 m, so every 0.2 m planning voxel it lies in also holds
    free ground voxels under the board."""
    grid = VoxelGrid((0.0, 0.0, 0.0), 0.1, 64)
    occ = OccupancyOctree(grid)
    ij = np.stack(np.meshgrid(np.arange(20, 40), np.arange(20, 40), indexing="ij"), -1)
    occ.add_voxels(np.column_stack([ij.reshape(-1, 2), np.full(400, 7)]))
    return grid, occ


def test_a_coarse_view_is_charged_only_with_ground_voxels_it_clears():
    """The planner charges a view with the whole mass of every planning voxel its row marks,
    the belief update clears only the ground voxels the camera sees: judged at the coarse
    level, the voxels holding the table top count as seen from above while the free voxels
    under the board stay hidden, and a local search went back to them again and again."""
    grid, occ = slab_scene()
    assert planning_level(grid) == 1
    positions = np.array([[1.2, 3.0, 1.2], [3.0, 1.2, 1.2]])
    graph = connect(positions, (1, 1), occ, free_space(grid, occ, 0.0))
    views = build_views(graph, CAMERA, grid, occ, look_at(positions[0], [3.0, 3.0, 0.75]), 1)
    free0 = ~occ.dense(0).reshape(32, 2, 32, 2, 32, 2)
    coarse_hidden = 0
    for v, pose in enumerate(views.poses):
        seen0 = visible_mask(grid, occ, pose, 0).reshape(32, 2, 32, 2, 32, 2)
        hidden = (free0 & ~seen0).any(axis=(1, 3, 5)).ravel()
        assert not np.any(views.visible[v] & hidden), f"view {v} is charged with hidden voxels"
        coarse_hidden += int((visible_mask(grid, occ, pose, 1) & hidden).sum())
    assert coarse_hidden > 0, "the coarse rule must mark voxels whose ground voxels are hidden"


def test_views_are_every_heading_and_tilt_at_every_node_plus_the_camera(fine):
    grid, occ, views = fine
    assert len(views.poses) == 3 * D + 1 and views.current == 3 * D
    assert D == len(YAWS) * len(PITCHES) == 40
    expected = np.array([view_direction(y, p) for p in PITCHES for y in YAWS])
    for n, position in enumerate([WEST, EAST, SOUTH]):
        block = slice(n * D, (n + 1) * D)
        assert np.all(views.node_of[block] == n)
        assert np.allclose([p.position for p in views.poses[block]], position)
        assert np.allclose(views.directions[block], expected, atol=1e-9)
    for v, pose in enumerate(views.poses):
        assert np.allclose(views.directions[v], pose.rotation[:, 2]), "direction = optical +z"
    assert np.allclose(views.poses[-1].position, WEST) and views.node_of[-1] == 0


def test_a_wall_hides_what_is_behind_it(fine):
    grid, occ, views = fine
    behind = np.array([[2.3, 1.7, 1.1]])  # east of the wall, 1.4 m from the west node
    flat = int(views.flat_index(grid.to_voxel(behind)[0])[0])
    east_facing = next(v for v in range(D) if np.allclose(views.directions[v], [1, 0, 0]))
    assert CAMERA.in_frustum(views.poses[east_facing], grid.center(grid.to_voxel(behind)[0]))[0]
    assert not views.visible[:D, flat].any(), "seen through the wall from the west node"
    assert views.visible[D : 2 * D, flat].any(), "the east node must see it"
    # the same voxel with no wall in the way: the west node sees it
    open_views = build_views(
        views_graph(views), CAMERA, grid, OccupancyOctree(grid), views.poses[-1], 0
    )
    assert open_views.visible[east_facing, flat]


def views_graph(views: ViewSet):
    positions = np.array([views.poses[n * D].position for n in range(len(views.best_view))])
    return connect(positions, (1, 2))


def test_flat_index_matches_the_planning_level_coordinates(coarse):
    grid, occ, views = coarse
    rng = np.random.default_rng(4)
    ground = rng.integers(0, grid.size, (50, 3))
    expected = np.ravel_multi_index(tuple((ground >> 1).T), (grid.side(1),) * 3)
    assert np.array_equal(views.flat_index(ground), expected)


@pytest.mark.parametrize("scene", ["fine", "coarse"])
def test_best_view_sees_a_voxel_whenever_some_view_of_the_node_does(scene, request):
    grid, occ, views = request.getfixturevalue(scene)
    side = grid.side(views.level)
    centers = grid.center(np.argwhere(np.ones((side,) * 3, bool)), views.level)
    for n in range(3):
        best = views.best_view[n]
        assert np.all(views.node_of[best] == n)
        block = views.visible[n * D : (n + 1) * D]
        seen = block.any(axis=0)
        assert np.all(views.visible[best[seen], np.flatnonzero(seen)])
        # a voxel no view sees gets the most aligned view
        unseen = np.flatnonzero(~seen)
        u = centers[unseen] - views.poses[n * D].position
        norm = np.linalg.norm(u, axis=1)
        unseen, u = (
            unseen[norm > 1e-9],
            u[norm > 1e-9] / norm[norm > 1e-9, None],
        )  # not the node's own voxel
        align = views.directions[n * D : (n + 1) * D] @ u.T
        chosen = np.einsum("ij,ij->i", views.directions[best[unseen]], u)
        assert np.allclose(chosen, align.max(axis=0))


def test_most_mass_views_picks_per_node_the_view_that_sees_most_mass(fine):
    _, _, views = fine
    rng = np.random.default_rng(3)
    mass = rng.random(views.visible.shape[1])
    looks = most_mass_views(views.visible, mass, 3)
    for n, v in enumerate(looks):
        seen = [float(views.visible[u] @ mass) for u in range(n * D, (n + 1) * D)]
        assert v // D == n and float(views.visible[v] @ mass) == pytest.approx(max(seen))


def test_a_turn_in_place_never_looks_again_where_the_camera_looks(fine):
    _, _, views = fine
    near = near_current(views)
    here = int(views.node_of[views.current])
    # the views marked are exactly those of the current node within 20 degrees of its axis
    cos = views.directions[: views.current] @ views.directions[views.current]
    expected = (views.node_of[: views.current] == here) & (cos > np.cos(np.radians(20.0)))
    assert near.any() and np.array_equal(near, expected)
    # mass only where the camera already looks: the turn in place must pick another view
    mass = views.visible[views.current].astype(float)
    looks = most_mass_views(views.visible, mass, 3, exclude=near)
    assert not near[looks[here]]
    assert most_mass_views(views.visible, mass, 3)[here] != looks[here]


def test_with_the_find_cone_the_look_is_one_that_can_find_a_detected_target(fine):
    """Once the belief sits on one voxel, every view that sees it sees the same mass: the look
    must be one that has it within its Find cone, or Find would fail from it forever."""
    grid, occ, base = fine
    views = build_views(
        views_graph(base), CAMERA, grid, occ, base.poses[-1], base.level, find_angle_deg=10.0
    )
    node = 0
    block = slice(node * D, (node + 1) * D)
    seen_by = views.visible[block].sum(axis=0)
    centred_by = views.find_visible[block].sum(axis=0)
    candidates = np.flatnonzero((seen_by >= 2) & (centred_by >= 1) & (centred_by < seen_by))
    n_nodes = len(views_graph(base))
    tried = 0
    for voxel in candidates:
        mass = np.zeros(views.visible.shape[1])
        mass[voxel] = 1.0
        plain = most_mass_views(views.visible, mass, n_nodes)[node]
        if views.find_visible[plain, voxel]:
            continue  # the plain choice happens to be centred: not the case under test
        tried += 1
        looks = most_mass_views(views.visible, mass, n_nodes, centred=views.find_visible)[node]
        assert views.visible[plain, voxel]  # without the cone: a view that sees it, off-axis
        assert views.find_visible[looks, voxel]  # with it: one whose Find would count it
    assert tried, "some voxel's plain look must be off-axis for the test to mean anything"


def test_the_cached_look_matrix_scores_views_as_most_mass_views_does(fine):
    """The agent scores looks through the sparse ``look_matrix``; it must pick the same views
    as the dense rule (seen mass plus Find-cone mass), with the same exclusions."""
    _, _, views = fine
    rng = np.random.default_rng(5)
    mass = rng.random(views.visible.shape[1])
    near = near_current(views)
    dense = most_mass_views(views.visible, mass, 3, exclude=near, centred=views.find_visible)
    assert best_view_per_node(views.look_matrix @ mass, 3, exclude=near) == dense
    expected = views.visible[:-1] @ mass + views.find_visible[:-1] @ mass
    assert np.allclose(views.look_matrix @ mass, expected, rtol=1e-5)
    assert np.array_equal(views.seen_by_nodes, views.visible[:-1].any(axis=0))


def _node_facing_brute_force(dirs, positions, d, centers, visible, cos_find):
    """Voxel by voxel: the first view with the highest (alignment + 2 if seen), and the cones."""
    k, n = len(positions), len(centers)
    best = np.zeros((k, n), dtype=np.int64)
    cone = np.zeros((k * d, n), dtype=bool)
    for node in range(k):
        for c in range(n):
            u = centers[c] - positions[node]
            dist = float(np.sqrt(u @ u))
            u = u / max(dist, 1e-9)
            scores = [dirs[node * d + r] @ u + 2.0 * visible[node * d + r, c] for r in range(d)]
            top = max(scores)
            best[node, c] = node * d + next(r for r in range(d) if scores[r] >= top - 1e-12)
            for r in range(d):
                cone[node * d + r, c] = dirs[node * d + r] @ u >= cos_find and dist > 1e-9
    return best, cone


def test_node_facing_matches_brute_force_with_ties_to_the_first_view():
    from genmos.local3d.views import node_facing

    rng = np.random.default_rng(3)
    d, k, n = 6, 3, 200
    axes = rng.normal(size=(d, 3))
    axes[3] = axes[1]  # two views with the same axis: the first must win
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    dirs = np.tile(axes, (k, 1))
    positions = rng.uniform(0, 1, (k, 3))
    centers = rng.uniform(0, 1, (n, 3))
    centers[0] = positions[1]  # a centre at a node: in none of its cones
    visible = rng.random((k * d, n)) < 0.3
    visible[3::d] = visible[1::d]
    cos_find = float(np.cos(np.radians(40.0)))
    best, cone = node_facing(dirs, positions, d, centers, visible, cos_find)
    want_best, want_cone = _node_facing_brute_force(dirs, positions, d, centers, visible, cos_find)
    np.testing.assert_array_equal(best, want_best)
    np.testing.assert_array_equal(cone, want_cone)
    assert not (best % d == 3).any()  # the duplicate of view 1 is never chosen
    assert not cone[d : 2 * d, 0].any()


def test_frustum_boxes_hold_every_voxel_centre_in_the_frustum():
    from genmos.geometry import Pose
    from genmos.local3d.visibility import frustum_boxes

    rng = np.random.default_rng(5)
    grid = VoxelGrid((-0.3, 0.2, 0.0), 0.1, 32)
    side = grid.side(0)
    centers = grid.center(np.argwhere(np.ones((side,) * 3, bool)), 0)
    cams = rng.uniform(-1.0, 4.0, (60, 3))
    poses = [look_at(c, c + rng.normal(size=3)) for c in cams]
    rots = np.array([p.rotation.T for p in poses])
    local = CAMERA.corners(Pose(np.zeros(3)))
    world = np.einsum("cj,vjk->vck", local, rots) + cams[:, None, :]
    blo, bhi = frustum_boxes(world, grid.lo, 0.1, side)
    idx = np.argwhere(np.ones((side,) * 3, bool))
    for v, pose in enumerate(poses):
        inside = CAMERA.in_frustum(pose, centers)
        in_box = np.all((idx >= blo[v]) & (idx < bhi[v]), axis=1)
        assert not np.any(inside & ~in_box), f"view {v}: a voxel in the frustum is outside its box"
