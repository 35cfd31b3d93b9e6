"""ChunkedMap against the dense map: the same occupied voxels and the same visibility as an
OccupancyOctree built from the same points on any cube placed on the map (across chunk borders
and negative chunk indices); its resolution does not depend on the area; bad input is refused."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from genmos.bench.hier import CAMERA
from genmos.geometry import yaw_pitch_pose
from genmos.global2d.chunkmap import CHUNK, ChunkedMap
from genmos.local3d.occupancy import OccupancyOctree
from genmos.scene import boxes_points

ANCHOR = (-1.0, 0.5, -0.2)


def scene_points(seed: int) -> np.ndarray:
    """A floor, two walls and random furniture over 6 x 6 m (so chunks of 1.6 m on every side
    of the anchor), plus specks."""
    rng = np.random.default_rng(seed)
    boxes = [
        ((-2.0, -1.0, -0.05), (4.0, 5.0, 0.0)),
        ((-2.0, -1.0, 0.0), (-1.8, 5.0, 1.2)),
        ((3.0, -1.0, 0.0), (3.2, 2.0, 1.2)),
    ]
    for _ in range(5):
        lo = rng.uniform([-1.5, -0.5, 0.0], [2.5, 4.0, 0.8])
        boxes.append((tuple(lo), tuple(lo + rng.uniform(0.1, 0.8, 3))))
    pts = boxes_points(boxes, 0.04)
    return np.concatenate([pts, rng.uniform([-2, -1, -0.1], [4, 5, 1.5], (200, 3))])


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("size", [16, 32])
def test_every_cube_on_the_map_holds_the_dense_maps_voxels(seed, size):
    rng = np.random.default_rng(seed)
    pts = scene_points(seed)
    m = ChunkedMap(ANCHOR, 0.1)
    m.add_points(pts)
    for _ in range(4):
        grid = m.grid(rng.uniform([-2.5, -1.5, -0.5], [2.0, 3.0, 0.5]), size)
        dense = OccupancyOctree(grid)
        dense.add_points(pts)
        assert np.array_equal(m.dense(grid), dense.dense(0))
    # and all together: the occupied voxels are those of one big dense map over everything
    grid = m.grid((-2.5, -1.5, -0.5), 128)
    dense = OccupancyOctree(grid)
    dense.add_points(pts)
    want = dense.occupied_voxels() + np.asarray(grid.offset)
    assert np.array_equal(m.occupied_voxels(), want[np.lexsort(want.T[::-1])])
    assert m.count() == len(want)


@pytest.mark.parametrize("seed", range(2))
def test_a_camera_sees_the_same_voxels_on_the_map_as_on_the_dense_map(seed):
    rng = np.random.default_rng(seed)
    pts = scene_points(seed)
    m = ChunkedMap(ANCHOR, 0.1)
    m.add_points(pts)
    seen = 0
    for _ in range(6):
        grid = m.grid(rng.uniform([-1.5, -0.5, -0.2], [1.0, 2.0, 0.0]), 32)
        dense = OccupancyOctree(grid)
        dense.add_points(pts)
        c = grid.lo + grid.extent * np.array([0.5, 0.1, 0.0]) + [0, 0, 1.0]
        pose = yaw_pitch_pose(c, rng.uniform(0.5, 2.6), np.radians(rng.uniform(10, 40)))
        for surface in (False, True):
            a = CAMERA.visible_volume(pose, grid, dense, surface=surface).coords
            b = CAMERA.visible_volume(pose, grid, m.dense(grid), surface=surface).coords
            assert np.array_equal(a, b)
            seen += len(a)
    assert seen > 1000  # the cameras did see (some stand behind furniture)


@settings(max_examples=40, deadline=None)
@given(
    voxels=st.lists(st.tuples(*[st.integers(-40, 40)] * 3), min_size=0, max_size=60, unique=True),
    lo=st.tuples(*[st.integers(-45, 30)] * 3),
    shape=st.tuples(*[st.integers(0, 40)] * 3),
)
def test_blocks_and_lookups_match_a_set_of_voxels(voxels, lo, shape):
    m = ChunkedMap((0.0, 0.0, 0.0), 0.25)
    v = np.array(voxels, dtype=np.int64).reshape(-1, 3)
    assert m.add_voxels(v) == len(v)
    assert m.add_voxels(v) == 0  # already there
    block = m.block(lo, shape)
    want = np.zeros(shape, bool)
    for p in voxels:
        q = np.subtract(p, lo)
        if np.all((q >= 0) & (q < shape)):
            want[tuple(q)] = True
    assert np.array_equal(block, want)
    probe = np.concatenate([v, v + 1, np.array([[0, 0, 0], [-41, 3, 7]])])
    assert m.is_occupied(probe).tolist() == [tuple(p) in set(voxels) for p in probe.tolist()]
    assert len(m.chunks) == len({tuple(np.floor_divide(p, CHUNK)) for p in voxels})


def test_the_resolution_stays_the_local_ones_at_40_m():
    """Two points 0.1 m apart in height in the far corner of a 40 x 40 m area stay in two
    voxels (the capped cube puts them in one 0.31 m voxel), and memory follows the surfaces."""
    m = ChunkedMap((0.0, 0.0, 0.0), 0.1)
    assert m.add_points(np.array([[39.95, 39.95, 0.75], [39.95, 39.95, 0.65]])) == 2
    assert len(m.chunks) == 1 and m.nbytes == CHUNK**3
    assert m.voxels_of(np.array([[39.95, 39.95, 0.75]])).tolist() == [[399, 399, 7]]


def test_min_points_filters_specks_like_the_dense_map():
    m = ChunkedMap((0.0, 0.0, 0.0), 0.1)
    pts = np.array([[0.05, 0.05, 0.05]] * 3 + [[0.55, 0.05, 0.05]])
    assert m.add_points(pts, min_points=2) == 1
    assert m.occupied_voxels().tolist() == [[0, 0, 0]]


def test_bad_input_is_refused_with_the_field_named():
    with pytest.raises(ValueError, match="anchor"):
        ChunkedMap((0.0, np.nan, 0.0), 0.1)
    with pytest.raises(ValueError, match="resolution"):
        ChunkedMap((0.0, 0.0, 0.0), 0.0)
    m = ChunkedMap((0.0, 0.0, 0.0), 0.1)
    with pytest.raises(ValueError, match="min_points"):
        m.add_points(np.zeros((1, 3)), min_points=0)
    with pytest.raises(ValueError, match="shape"):
        m.block((0, 0, 0), (1, -1, 1))
    other = ChunkedMap((0.05, 0.0, 0.0), 0.1).grid((0, 0, 0), 16)
    with pytest.raises(ValueError, match="grid: not on this map"):
        m.dense(other)


def test_bench_global_reports_the_maps_build_time_and_memory():
    from genmos.bench.globalplan import tiled_lobby, time_map
    from genmos.global2d.areamap import AreaMap, map_grid

    pts, area = tiled_lobby(1, 0.1)
    row = time_map(pts, area, 0.1, 0.1)
    m = AreaMap(map_grid(area[0], area[1], 0.1, 0.1))
    m.add_points(pts)
    m.dense(0)
    assert row["map_voxel_m"] == 0.1 and row["map_shape"] == [64, 64, 16]  # + a chunk over it
    assert row["map_mb"] == m.nbytes / 1e6 and row["map_chunks"] == len(m.chunks.chunks) > 0
    assert m.nbytes == m.chunks.nbytes + 64 * 64 * 32 and row["map_build_ms"] > 0
