"""Morton codes: round trips, bit layout, and the node-is-a-contiguous-range property."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from genmos.local3d import morton


def _brute_encode(x: int, y: int, z: int) -> int:
    code = 0
    for bit in range(morton.MAX_BITS):
        code |= ((x >> bit) & 1) << (3 * bit)
        code |= ((y >> bit) & 1) << (3 * bit + 1)
        code |= ((z >> bit) & 1) << (3 * bit + 2)
    return code


coord = st.integers(0, (1 << morton.MAX_BITS) - 1)


@settings(max_examples=200, deadline=None)
@given(coord, coord, coord)
def test_encode_matches_bitwise_definition_and_round_trips(x, y, z):
    code = int(morton.encode_xyz(np.array([[x, y, z]]))[0])
    assert code == _brute_encode(x, y, z)
    assert tuple(morton.decode(np.array([code]))[0]) == (x, y, z)
    assert morton.decode_one(code) == (x, y, z)


def test_vectorised_round_trip_on_random_coords():
    xyz = np.random.default_rng(1).integers(0, 1 << morton.MAX_BITS, size=(5000, 3))
    codes = morton.encode_xyz(xyz)
    assert codes.dtype == np.int64
    assert np.array_equal(morton.decode(codes), xyz)
    assert len(np.unique(codes)) == len(np.unique(xyz, axis=0))


def test_x_takes_the_lowest_bit():
    assert morton.encode_xyz(np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1]])).tolist() == [1, 2, 4]


def test_every_node_is_one_contiguous_range_of_ground_codes():
    size = 16
    for level in range(5):
        k = 1 << level
        for node in np.random.default_rng(level).integers(0, size // k, size=(6, 3)):
            axes = [np.arange(node[i] * k, (node[i] + 1) * k) for i in range(3)]
            block = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
            codes = np.sort(morton.encode_xyz(block))
            c = int(morton.encode_xyz(node[None])[0])
            assert np.array_equal(codes, np.arange(c << (3 * level), (c + 1) << (3 * level)))


def test_morton_order_is_the_permutation_that_lists_cells_in_code_order():
    size = 8
    dense = np.arange(size**3).reshape(size, size, size)
    order = morton.morton_order(size)
    assert np.array_equal(np.sort(order), np.arange(size**3))
    listed = dense.ravel()[order]
    xyz = np.stack(np.unravel_index(listed, dense.shape), -1)
    assert np.array_equal(morton.encode_xyz(xyz), np.arange(size**3))
