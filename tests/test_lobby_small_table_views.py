"""Which cameras see the cat on the lobby's small table (#14): exact, on the bench's own world."""

from __future__ import annotations

import numpy as np

from genmos.bench.hier import CAMERA, make_lobby
from genmos.geometry import look_at, yaw_pitch_pose
from genmos.local3d.views import PITCHES, YAWS

SEED = 43  # a dev seed whose cat is on the small table (top at 0.64 m)


def _world():
    world = make_lobby(SEED)
    assert world.spot == "on the small table"
    return world


def _sees(world, pose) -> bool:
    return bool(CAMERA.sees(pose, world.grid, world.occupancy, world.target[None])[0])


def test_no_camera_below_the_table_top_sees_the_cat():
    """From 0.3-0.5 m (a third of bench hier's height band) nothing sees it, whatever the
    aim, at every distance in range around the table; from 0.9 m most such cameras do."""
    world = _world()
    rng = np.random.default_rng(0)
    angles, dists = rng.uniform(0, 2 * np.pi, 100), rng.uniform(0.5, 1.4, 100)
    counts = {}
    for z in (0.3, 0.4, 0.5, 0.9):
        eyes = np.stack(
            [world.target[0] + np.cos(angles) * dists, world.target[1] + np.sin(angles) * dists,
             np.full(100, z)], axis=1,
        )  # fmt: skip
        counts[z] = sum(_sees(world, look_at(e, world.target)) for e in eyes)
    assert counts[0.3] == counts[0.4] == counts[0.5] == 0
    assert counts[0.9] > 50


def test_the_start_node_sees_it_only_between_the_fixed_headings():
    """The robot's start (every local graph's node 0 in the first box, 1.2 m from the cat at
    1.0 m high): a camera aimed at the cat sees it, none of the 40 fixed views does (the cat
    lies 22 deg off +x, in the gap between the 0 and 45 deg headings' 38 deg wide frustums)."""
    world = _world()
    eye = np.array([2.8, 0.45, 1.0])
    assert _sees(world, look_at(eye, world.target))
    assert not any(_sees(world, yaw_pitch_pose(eye, y, p)) for p in PITCHES for y in YAWS)
