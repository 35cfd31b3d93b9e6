"""The reachability and visibility check (genmos.sim.reach) and the spot kinds behind / inside:
a hand-made world with a closed room and a walled-in spot, the slab test and the free-floor
raster against brute force, and ``genmos world check`` naming the lines."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from genmos import cli
from genmos.sim import reach
from genmos.sim.navigation import box_cells, free_floor
from genmos.sim.worldfile import WorldError, read_world

# two rooms: the west one (the start) has a door-less wall to the east one; in the west room
# a desk (on/under), a couch against the west wall with a wide gap behind it, a cabinet open to
# the east, and a crate walled in by four tall panels
HAND = """\
description: a closed room and a walled-in spot
floor: {min: [0, 0], max: [8, 4]}
walls:
  - {start: [5, 0], end: [5, 4]}
furniture:
  - name: desk
    table: {min: [1.5, 2.9], max: [3.0, 3.6], height: 0.74}
  - name: couch
    couch: {min: [0.6, 0.3], max: [1.45, 2.3], back: "-x"}
  - name: cabinet
    shelf: {min: [4.4, 0.2], max: [4.95, 1.1], height: 0.8, boards: 2, open: "-x"}
  - name: pen
    boxes:
      - {min: [3.0, 1.0, 0], max: [3.05, 2.0, 2.0]}
      - {min: [3.95, 1.0, 0], max: [4.0, 2.0, 2.0]}
      - {min: [3.0, 1.0, 0], max: [4.0, 1.05, 2.0]}
      - {min: [3.0, 1.95, 0], max: [4.0, 2.0, 2.0]}
      - {min: [3.0, 1.0, 1.9], max: [4.0, 2.0, 2.0]}
spots:
  - {name: on the desk, on_top_of: desk}
  - {name: under the desk, under: desk}
  - {name: inside the cabinet, inside: cabinet}
  - {name: behind the couch, behind: couch, at: [0.3, 2.0]}
  - {name: under the couch, under: couch}
  - {name: in the pen, position: [3.5, 1.5, 0]}
  - {name: in the closed room, position: [6.5, 2.0, 0]}
start: {position: [2.5, 1.5], yaw: 90}
"""


def write(tmp_path, text: str, name: str = "w.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_the_check_finds_the_closed_room_and_the_walled_in_spot(tmp_path):
    scenario, _ = read_world(write(tmp_path, HAND))
    report = reach.check(scenario)
    names = [s.name for s in scenario.spots]
    reachable = dict(zip(names, report.spot_reachable))
    visible = dict(zip(names, report.spot_visible))
    assert not reachable["in the closed room"]
    assert reachable["in the pen"] and not visible["in the pen"]
    for name in names[:5]:
        assert reachable[name] and visible[name], name
    # the closed room's free floor is one unreachable pocket of about its area (2.95 x 4 m,
    # less a band of the base's radius and a cell along its four sides: about 8.5 m^2)
    (m2, (x, y)), *more = report.pockets
    assert not more and 7.5 < m2 < 9.0 and 6 < x < 7 and 1.5 < y < 2.5
    assert not report.reachable[report.free.shape[0] * 6 // 8 :].any()


def test_the_witness_viewpoints_see_their_spots_by_dense_sampling(tmp_path):
    """Each witness camera position: in the arm's height range, within reach and range, and
    the segment to the target's centre, sampled every 2 mm, meets no box."""
    scenario, _ = read_world(write(tmp_path, HAND))
    robot = reach.RobotReach.from_params()
    report = reach.check(scenario, robot)
    lo, hi = reach.obstacles(scenario)
    for spot, ok, cam in zip(scenario.spots, report.ok_spots, report.witnesses):
        if not ok:
            assert cam is None or not report.spot_reachable.all()
            continue
        cam = np.array(cam)
        target = np.array(spot.position) + [0, 0, reach.TARGET_HALF_HEIGHT]
        assert robot.min_height - 1e-9 <= cam[2] <= robot.max_height + 1e-9
        assert robot.near <= np.linalg.norm(cam - target) <= robot.far
        ts = np.linspace(0, 1, int(np.linalg.norm(cam - target) / 0.002) + 2)[1:-1]
        pts = cam + ts[:, None] * (target - cam)
        inside = ((pts[:, None] > lo[None] + 1e-6) & (pts[:, None] < hi[None] - 1e-6)).all(2)
        assert not inside.any(), spot.name
        gap = np.linalg.norm(np.maximum(np.maximum(lo - cam, cam - hi), 0), axis=1)
        assert gap.min() >= robot.camera_radius - 1e-9, spot.name


def test_world_check_reports_what_the_robot_cannot_reach_with_lines(tmp_path, capsys):
    path = write(tmp_path, HAND)
    assert cli.main(["world", "check", str(path)]) == 1
    err = capsys.readouterr().err
    assert "w.yaml:25: spots[5]: 'in the pen' is seen from no viewpoint the robot can reach" in err
    assert "w.yaml:26: spots[6]: 'in the closed room' cannot be reached" in err
    assert "m^2 of free floor around" in err and "3 problem(s)" in err
    fixed = HAND.replace("  - {name: in the pen, position: [3.5, 1.5, 0]}\n", "").replace(
        "{start: [5, 0], end: [5, 4]}", "{start: [5, 0], end: [5, 4], doors: [{at: 2, width: 1}]}"
    )
    assert cli.main(["world", "check", str(write(tmp_path, fixed, "ok.yaml"))]) == 0


