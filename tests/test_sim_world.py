"""The scenes: every placement builds, targets sit where they should, and every target can be
seen by the robot from somewhere it can reach (so every mission is solvable)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from genmos.geometry import look_at
from genmos.sim.detector import SimDetector
from genmos.sim.robot import SimRobotDriver
from genmos.sim.world import SimWorld
from genmos.sim.worldfile import SHIPPED as SCENARIOS
from genmos.sim.worldfile import get_scenario

CASES = [(name, i) for name in SCENARIOS for i in range(len(get_scenario(name).placements))]


@pytest.mark.parametrize("name, placement", CASES)
def test_targets_rest_on_their_spots_without_overlap(name, placement):
    with SimWorld(name, target_placement=placement, seed=0) as world:
        sc = world.scenario
        x0, y0, x1, y1 = sc.area
        furniture = [
            (np.array(lo), np.array(hi)) for piece in sc.furniture for lo, hi in piece.boxes
        ]
        for target, spot in world.placement.items():
            box = world.target_box(target)
            where = np.array(sc.spot(spot).position)
            assert np.allclose(box.center[:2], where[:2], atol=1e-6)
            assert box.min[2] == pytest.approx(where[2], abs=1e-6)
            assert x0 < box.min[0] and box.max[0] < x1 and y0 < box.min[1] and box.max[1] < y1
            for lo, hi in furniture:
                overlap = np.minimum(box.max, hi) - np.maximum(box.min, lo)
                assert not np.all(overlap > 0.005), (
                    f"{target} {spot} sinks into the furniture of {name}"
                )
        lo, hi = np.array(sc.search_region[0]), np.array(sc.search_region[1])
        assert np.all(lo >= np.array([x0, y0, 0.0]) - 1e-9) and np.all(
            hi[:2] <= np.array([x1, y1]) + 1e-9
        )
        for target in world.targets:  # every target is inside the mission's search region
            assert np.all(world.target_box(target).center >= lo) and np.all(
                world.target_box(target).center <= hi
            )


def test_random_placement_uses_distinct_spots():
    for seed in range(5):
        with SimWorld("lobby", target_placement="random", seed=seed) as world:
            assert len(set(world.placement.values())) == len(world.placement)


def test_distractors_keep_away_from_targets():
    with SimWorld("lobby", seed=4, distractors=8) as world:
        names = [n for n in world.labels.values() if n.startswith("distractor")]
        assert len(names) == 8
        lo, hi, obstacle_names = world.obstacle_arrays()
        centres = {n: (lo[i] + hi[i]) / 2 for i, n in enumerate(obstacle_names)}
        for d in names:
            for t in world.targets:
                assert np.hypot(*(centres[d] - centres[t])[:2]) > 0.29


def find_view(robot: SimRobotDriver, target: str) -> bool:
    """Whether some reachable viewpoint around ``target`` detects it."""
    centre = np.array(robot.ground_truth()[target])
    detector = SimDetector({"objects": [target]})
    for dist, height, k in itertools.product((0.6, 0.9, 1.2), (1.2, 0.3, 0.7), range(12)):
        angle = 2 * np.pi * k / 12
        eye = centre + [dist * np.cos(angle), dist * np.sin(angle), 0.0]
        eye[2] = height
        if robot.move_to(look_at(eye, centre)).ok and detector.detect(robot.capture()):
            return True
    return False


@pytest.mark.parametrize("name, placement", CASES)
def test_every_target_can_be_seen_from_a_reachable_viewpoint(name, placement):
    robot = SimRobotDriver({"world": name, "target_placement": placement})
    robot.connect()
    try:
        missing = [t for t in robot.world.targets if not find_view(robot, t)]
        assert not missing, f"{name} placement {placement}: no reachable view detects {missing}"
    finally:
        robot.close()
