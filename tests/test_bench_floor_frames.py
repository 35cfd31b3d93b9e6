"""Frames along a move (#15): the motion model's intermediate frames (genmos.bench.motion), the
floor's paths, ``bench floor``'s streamed frames that stop the robot where its detector fires,
``--frame-every``'s errors, and every agent taking the pose of a move that ended early."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from test_frontier import frontier_agent, make_floor

from genmos.agent import FindAction, FoundObject, MoveAction, Observation, RegionRequest
from genmos.bench import floor as bench_floor
from genmos.bench.motion import (
    frame_times,
    move_duration,
    move_frames,
    path_length,
    point_along,
    slerp,
    turn_angle,
)
from genmos.geometry import Box3D, Pose, look_at, yaw_pitch_pose
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.config import LocalSearchConfig, PlannerConfig, TargetSpec
from genmos.local3d.observation import Detection

PITCH = np.radians(50)


# ----------------------------------------------------------------------------- the motion model
@pytest.mark.parametrize(
    "duration, every, want",
    [
        (3.5, 1.0, [1.0, 2.0, 3.0]),
        (3.0, 1.0, [1.0, 2.0]),  # the end's own frame is not an intermediate one
        (0.9, 1.0, []),
        (1.0, 0.3, [0.3, 0.6, 0.9]),
        (0.0, 0.5, []),
        (4.0, 0.0, []),  # 0: off
    ],
)
def test_frame_times_every_period_strictly_before_the_end(duration, every, want):
    t = frame_times(duration, every)
    assert t == pytest.approx(want)
    if every > 0 and duration > 0:
        assert len(t) == math.ceil(duration / every - 1e-9) - 1


@pytest.mark.parametrize("every", [-0.5, float("nan"), float("inf")])
def test_frame_times_rejects_a_bad_period(every):
    with pytest.raises(ValueError, match="every_s"):
        frame_times(2.0, every)


def test_frames_go_along_the_polyline_by_arc_length():
    # an L: 3 m east, then 1 m north; no turn, so the time is the length at 1 m/s
    a = yaw_pitch_pose([0.0, 0.0, 1.0], 0.0, 0.3)
    b = yaw_pitch_pose([3.0, 1.0, 1.0], 0.0, 0.3)
    path = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0]])
    frames = move_frames(a, b, path, speed=1.0, turn_speed=0.87, every_s=0.5)
    assert [t for t, _ in frames] == pytest.approx([0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5])
    want = [[0.5, 0], [1, 0], [1.5, 0], [2, 0], [2.5, 0], [3, 0], [3, 0.5]]
    assert np.array([p.position[:2] for _, p in frames]) == pytest.approx(np.array(want))
    assert all(p.position[2] == pytest.approx(1.0) for _, p in frames)
    # a longer charged length slows it along the same polyline (fractions of the time)
    slow = move_frames(a, b, path, speed=1.0, turn_speed=0.87, every_s=1.0, length_m=8.0)
    assert len(slow) == 7
    assert slow[3][1].position[:2] == pytest.approx([2.0, 0.0])  # t = 4 s: half of 4 m


def test_frames_turn_by_slerp_and_keep_unit_quaternions():
    # a turn in place of 90 degrees of yaw and a change of height: the angle from the start
    # grows in proportion to the time
    a = yaw_pitch_pose([1.0, 1.0, 0.6], 0.0, 0.2)
    b = yaw_pitch_pose([1.0, 1.0, 1.0], np.pi / 2, 0.2)
    angle = turn_angle(a, b)
    duration = angle / 0.87
    assert move_duration(0.0, a, b, 1.0, 0.87) == pytest.approx(duration)
    frames = move_frames(
        a, b, np.array([[1.0, 1.0], [1.0, 1.0]]), speed=1.0, turn_speed=0.87, every_s=0.25
    )
    assert len(frames) == math.ceil(duration / 0.25) - 1
    times = [t for t, _ in frames]
    assert all(t1 > t0 for t0, t1 in zip(times, times[1:]))
    assert times[-1] < duration
    for t, p in frames:
        assert np.linalg.norm(p.quaternion) == pytest.approx(1.0)
        assert p.position == pytest.approx([1.0, 1.0, 0.6 + 0.4 * t / duration])
        assert turn_angle(a, p) == pytest.approx(angle * t / duration, abs=1e-7)
        assert turn_angle(p, b) == pytest.approx(angle * (1 - t / duration), abs=1e-7)


def test_slerp_takes_the_short_way_and_matches_scipy():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q0, q1 = Rotation.random(2, random_state=rng.integers(1 << 30)).as_quat()
        f = rng.random(5)
        got = slerp(q0, -q1, f)  # -q1: the same orientation as q1
        want = Rotation.from_quat([q0, q1])
        from scipy.spatial.transform import Slerp

        ref = Slerp([0.0, 1.0], want)(f).as_quat()
        dots = np.abs(np.sum(got * ref, axis=1))
        assert dots == pytest.approx(np.ones(5))


def test_a_move_that_goes_nowhere_has_no_frames():
    a = yaw_pitch_pose([1.0, 1.0, 1.0], 0.3, 0.2)
    assert (
        move_frames(a, a, np.array([a.position[:2]] * 2), speed=1.0, turn_speed=0.87, every_s=0.1)
        == []
    )
    assert point_along(np.array([[2.0, 3.0], [2.0, 3.0]]), [0.0, 0.7]) == pytest.approx(
        np.array([[2.0, 3.0], [2.0, 3.0]])
    )
    assert path_length(np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 5.0]])) == pytest.approx(6.0)


# ----------------------------------------------------------------------------- floor paths
def two_rooms(target=(6.5, 3.0, 0.051), start=None, seed=0) -> bench_floor.FloorWorld:
    floor = make_floor(8.0, 4.0, door_x=4.0)
    if start is not None:
        floor = replace(floor, start=start)
    return bench_floor.FloorWorld(floor, np.array(target), "spot", np.random.default_rng(seed))


def test_a_floor_path_goes_through_the_door_on_free_floor():
    world = two_rooms()
    a = np.array([3.0, 0.6])
    b = np.array([5.0, 0.6])
    path = world.floor_path(a, b)
    assert path[0] == pytest.approx(a) and path[-1] == pytest.approx(b)
    region = world.region
    assert region.fine_reachable[tuple(region.fine_pixel(path[1:-1]).T)].all()
    assert path[:, 1].max() > 1.5  # up to the door (y 1.5-2.5) and back down
    # the polyline is the raster path the world charges, up to the ends' offsets in their cells
    assert path_length(path) == pytest.approx(world.floor_length(a, b), abs=2 * region.cell_size)
    # in one room with nothing in the way: the straight line
    c, d = np.array([0.6, 0.6]), np.array([3.0, 1.2])
    assert world.floor_path(c, d) == pytest.approx(np.array([c, d]))


def test_move_time_is_unchanged_by_the_frames():
    world = two_rooms()
    a = yaw_pitch_pose([3.0, 0.6, 1.0], 0.0, 0.3)
    b = yaw_pitch_pose([5.0, 0.6, 1.0], np.pi / 2, 0.3)
    want = (
        world.floor_length(a.position, b.position) / bench_floor.SPEED
        + turn_angle(a, b) / bench_floor.TURN_SPEED
    )
    assert world.move_time(a, b) == pytest.approx(want)
    frames = world.frames(a, b, 0.5)
    assert len(frames) == math.ceil(want / 0.5 - 1e-9) - 1
    assert world.length_m == 0.0  # looking at the frames moves nothing
    assert world.move(a, b, stop_s=want / 4) == pytest.approx(want / 4)
    assert world.length_m == pytest.approx(world.floor_length(a.position, b.position) / 4)


# ----------------------------------------------------------------------------- stop on detection
class ScriptedAgent:
    """Moves to ``goal`` once, then Finds if a frame showed the cat; records what it heard."""

    def __init__(self, goal: Pose):
        self.goal, self.heard, self.robot_s = goal, [], 0.0
        self.planning_s, self._found, self._seen, self._n = 0.0, {}, None, 0
        self.camera_pose = None

    @property
    def elapsed_s(self) -> float:
        return self.robot_s

    @property
    def done(self) -> bool:
        return bool(self._found)

    def found(self):
        return dict(self._found)

    def plan(self):
        self._n += 1
        if self._n == 1:
            return MoveAction("move", self.goal)
        if self._seen is not None:
            return FindAction(f"find{self._n}")
        return MoveAction(f"stay{self._n}", self.camera_pose)

    def update(self, obs: Observation):
        self.heard.append(obs)
        self.robot_s += obs.elapsed_s
        self.camera_pose = obs.camera_pose
        if obs.detections:
            self._seen = obs.detections[0].box.center
        if obs.action_id and obs.action_id.startswith("find") and self._seen is not None:
            self._found["cat"] = FoundObject("cat", tuple(self._seen), self.robot_s)


CAT = (2.6, 1.0, 0.051)  # on the floor of the west room, 1 m from its south wall


def down_the_room(seed: int):
    """A world and a move along y = 1 looking down ahead: the cat passes through the camera's
    view half-way, and neither end of the move sees it."""
    a = yaw_pitch_pose([0.5, 1.0, 1.0], 0.0, PITCH)
    b = yaw_pitch_pose([3.6, 1.0, 1.0], 0.0, PITCH)
    world = two_rooms(CAT, start=a, seed=seed)
    return world, a, b


def test_neither_end_of_the_move_sees_the_cat():
    world, a, b = down_the_room(0)
    assert not world.camera.sees(a, world.grid, world.occupancy, world.target[None])[0]
    assert not world.camera.sees(b, world.grid, world.occupancy, world.target[None])[0]


def test_one_frame_per_action_misses_the_cat_the_move_passes():
    world, a, b = down_the_room(0)
    agent = ScriptedAgent(b)
    bench_floor.search(world, agent, budget=20.0, max_steps=3)
    assert not agent.done
    assert all(o.action_finished for o in agent.heard)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_frame_that_sees_the_cat_stops_the_robot_there_and_it_finds(seed):
    world, a, b = down_the_room(seed)
    full = world.move_time(a, b)
    agent = ScriptedAgent(b)
    result = bench_floor.search(world, agent, budget=20.0, max_steps=3, frame_every_s=0.25)
    assert result["outcome"] == "found" and result["success"], result
    move = [o for o in agent.heard if o.action_id == "move"]
    *partial, last = move
    assert partial and not any(o.action_finished for o in partial)
    assert not any(o.detections for o in partial)
    assert last.action_finished and last.detections  # it stopped on the detection
    assert last.camera_pose.position[0] < b.position[0] - 0.5  # short of the viewpoint
    charged = sum(o.elapsed_s for o in move)
    assert charged < full
    assert charged == pytest.approx(0.25 * len(move))  # up to the stopping frame
    assert last.camera_pose.position[0] == pytest.approx(a.position[0] + charged)
    assert world.length_m == pytest.approx(charged * bench_floor.SPEED)
    assert result["steps"] == 2  # the move, then Find from where it stopped


def test_a_seeded_search_with_frames_is_deterministic():
    runs = []
    for _ in range(2):
        world = two_rooms(seed=5)
        agent = frontier_agent(world.floor, 5)
        runs.append(bench_floor.search(world, agent, 600.0, poses=True, frame_every_s=0.5))
    a, b = runs
    assert a["outcome"] == "found"
    assert a["poses"] == b["poses"] and a["steps"] == b["steps"]
    assert a["length_m"] == b["length_m"] and a["area_covered_m2"] == b["area_covered_m2"]


def test_frames_do_not_change_a_search_with_frames_off():
    runs = []
    for every in (None, 0.0):
        world = two_rooms(seed=5)
        agent = frontier_agent(world.floor, 5)
        kw = {} if every is None else {"frame_every_s": every}
        runs.append(bench_floor.search(world, agent, 600.0, 40, poses=True, **kw))
    off, zero = runs
    assert off["poses"] == zero["poses"] and off["length_m"] == zero["length_m"]


# ----------------------------------------------------------------------------- --frame-every
@pytest.mark.parametrize("text", ["-1", "nan", "inf", "abc"])
def test_frame_every_errors_name_the_option(text, capsys):
    from genmos.cli import build_parser

    with pytest.raises(SystemExit):
        build_parser().parse_args(["bench", "floor", "--frame-every", text])
    err = capsys.readouterr().err
    assert "--frame-every" in err and "expected seconds" in err and "Traceback" not in err


def test_frame_every_parses_and_defaults_to_the_bench_period():
    import inspect

    from genmos.cli import build_parser

    assert build_parser().parse_args(["bench", "floor"]).frame_every is None  # the bench's
    assert bench_floor.FRAME_EVERY_S == 1.0
    for fn in (bench_floor.run, bench_floor.run_trial):
        default = inspect.signature(fn).parameters["frame_every_s"].default
        assert default == bench_floor.FRAME_EVERY_S
    assert build_parser().parse_args(["bench", "floor", "--frame-every", "0"]).frame_every == 0.0
    assert build_parser().parse_args(["bench", "floor", "--frame-every", "0.5"]).frame_every == 0.5
    with pytest.raises(ValueError, match="--frame-every"):
        bench_floor.run(frame_every_s=-1.0, trials=0)


# ----------------------------------------------------------------------------- the agents
def test_frontier_takes_the_pose_of_a_move_that_stopped_early():
    world, a, b = down_the_room(0)
    agent = frontier_agent(world.floor)
    action = agent.plan()
    assert isinstance(action, MoveAction)
    mid = Pose((a.position + action.viewpoint.position) / 2, a.quaternion)
    agent.update(Observation(mid, [], action_id=action.action_id, action_finished=False))
    assert agent.camera_pose is mid and agent._pending is action
    stop = Pose(mid.position + [0.1, 0.0, 0.0], a.quaternion)
    cat = Detection("cat", Box3D(world.target, [0.1] * 3))
    agent.update(Observation(stop, [cat], action_id=action.action_id, elapsed_s=0.5))
    assert agent.camera_pose is stop
    assert isinstance(agent.plan(), FindAction)


def local_agent() -> LocalSearchAgent:
    cfg = LocalSearchConfig(
        targets=(TargetSpec("cup"),),
        octree_size=16,
        resolution=0.2,
        origin=(0.0, 0.0, 0.0),
        planner=PlannerConfig(kind="greedy", num_sims=100),
        seed=3,
    )
    return LocalSearchAgent(cfg, None, look_at([1.6, 1.6, 1.0], [2.5, 2.5, 0.5]))


def far_move(agent: LocalSearchAgent) -> MoveAction:
    for _ in range(10):
        action = agent.plan()
        if isinstance(action, MoveAction) and (
            np.linalg.norm(action.viewpoint.position - agent.camera_pose.position) > 0.5
        ):
            return action
        agent.update(Observation(agent.camera_pose, [], action_id=action.action_id))
    raise AssertionError("no move of more than 0.5 m planned")


@pytest.mark.parametrize("detected", [True, False])
def test_a_local_move_stopped_by_its_detector_is_not_refused(detected):
    agent = local_agent()
    action = far_move(agent)
    here = agent.camera_pose
    stop = Pose((here.position + action.viewpoint.position) / 2, action.viewpoint.quaternion)
    agent.update(Observation(stop, [], action_id=action.action_id, action_finished=False))
    assert agent.camera_pose is stop and agent._pending is action
    ahead = stop.position + 0.6 * stop.rotation[:, 2]
    dets = [Detection("cup", Box3D(ahead, [0.1] * 3))] if detected else []
    agent.update(Observation(stop, dets, action_id=action.action_id, elapsed_s=0.4))
    assert agent.camera_pose is stop and agent._pending is None
    assert agent._last_move is None  # it did not arrive: no planned branch goes on
    if detected:  # stopped by its detector: the viewpoint may be planned again
        assert agent._refused == [] and not agent._blocked_nodes
    else:  # a move that ends short without a reason was refused (as before)
        assert len(agent._refused) == 1
    agent.plan()  # plans from where it stopped


def test_the_hierarchy_and_its_local_search_take_the_pose_of_moves_that_stopped_early():
    from hierarchy_helpers import START, ScriptedPlanner, answer, far_node, make_search

    from genmos.bench.hier import make_lobby
    from genmos.planning.pomdp import STAY

    world = make_lobby(1)
    hs = make_search(world)
    hs.planner = ScriptedPlanner([far_node, STAY])
    hs.update(Observation(START, world.detect(START)))
    move = hs.plan()
    assert isinstance(move, MoveAction) and move.action_id.startswith("g")
    goal = move.viewpoint
    mid = Pose((START.position + goal.position) / 2, START.quaternion)
    hs.update(Observation(mid, [], action_id=move.action_id, action_finished=False))
    assert hs.camera_pose is mid and hs._pending is move
    stop = Pose(START.position + 0.6 * (goal.position - START.position), goal.quaternion)
    hs.update(Observation(stop, [], action_id=move.action_id, elapsed_s=1.0))
    assert hs.camera_pose is stop and hs._pending is None
    request = hs.plan()  # Stay: the box around where the robot stopped, not the viewpoint
    assert isinstance(request, RegionRequest)
    assert np.linalg.norm(request.box.center[:2] - stop.position[:2]) < np.linalg.norm(
        request.box.center[:2] - goal.position[:2]
    )
    answer(hs, world, request)
    local = hs.active
    assert local.camera_pose is stop
    step = far_move_through(hs)
    here = hs.camera_pose
    stop2 = Pose((here.position + step.viewpoint.position) / 2, step.viewpoint.quaternion)
    ahead = stop2.position + 0.6 * stop2.rotation[:, 2]
    cat = Detection("cat", Box3D(ahead, [0.1] * 3))
    hs.update(Observation(stop2, [cat], action_id=step.action_id, elapsed_s=0.4))
    assert hs.camera_pose is stop2 and local.camera_pose is stop2
    assert local._refused == []
    hs.plan()


def far_move_through(hs) -> MoveAction:
    """The active local search's first move of more than 0.3 m (smaller ones reported done)."""
    for _ in range(10):
        action = hs.plan()
        if isinstance(action, MoveAction) and (
            np.linalg.norm(action.viewpoint.position - hs.camera_pose.position) > 0.3
        ):
            return action
        pose = action.viewpoint if isinstance(action, MoveAction) else hs.camera_pose
        hs.update(Observation(pose, [], action_id=action.action_id))
    raise AssertionError("no local move of more than 0.3 m planned")


def test_a_seeded_hierarchical_search_with_frames_is_deterministic():
    runs = []
    for _ in range(2):
        world = two_rooms(seed=3)
        agent = bench_floor.make_agent("pouct", world.floor, 3)
        result = bench_floor.search(world, agent, 600.0, 5, poses=True, frame_every_s=1.0)
        runs.append((result, agent.robot_s))
    (a, ra), (b, rb) = runs
    assert len(a["poses"]) >= 3
    assert a["steps"] == b["steps"] and a["poses"] == b["poses"] and ra == rb
    assert a["length_m"] == b["length_m"] and a["area_covered_m2"] == b["area_covered_m2"]