def test_a_higher_lowest_camera_hides_what_is_under_the_couch(tmp_path):
    """From 0.9 m up, the 0.22 m under the couch's seat is out of sight within the 1.5 m range."""
    from genmos.local3d.config import ViewGraphConfig
    from genmos.sim.params import SimRobotParams

    scenario, _ = read_world(write(tmp_path, HAND))
    high = reach.RobotReach.from_params(SimRobotParams(), ViewGraphConfig(height_range=(0.9, 1.2)))
    assert high.min_height == 0.9 and high.arm_reach == SimRobotParams().arm_reach
    report = reach.check(scenario, high)
    under = [s.name for s in scenario.spots].index("under the couch")
    assert reach.check(scenario).spot_visible[under] and not report.spot_visible[under]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_segments_blocked_matches_dense_sampling(seed):
    rng = np.random.default_rng(seed)
    lo = rng.uniform(0, 2, (4, 3))
    hi = lo + rng.uniform(0.05, 1.0, (4, 3))
    origins = rng.uniform(-0.5, 3.0, (30, 3))
    target = rng.uniform(-0.5, 3.0, 3)
    ts = np.linspace(0, 1, 2001)
    pts = origins[:, None, :] + ts[None, :, None] * (target - origins)[:, None, :]
    inside = ((pts[:, :, None] > lo) & (pts[:, :, None] < hi)).all(-1).any(-1)
    blocked = reach.segments_blocked(origins, target, lo, hi)
    dense = inside.any(1)
    # sampling can miss a corner clipped by less than a sample step: only that way round
    assert not (dense & ~blocked).any()
    assert (blocked & ~dense).sum() <= 1


def test_box_cells_and_free_floor_match_the_per_box_rule():
    rng = np.random.default_rng(3)
    area, res = (0.0, 0.0, 4.0, 3.0), 0.05
    lo = np.column_stack([rng.uniform(-0.2, 3.8, 12), rng.uniform(-0.2, 2.8, 12), np.zeros(12)])
    hi = lo + np.column_stack([rng.uniform(0.01, 0.8, (12, 2)), rng.uniform(0.1, 1.0, 12)])
    expected = np.zeros((80, 60), bool)
    cx, cy = (np.arange(80) + 0.5) * res, (np.arange(60) + 0.5) * res
    for b_lo, b_hi in zip(lo, hi):  # the rule FloorMap applied box by box
        expected |= ((cx >= b_lo[0]) & (cx <= b_hi[0]))[:, None] & (
            (cy >= b_lo[1]) & (cy <= b_hi[1])
        )[None, :]
        i = np.clip(((np.array([b_lo[0], b_hi[0]]) - 0) / res).astype(int), 0, 79)
        j = np.clip(((np.array([b_lo[1], b_hi[1]]) - 0) / res).astype(int), 0, 59)
        expected[i[0] : i[1] + 1, j[0] : j[1] + 1] = True
    assert np.array_equal(box_cells(area, lo[:, :2], hi[:, :2], res), expected)
    low = lo[:, 2] < 0.7
    free = free_floor(area, lo, hi)
    assert not free[box_cells(area, lo[low, :2], hi[low, :2], res)].any()


@pytest.mark.parametrize(
    "spot, words",
    [
        ("{name: b, behind: couch}", "spots[0].at: a spot behind a piece needs at: [x, y]"),
        ("{name: b, behind: couch, at: [1.0, 1.0]}", "is under 'couch', not behind it"),
        ("{name: b, behind: couch, at: [3.5, 1.0]}", "a spot behind a piece is within 1 m"),
        ("{name: b, inside: desk}", "is its top: nothing of it is above"),
        ("{name: b, inside: cabnet}", "no piece of furniture 'cabnet'; did you mean 'cabinet'?"),
        ("{name: b, inside: cabinet, under: desk}", "spots[0].inside: give exactly one of"),
        ("{name: b, under: desk, level: 1}", "spots[0].level: only with on_top_of or inside"),
    ],
)
def test_behind_and_inside_errors_name_the_field_and_line(tmp_path, spot, words):
    text = HAND[: HAND.index("spots:")] + f"spots:\n  - {spot}\nstart: {{position: [2.5, 1.5]}}\n"
    with pytest.raises(WorldError) as exc:
        read_world(write(tmp_path, text))
    err = "\n".join(exc.value.errors)
    line = text[: text.index("  - {name: b")].count("\n") + 1
    assert words in err and f"w.yaml:{line}:" in err, err


def test_inside_sits_on_the_lowest_board_and_behind_on_the_floor(tmp_path):
    scenario, _ = read_world(write(tmp_path, HAND))
    spots = {s.name: s.position for s in scenario.spots}
    assert spots["inside the cabinet"] == pytest.approx((4.675, 0.65, 0.03))
    assert spots["behind the couch"] == (0.3, 2.0, 0.0)


def test_the_default_body_is_the_sim_robots():
    from genmos.sim.params import SimRobotParams

    p, robot = SimRobotParams(), reach.RobotReach.from_params()
    assert (robot.base_radius, robot.arm_reach, robot.far, robot.min_height, robot.max_height) == (
        p.base_radius,
        p.arm_reach,
        p.far,
        p.min_height,
        p.max_height,
    )
