"""floor_distances (8-connected shortest paths over reachable cells) against a heap-based Dijkstra,
and the topological graph of view positions: node 0 at the robot, nodes on reachable cells,
minimum separation, connected, degree cap, edge costs along the floor, seeded, belief-driven;
and the 2D view set built on it."""

from __future__ import annotations

import heapq
import math
from collections import deque

import numpy as np
import pytest

from genmos.geometry import yaw_pitch_pose
from genmos.global2d.config import GraphConfig2D
from genmos.global2d.fov2d import fan_visible
from genmos.global2d.graph2d import floor_distances, sample_topo_graph
from genmos.global2d.region2d import FINE, SearchRegion2D
from genmos.global2d.views2d import DIRECTIONS_PER_NODE, YAWS, build_views_2d
from genmos.scene import boxes_points

CELL = 0.3


def occupancy_region(
    obstacles: np.ndarray, robot_xy, cell: float = CELL, radius: float = 0.0
) -> SearchRegion2D:
    return SearchRegion2D.from_occupancy_grid(
        obstacles, (0.0, 0.0), cell, robot_xy, robot_radius=radius
    )


def dijkstra_reference(free: np.ndarray, source: tuple[int, int], cell: float) -> np.ndarray:
    """Textbook Dijkstra over the 8-neighbourhood of free cells."""
    dist = np.full(free.shape, np.inf)
    dist[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        d, (i, j) = heapq.heappop(heap)
        if d > dist[i, j]:
            continue
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                a, b = i + di, j + dj
                if (di or dj) and 0 <= a < free.shape[0] and 0 <= b < free.shape[1] and free[a, b]:
                    nd = d + math.hypot(di, dj) * cell
                    if nd < dist[a, b]:
                        dist[a, b] = nd
                        heapq.heappush(heap, (nd, (a, b)))
    return dist


def room_with_wall() -> np.ndarray:
    """20 x 14 cells; a wall at ix = 10 with a gap at the top, and a block of furniture."""
    occ = np.zeros((20, 14), bool)
    occ[10, :11] = True
    occ[3:6, 3:5] = True
    return occ


def test_open_floor_distances_are_octile():
    region = occupancy_region(np.zeros((9, 7), bool), (0.15, 0.15))
    d = floor_distances(region, np.array([[2, 3]]))[0].reshape(region.shape)
    for i in range(9):
        for j in range(7):
            a, b = sorted((abs(i - 2), abs(j - 3)))
            assert d[i, j] == pytest.approx(((b - a) + a * math.sqrt(2)) * CELL)


def test_distances_go_around_a_wall_through_its_gap():
    occ = np.zeros((10, 10), bool)
    occ[5, :9] = True  # a wall with a gap at iy = 9
    region = occupancy_region(occ, (0.15, 0.15), cell=1.0)
    d = floor_distances(region, np.array([[2, 0]]))[0].reshape(region.shape)
    # (2, 0) -> (5, 9): 3 diagonal + 6 straight steps; the same again down to (8, 0)
    assert d[8, 0] == pytest.approx(2 * (6 + 3 * math.sqrt(2)))
    assert d[8, 0] > 6.0  # much longer than the straight line
    assert np.isinf(d[5, 0])  # the wall itself is not floor


@pytest.mark.parametrize("seed", range(4))
def test_distances_match_a_reference_dijkstra_on_random_maps(seed):
    rng = np.random.default_rng(seed)
    occ = rng.random((13, 11)) < 0.25
    occ[0, 0] = False
    region = occupancy_region(occ, (0.15, 0.15))
    free = region.reachable
    sources = np.argwhere(free)[rng.choice(free.sum(), size=3, replace=False)]
    d = floor_distances(region, sources)
    assert d.shape == (3, free.size)
    for k, s in enumerate(sources):
        ref = dijkstra_reference(free, tuple(s), CELL)
        assert np.allclose(d[k].reshape(free.shape), ref, rtol=1e-12, atol=1e-12, equal_nan=False)
        assert np.all(np.isinf(d[k].reshape(free.shape)[~free]))


def connected(neighbors) -> bool:
    seen, todo = {0}, deque([0])
    while todo:
        for j in neighbors[todo.popleft()]:
            if j not in seen:
                seen.add(j)
                todo.append(j)
    return len(seen) == len(neighbors)


def uniform_mass(region: SearchRegion2D) -> np.ndarray:
    m = region.search.astype(float)
    return m / m.sum()


@pytest.mark.parametrize("seed", range(3))
def test_graph_properties(seed):
    occ = room_with_wall()
    robot = np.array([0.45, 0.45])
    region = occupancy_region(occ, robot, radius=0.25)
    config = GraphConfig2D(num_nodes=12, num_candidates=400, min_separation=0.9)
    g = sample_topo_graph(region, uniform_mass(region), robot, config, np.random.default_rng(seed))
    k = len(g)
    assert k == config.num_nodes  # 6 m x 4.2 m holds 12 nodes 0.9 m apart easily
    assert np.allclose(g.positions[0], robot)  # node 0: the robot
    cells, inside = region.cell_of(g.positions)
    assert inside.all() and region.reachable[tuple(cells.T)].all()
    sep = np.linalg.norm(g.positions[:, None] - g.positions[None], axis=2) + np.eye(k) * 1e9
    assert sep.min() >= config.min_separation
    assert connected(g.neighbors)
    for i, ns in enumerate(g.neighbors):
        assert i not in ns
        assert all(i in g.neighbors[j] for j in ns)
        assert len(ns) <= config.degree[1]
    assert g.edges == sorted(
        {(min(i, j), max(i, j)) for i, ns in enumerate(g.neighbors) for j in ns}
    )
    # path lengths: shortest paths along the floor between the nodes' cells
    for i in range(k):
        ref = dijkstra_reference(region.reachable, tuple(cells[i]), CELL)
        assert np.allclose(g.path_length[i], ref[tuple(cells.T)], rtol=1e-12)
    assert np.allclose(g.path_length, g.path_length.T) and np.allclose(np.diag(g.path_length), 0)
    # nodes on either side of the wall: the path is much longer than the straight line
    left, right = np.flatnonzero(cells[:, 0] < 9), np.flatnonzero(cells[:, 0] > 11)
    assert len(left) and len(right)
    i, j = left[0], right[0]
    straight = np.linalg.norm(region.centers(cells[[i]]) - region.centers(cells[[j]]))
    assert g.path_length[i, j] > straight + 0.3


@pytest.mark.parametrize("degree", [(3, 5), (2, 3), (1, 2)])
def test_degree_cap(degree):
    """The cap holds for every node, and the graph stays connected (a spanning tree within the
    cap exists whenever the cap is at least 2)."""
    region = occupancy_region(np.zeros((24, 24), bool), (3.6, 3.6))
    config = GraphConfig2D(num_nodes=20, num_candidates=600, min_separation=0.6, degree=degree)
    for seed in range(4):
        g = sample_topo_graph(
            region, uniform_mass(region), (3.6, 3.6), config, np.random.default_rng(seed)
        )
        assert connected(g.neighbors)
        assert max(len(ns) for ns in g.neighbors) <= degree[1], (
            seed,
            [len(ns) for ns in g.neighbors],
        )


def test_seeded():
    region = occupancy_region(room_with_wall(), (0.45, 0.45), radius=0.25)
    config = GraphConfig2D(num_nodes=8, num_candidates=300)
    mass = uniform_mass(region)
    a = sample_topo_graph(region, mass, (0.45, 0.45), config, np.random.default_rng(5))
    b = sample_topo_graph(region, mass, (0.45, 0.45), config, np.random.default_rng(5))
    c = sample_topo_graph(region, mass, (0.45, 0.45), config, np.random.default_rng(6))
    assert np.array_equal(a.positions, b.positions) and a.neighbors == b.neighbors
    assert not np.array_equal(a.positions, c.positions)


def test_the_best_covered_belief_gets_a_node():
    region = occupancy_region(room_with_wall(), (0.45, 0.45), radius=0.25)
    mass = np.zeros(region.shape)
    mass[17, 10] = 1.0  # all belief in a far corner, behind the wall
    config = GraphConfig2D(num_nodes=5, num_candidates=300, score_radius=1.0)
    g = sample_topo_graph(region, mass, (0.45, 0.45), config, np.random.default_rng(0))
    target = region.centers(np.array([[17, 10]]))[0]
    assert np.linalg.norm(g.positions[1] - target) <= config.score_radius


def test_a_robot_off_the_floor_starts_at_the_nearest_reachable_cell():
    occ = room_with_wall()
    region = occupancy_region(occ, (0.45, 0.45), radius=0.25)
    robot = region.centers(np.array([[4, 3]]))[0]  # inside the furniture block
    assert not region.reachable[4, 3]
    g = sample_topo_graph(
        region, uniform_mass(region), robot, GraphConfig2D(num_nodes=4), np.random.default_rng(0)
    )
    cell, _ = region.cell_of(g.positions[:1])
    assert region.reachable[tuple(cell[0])]
    free = region.centers(np.argwhere(region.reachable))
    assert np.linalg.norm(g.positions[0] - robot) == pytest.approx(
        np.linalg.norm(free - robot, axis=1).min()
    )


def wall_room_graph(num_nodes: int, seed: int):
    """The room with a wall, its region (robot at (0.45, 0.45)) and a uniform-belief graph."""
    occ = room_with_wall()
    region = occupancy_region(occ, (0.45, 0.45), radius=0.25)
    g = sample_topo_graph(
        region,
        uniform_mass(region),
        (0.45, 0.45),
        GraphConfig2D(num_nodes=num_nodes),
        np.random.default_rng(seed),
    )
    return occ, region, g


def test_views_2d_rows_best_views_and_local_cells():
    """ViewSet2D: 8 headings per node plus the camera's view, each row the fan seen from there,
    best views that see a cell when one at that node can, and the local box cells per node."""
    occ, region, g = wall_room_graph(num_nodes=6, seed=1)
    pose = yaw_pitch_pose([0.45, 0.45, 1.0], np.radians(30), np.radians(20))
    views = build_views_2d(g, region, pose, 50.0, 2.0, 0.2, 1.0, np.radians(20), local_extent=1.5)
    k, d = len(g), DIRECTIONS_PER_NODE
    assert len(views.poses) == k * d + 1 and views.current == k * d
    assert views.visible.shape == (k * d + 1, occ.size)
    for v in range(k * d):
        n, yaw = v // d, YAWS[v % d]
        assert views.node_of[v] == n
        assert np.allclose(views.poses[v].position, [*g.positions[n], 1.0])
        assert np.array_equal(
            views.visible[v], fan_visible(region, g.positions[n], yaw, 50.0, 2.0, 0.2).ravel()
        )
        assert views.rows[v] == bytes(views.visible[v].astype(np.uint8))
    cur = fan_visible(region, pose.position, np.radians(30), 50.0, 2.0, 0.2).ravel()
    assert np.array_equal(views.visible[-1], cur) and views.node_of[-1] == 0
    for n in range(k):
        block = views.visible[n * d : (n + 1) * d]
        best = views.best_view[n]
        assert np.all((best >= n * d) & (best < (n + 1) * d))
        seen_here = block.any(axis=0)
        assert np.all(views.visible[best[seen_here], np.flatnonzero(seen_here)])
        c = region.centers()
        square = np.all(np.abs(c - g.positions[n]) <= 0.75, axis=1)
        assert np.array_equal(views.local[n], square) and views.local_rows[n] == bytes(
            square.astype(np.uint8)
        )
    cells = np.array([[3, 4], [19, 13]])
    assert views.flat_index(cells).tolist() == [3 * 14 + 4, 19 * 14 + 13]


def two_rooms(door: float) -> SearchRegion2D:
    """Two 3 m x 3 m rooms side by side, a 0.1 m wall between them with a door of ``door`` m
    centred on y = 1.5 (a cell boundary: no cell centre lies in a door narrower than 0.9 m)."""
    lo, hi = 1.5 - door / 2, 1.5 + door / 2
    walls = [((2.95, 0.0, 0.0), (3.05, lo, 1.2)), ((2.95, hi, 0.0), (3.05, 3.0, 1.2))]
    pts = boxes_points([((0.0, 0.0, -0.05), (6.0, 3.0, 0.0)), *walls], 0.03)
    return SearchRegion2D.from_point_cloud(pts, (1.0, 1.5), CELL, ((0, 0, -0.1), (6, 3, 1.5)))


@pytest.mark.parametrize("door", [0.7, 0.8, 1.2])
def test_paths_go_through_a_door_no_cell_centre_lies_in(door):
    region = two_rooms(door)
    assert region.reachable[15:].any()  # the far room is reachable...
    d = floor_distances(region, np.array([[3, 5]]))[0].reshape(region.shape)
    far = region.reachable.copy()
    far[:11] = False
    assert np.isfinite(d[far]).all()  # ...and so there is a path to every cell of it
    c = region.centers().reshape(region.shape + (2,))
    s = region.centers(np.array([[3, 5]]))[0]
    half = door / 2 - 0.25  # the robot's centre passes within this of the door's middle
    gaps = np.stack([np.full(41, 3.0), 1.5 + np.linspace(-half, half, 41)], axis=1)
    via_door = (
        np.linalg.norm(c[..., None, :] - gaps, axis=-1) + np.linalg.norm(s - gaps, axis=-1)
    ).min(axis=-1)
    straight = np.linalg.norm(c - s, axis=2)
    assert np.all(d[far] >= via_door[far] - 2 * FINE)  # it goes through the door
    assert np.all(d[far] <= 1.0824 * via_door[far] + 0.6)  # octile steps, and around the jambs
    assert np.all(d[region.reachable] >= straight[region.reachable] - 2 * FINE)
    assert np.all(np.isinf(d[~region.reachable]))


def test_fine_distances_in_an_open_room_are_close_to_straight_lines():
    pts = boxes_points([((0.0, 0.0, -0.05), (3.0, 3.0, 0.0))], 0.03)
    region = SearchRegion2D.from_point_cloud(pts, (1.5, 1.5), CELL, ((0, 0, -0.1), (3, 3, 1.5)))
    src = np.array([[2, 7]])
    d = floor_distances(region, src)[0].reshape(region.shape)
    straight = np.linalg.norm(
        region.centers().reshape(region.shape + (2,)) - region.centers(src), axis=2
    )
    r = region.reachable
    assert d[2, 7] == 0.0
    assert np.all(d[r] >= straight[r] - 2 * FINE) and np.all(
        d[r] <= 1.0824 * straight[r] + 2 * FINE
    )


def test_a_graph_across_two_rooms_has_finite_path_lengths():
    region = two_rooms(0.8)
    mass = uniform_mass(region)
    g = sample_topo_graph(
        region, mass, (1.0, 1.5), GraphConfig2D(num_nodes=10), np.random.default_rng(0)
    )
    cells, _ = region.cell_of(g.positions)
    assert (cells[:, 0] > 10).any() and (cells[:, 0] < 10).any()  # nodes in both rooms
    assert np.all(g.path_length < 20.0)  # no "unreachable" 1e6 costs
    assert connected(g.neighbors)


# ----------------------------------------------------------------------------- local boxes
@pytest.mark.parametrize(
    "robot, expected",
    [
        ((2.5, 2.5), (2.5, 2.5)),  # well inside: centred on the robot
        ((0.3, 4.9), (1.6, 3.4)),  # in a corner: pushed in on both axes
        ((4.0, 2.0), (3.4, 2.0)),  # near one wall
    ],
)
def test_local_box_is_shifted_inside_the_area(robot, expected):
    from genmos.global2d.views2d import local_box_center

    c = local_box_center(robot, 3.2, (0.0, 0.0, 0.0), (5.0, 5.0, 1.5))
    assert np.allclose(c, expected)
    assert np.all(c - 1.6 >= -1e-9) and np.all(c + 1.6 <= 5.0 + 1e-9)


def test_local_box_larger_than_the_area_is_centred_on_it():
    from genmos.global2d.views2d import local_box_center

    assert np.allclose(local_box_center((0.2, 1.9), 3.2, (0, 0), (2.0, 2.0)), (1.0, 1.0))
    assert np.allclose(local_box_center((0.2, 1.9), 3.2), (0.2, 1.9))  # no area: unchanged


def test_views_2d_at_two_pitches_are_pitch_major_blocks_per_node():
    occ, region, g = wall_room_graph(num_nodes=4, seed=2)
    pose = yaw_pitch_pose([0.45, 0.45, 1.0], 0.0, np.radians(20))
    pitches = (np.radians(20), np.radians(50))
    views = build_views_2d(g, region, pose, 50.0, 2.0, 0.2, 1.0, pitches, local_extent=1.5)
    k, d = len(g), 2 * DIRECTIONS_PER_NODE
    assert len(views.poses) == k * d + 1
    for v in range(k * d):
        n, tilt, yaw = (
            v // d,
            pitches[(v % d) // DIRECTIONS_PER_NODE],
            YAWS[v % DIRECTIONS_PER_NODE],
        )
        axis = views.poses[v].rotation[:, 2]
        assert views.node_of[v] == n
        assert np.degrees(np.arcsin(-axis[2])) == pytest.approx(np.degrees(tilt))
        assert np.arctan2(axis[1], axis[0]) == pytest.approx(np.arctan2(np.sin(yaw), np.cos(yaw)))
    assert np.all(
        (views.best_view >= (np.arange(k) * d)[:, None])
        & (views.best_view < (np.arange(1, k + 1) * d)[:, None])
    )


def lobby_region() -> SearchRegion2D:
    """An empty 5 m x 5 m area of 0.25 m cells."""
    return SearchRegion2D.from_occupancy_grid(
        np.zeros((20, 20), bool), (0.0, 0.0), 0.25, (2.5, 2.5)
    )


def test_best_box_holds_the_robot_and_the_most_mass():
    from genmos.global2d.views2d import best_box_center

    region = lobby_region()
    centers = region.centers()
    ne = np.all(centers > 4.0, axis=1).astype(float)  # all the mass in the north-east corner
    c = best_box_center((2.8, 2.8), 3.2, region, ne, (0, 0), (5, 5), margin=0.3)
    held = np.all(np.abs(centers - c) <= 1.6, axis=1)
    assert np.all(held[ne > 0])  # pushed towards the corner until it holds all the mass...
    assert c[0] > 3.0 and c[1] > 3.0  # ...(centred on the robot it would miss some)
    assert not np.all(np.all(np.abs(centers - [2.8, 2.8]) <= 1.6, axis=1)[ne > 0])
    assert np.all(np.abs(np.array([2.8, 2.8]) - c) <= 1.3 + 1e-9)
    sw = np.all(centers < 1.0, axis=1).astype(float)  # out of reach from the far corner:
    c = best_box_center((4.5, 4.5), 3.2, region, sw, (0, 0), (5, 5), margin=0.3)
    assert np.all(np.abs(np.array([4.5, 4.5]) - c) <= 1.3 + 1e-9)  # still a box around the robot
    flat = np.ones(len(centers))  # boxes inside the area hold about the same: a near one wins
    c = best_box_center((2.5, 2.5), 3.2, region, flat, (0, 0), (5, 5))
    assert np.linalg.norm(c - [2.5, 2.5]) <= 0.1
