"""Morton (Z-order) codes for voxel coordinates of grids up to 2**10 a side.

Interleaving the bits of (x, y, z) lays out every octree node as one contiguous range of ground
codes: a node at level ``l`` with code ``c`` covers ground codes ``[c << 3l, (c + 1) << 3l)``.
That is what lets :class:`genmos.local3d.octree.LinearOctree` be a few sorted numpy arrays.
"""

from __future__ import annotations

import numpy as np

MAX_BITS = 10  # grids up to 1024 a side; codes fit easily in int64

_SPREAD = np.zeros(1 << MAX_BITS, dtype=np.int64)
for _bit in range(MAX_BITS):
    _SPREAD |= ((np.arange(1 << MAX_BITS) >> _bit) & 1) << (3 * _bit)


def encode(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Morton codes of integer coordinates (vectorised); x takes the lowest bit of each triple."""
    return _SPREAD[x] | (_SPREAD[y] << 1) | (_SPREAD[z] << 2)


def encode_xyz(xyz: np.ndarray) -> np.ndarray:
    """Morton codes of an (N, 3) integer array."""
    xyz = np.asarray(xyz, dtype=np.int64)
    return encode(xyz[..., 0], xyz[..., 1], xyz[..., 2])


def _compact(code: np.ndarray) -> np.ndarray:
    out = np.zeros_like(code)
    for bit in range(MAX_BITS):
        out |= ((code >> (3 * bit)) & 1) << bit
    return out


def decode(code: np.ndarray) -> np.ndarray:
    """(N, 3) int64 coordinates of Morton codes (vectorised)."""
    code = np.asarray(code, dtype=np.int64)
    return np.stack([_compact(code), _compact(code >> 1), _compact(code >> 2)], axis=-1)


def decode_one(code: int) -> tuple[int, int, int]:
    """Coordinates of one code, in plain Python (fast for single samples)."""
    x = y = z = 0
    bit = 0
    while code:
        x |= (code & 1) << bit
        y |= ((code >> 1) & 1) << bit
        z |= ((code >> 2) & 1) << bit
        code >>= 3
        bit += 1
    return x, y, z


def morton_order(size: int) -> np.ndarray:
    """For a grid of ``size``**3 in C order (x, y, z), the flat C index of each Morton code.

    ``dense.ravel()[morton_order(size)]`` lists the cells in Morton order.
    """
    xyz = decode(np.arange(size**3, dtype=np.int64))
    return np.ravel_multi_index((xyz[:, 0], xyz[:, 1], xyz[:, 2]), (size, size, size))
