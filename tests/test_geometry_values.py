"""Pose and Box3D compare and hash by the values of their arrays (one rule, _ArrayPair)."""

from __future__ import annotations

from genmos.geometry import Box3D, Pose


def test_poses_and_boxes_are_equal_and_hash_equal_by_value():
    p, q = Pose([1, 2, 3], [0, 0, 1, 1]), Pose([1.0, 2.0, 3.0], [0, 0, 2, 2])  # same after norm
    assert p == q and hash(p) == hash(q) and len({p, q}) == 1
    assert p != Pose([1, 2, 3.5], [0, 0, 1, 1]) and p != Pose([1, 2, 3])
    b = Box3D([0, 0, 0], [1, 2, 3])
    assert b == Box3D([0.0, 0.0, 0.0], [1, 2, 3]) and hash(b) == hash(Box3D([0, 0, 0], [1, 2, 3]))
    assert b != Box3D([0, 0, 0], [1, 2, 4]) and b != Box3D([0, 0, 0.1], [1, 2, 3])


def test_a_pose_never_equals_a_box_or_a_tuple():
    p, b = Pose([1, 1, 1], [0, 0, 0, 1]), Box3D([1, 1, 1], [1, 1, 1])
    assert p != b and b != p
    assert p != (p.position, p.quaternion) and b != (b.center, b.size)
