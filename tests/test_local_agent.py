"""LocalSearchAgent facade: the plan/update protocol, Find, priors, resampling, and a short
seeded end-to-end search in a small scene (3.2 m cube, 16^3 octree, 100 POUCT simulations).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from genmos.agent import FindAction, FoundObject, MoveAction, Observation
from genmos.geometry import Box3D, Pose, look_at
from genmos.local3d.agent import LocalSearchAgent
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import LocalSearchConfig, PlannerConfig, TargetSpec, ViewGraphConfig
from genmos.local3d.observation import Detection, DetectorModel
from genmos.local3d.views import DIRECTIONS_PER_NODE as D
from genmos.planning.model import MosModel
from genmos.planning.pomdp import FIND, MosState
from genmos.scene import boxes_points, table

CAMERA = FrustumCamera(fov=60.0, aspect=1.0, near=0.2, far=2.0)
# scripted detections out of view count too (the paper's rule would ignore them): for the Find
# tests, which are about what Find declares, not what a frame labels
WHOLE_BOX = DetectorModel(box_labels="whole-box")
FURNITURE = table(1.2, 1.6, 1.0, 0.8, 0.7) + [((2.4, 0.2, 0.0), (2.9, 0.7, 0.5))]
POINTS = boxes_points(FURNITURE, spacing=0.05)
TARGETS = {
    "cup": np.array([2.6, 2.5, 0.3]),
    "book": np.array([1.2, 1.6, 0.15]),
}  # book: under the table
START = look_at([0.4, 0.4, 1.0], [0.4, 2.0, 0.5])
SIZE = (0.12, 0.12, 0.12)


def config(
    prior: str = "uniform", kind: str = "pouct", seed: int = 0, targets=("cup",), **kw
) -> LocalSearchConfig:
    specs = []
    for oid in targets:
        params = {"position": TARGETS[oid].tolist()} if prior == "groundtruth" else {}
        specs.append(TargetSpec(oid, SIZE, prior, params))
    base = dict(
        targets=tuple(specs),
        octree_size=16,
        resolution=0.2,
        origin=(0.0, 0.0, 0.0),
        camera=CAMERA,
        view_graph=ViewGraphConfig(num_nodes=8, min_separation=0.6, height_range=(0.3, 1.6)),
        planner=PlannerConfig(kind=kind, num_sims=100),
        seed=seed,
    )
    base.update(kw)
    return LocalSearchConfig(**base)


def detect(agent: LocalSearchAgent, pose: Pose) -> list[Detection]:
    """A truthful detector: a target is seen if its centre is in the frustum and in line of sight."""
    ids = [t.object_id for t in agent.targets]
    seen = CAMERA.sees(pose, agent.grid, agent.occupancy, np.array([TARGETS[i] for i in ids]))
    return [Detection(i, Box3D(TARGETS[i], SIZE)) for i, s in zip(ids, seen) if s]


def cup_detection(center=TARGETS["cup"]) -> Detection:
    return Detection("cup", Box3D(center, SIZE))


# ----------------------------------------------------------------------------- protocol
def test_plan_refuses_while_an_action_is_unreported():
    agent = LocalSearchAgent(config(kind="random"), POINTS, START)
    action = agent.plan()
    with pytest.raises(RuntimeError, match=action.action_id):
        agent.plan()
    # partial feedback keeps the action pending; an unsolicited frame does not finish it either
    pose = action.viewpoint if isinstance(action, MoveAction) else START
    agent.update(Observation(pose, action_id=action.action_id, action_finished=False))
    agent.update(Observation(pose))
    with pytest.raises(RuntimeError, match="not been reported"):
        agent.plan()
    agent.update(Observation(pose, action_id=action.action_id))
    assert agent.plan().action_id != action.action_id


def test_a_mismatched_action_id_is_refused_and_changes_nothing():
    agent = LocalSearchAgent(config(kind="random"), POINTS, START)
    agent.update(Observation(START, [cup_detection()]))
    action = agent.plan()
    before = agent.octree_beliefs["cup"].dense(0).copy()
    state = (agent.camera_pose, agent.path_length, len(agent.history), agent.robot_s, agent.found())
    moved = look_at([2.0, 2.0, 1.0], TARGETS["cup"])
    with pytest.raises(ValueError, match=rf"action_id: got 'bogus', expected '{action.action_id}'"):
        agent.update(
            Observation(
                moved,
                [cup_detection()],
                point_cloud=np.array([[1.0, 1.0, 1.0]]),
                action_id="bogus",
                elapsed_s=5.0,
            )
        )
    assert np.array_equal(agent.octree_beliefs["cup"].dense(0), before)
    assert (
        agent.camera_pose,
        agent.path_length,
        len(agent.history),
        agent.robot_s,
        agent.found(),
    ) == state
    assert not agent.occupancy.occupied_points(np.array([[1.0, 1.0, 1.0]]))[0]
    with pytest.raises(RuntimeError):
        agent.plan()  # still pending
    agent.update(Observation(START, action_id=action.action_id))
    with pytest.raises(ValueError, match="expected None"):
        agent.update(Observation(START, action_id=action.action_id))  # nothing pending now


def test_find_after_a_detection_declares_the_target_at_the_detection_centre():
    # scripted detections need not be in view here: no Find cone
    agent = LocalSearchAgent(
        config(kind="greedy", targets=("cup", "book"), find_angle_deg=180.0, detector=WHOLE_BOX),
        POINTS,
        START,
    )
    agent.update(Observation(START, [cup_detection()], elapsed_s=2.0))
    find = agent.plan()
    assert isinstance(find, FindAction)
    reported = TARGETS["cup"] + [0.03, -0.02, 0.01]  # the detection in the Find's frame counts
    agent.update(Observation(START, [cup_detection(reported)], action_id=find.action_id))
    found = agent.found()
    assert list(found) == ["cup"] and np.allclose(found["cup"].position, reported)
    assert found["cup"].time_s == pytest.approx(agent.elapsed_s)
    assert agent.beliefs()["cup"].found and not agent.beliefs()["book"].found
    assert not agent.done
    # a label-only detection: found at the belief's peak
    agent.update(Observation(START, [Detection("book")]))
    find = agent.plan()
    assert isinstance(find, FindAction)
    agent.update(Observation(START, [Detection("book", None)], action_id=find.action_id))
    peak = agent.beliefs()["book"].peak_position
    assert agent.done and np.allclose(agent.found()["book"].position, peak)
    with pytest.raises(RuntimeError, match="all targets are found"):
        agent.plan()


def test_find_declares_only_what_its_own_frame_detects():
    agent = LocalSearchAgent(config(kind="greedy", detector=WHOLE_BOX), POINTS, START)
    agent.update(Observation(START, [cup_detection()]))
    find = agent.plan()
    assert isinstance(find, FindAction)
    agent.update(Observation(START, [cup_detection()]))  # a frame while the Find is pending
    assert agent.found() == {}, "an unsolicited frame is not the Find's observation"
    agent.update(Observation(START, [], action_id=find.action_id))  # the Find's frame: nothing
    assert agent.found() == {} and not agent.done
    assert isinstance(agent.plan(), MoveAction)  # no detection left: the greedy baseline moves


def test_time_accounting_adds_robot_time_to_measured_time():
    agent = LocalSearchAgent(config(kind="random"), POINTS, START)
    for _ in range(3):
        action = agent.plan()
        agent.update(Observation(START, action_id=action.action_id, elapsed_s=1.5))
    assert agent.robot_s == pytest.approx(4.5)
    assert agent.elapsed_s == pytest.approx(agent.planning_s + agent.update_s + 4.5)
    assert agent.planning_s > 0 and agent.update_s > 0


# ----------------------------------------------------------------------------- priors
def region_config(prior: str, **params) -> LocalSearchConfig:
    """One target with the named prior, in a region box smaller than the octree."""
    target = TargetSpec("cup", SIZE, prior, params)
    return dataclasses.replace(
        config(), targets=(target,), region_box=((0.2, 0.2, 0.0), (2.8, 3.0, 1.8))
    )


def test_uniform_prior_is_flat_over_the_region_and_zero_outside():
    agent = LocalSearchAgent(region_config("uniform"), POINTS, START)
    dense = agent.octree_beliefs["cup"].dense(0)
    region = agent.region
    assert 0 < region.sum() < region.size
    assert np.allclose(dense[region], 1.0 / region.sum()) and np.all(dense[~region] == 0)
    centres, probs = agent.object_belief("cup")
    assert len(centres) == region.sum() and probs.sum() == pytest.approx(1.0)


def test_occupancy_prior_weights_occupied_nodes_100_to_1():
    agent = LocalSearchAgent(region_config("occupancy"), POINTS, START)
    dense = agent.octree_beliefs["cup"].dense(0)
    occupied_nodes = agent.occupancy.dense(2)  # 4x4x4 ground voxels per node
    near = occupied_nodes.repeat(4, 0).repeat(4, 1).repeat(4, 2) & agent.region
    far = ~occupied_nodes.repeat(4, 0).repeat(4, 1).repeat(4, 2) & agent.region
    assert near.any() and far.any()
    assert np.allclose(dense[near], dense[near][0]) and np.allclose(dense[far], dense[far][0])
    assert dense[near][0] / dense[far][0] == pytest.approx(100.0)
    # another level and weight
    agent = LocalSearchAgent(region_config("occupancy", level=1, weight=10.0), POINTS, START)
    dense = agent.octree_beliefs["cup"].dense(0)
    near = agent.occupancy.dense(1).repeat(2, 0).repeat(2, 1).repeat(2, 2) & agent.region
    assert dense[near].max() / dense[agent.region & ~near].max() == pytest.approx(10.0)


def test_groundtruth_prior_puts_099_on_the_true_voxel():
    agent = LocalSearchAgent(config(prior="groundtruth"), POINTS, START)
    coords = agent.grid.to_voxel(TARGETS["cup"][None])[0]
    assert agent.octree_beliefs["cup"].prob(0, coords)[0] == pytest.approx(0.99)
    summary = agent.beliefs()["cup"]
    assert np.allclose(summary.peak_position, agent.grid.center(coords)[0])
    assert summary.peak_prob == pytest.approx(0.99) and not summary.found


def test_values_prior_is_proportional_inside_the_region():
    values = np.random.default_rng(1).random((16, 16, 16))
    agent = LocalSearchAgent(region_config("values", values=values), POINTS, START)
    dense = agent.octree_beliefs["cup"].dense(0)
    expected = np.where(agent.region, values, 0.0)
    assert np.allclose(dense, expected / expected.sum())


@pytest.mark.parametrize(
    ("prior", "params", "message"),
    [
        (
            "gaussian",
            {},
            r"targets\[cup\].prior: no prior named 'gaussian' is installed; installed priors: .*uniform",
        ),
        (
            "groundtruth",
            {},
            r"targets\[cup\].prior: prior 'groundtruth': needs params.position",
        ),
        (
            "groundtruth",
            {"position": [3.1, 3.1, 3.1]},
            r"targets\[cup\].prior: prior 'groundtruth' of 'cup': position .* outside the search region",
        ),
        ("groundtruth", {"position": [9.0, 0.0, 0.0]}, r"outside the search region"),
        (
            "values",
            {"values": np.ones((8, 8, 8))},
            r"values must be finite, >= 0, shaped \(16, 16, 16\)",
        ),
        ("values", {"values": -np.ones((16, 16, 16))}, r"values must be finite, >= 0"),
        ("values", {"values": np.full((16, 16, 16), np.nan)}, r"values must be finite"),
        ("values", {"values": np.zeros((16, 16, 16))}, r"gives no mass to the search region"),
        ("values", {}, r"targets\[cup\].prior: prior 'values': needs params.values"),
        (
            "occupancy",
            {"level": 7},
            r"targets\[cup\].prior: prior 'occupancy': level must be an integer in 0..4 for an octree of 16, got 7",
        ),
        (
            "occupancy",
            {"level": -1},
            r"prior 'occupancy': level must be an integer in 0..10, got -1",
        ),
        (
            "occupancy",
            {"weight": -5.0},
            r"targets\[cup\].prior: prior 'occupancy': weight must be > 0.0, got -5.0",
        ),
        (
            "groundtruth",
            {"position": [1.0, 1.0]},
            r"targets\[cup\].prior: prior 'groundtruth': position must be 3 numbers",
        ),
        ("support", {"above": True}, r"prior 'support': above must be an integer"),
    ],
)
def test_bad_priors_are_refused_with_clear_errors(prior, params, message):
    with pytest.raises(ValueError, match=message):
        LocalSearchAgent(region_config(prior, **params), POINTS, START)


def test_bad_targets_and_regions_are_refused():
    with pytest.raises(ValueError, match="at least one target"):
        LocalSearchAgent(dataclasses.replace(config(), targets=()), POINTS, START)
    with pytest.raises(ValueError, match="ids must be unique"):
        LocalSearchAgent(config(targets=("cup", "cup")), POINTS, START)
    with pytest.raises(ValueError, match="region_box"):
        LocalSearchAgent(config(region_box=((10.0, 10.0, 0.0), (11.0, 11.0, 1.0))), POINTS, START)
    agent = LocalSearchAgent(config(), POINTS, START)
    with pytest.raises(KeyError, match="'mug' is not a target"):
        agent.object_belief("mug")


def test_given_beliefs_replace_the_priors():
    source = LocalSearchAgent(config(prior="groundtruth"), POINTS, START)
    agent = LocalSearchAgent(config(), POINTS, START, beliefs={"cup": source.octree_beliefs["cup"]})
    assert agent.beliefs()["cup"].peak_prob == pytest.approx(0.99)


# ----------------------------------------------------------------------------- view graph
def graph_after(agent: LocalSearchAgent) -> np.ndarray:
    action = agent.plan()
    agent.update(Observation(agent.camera_pose, action_id=action.action_id))
    return agent.view_graph_positions()


def graph_config(threshold: float) -> LocalSearchConfig:
    vg = ViewGraphConfig(num_nodes=6, min_separation=0.6, height_range=(0.3, 1.6))
    # past the section's 0..1 bound on purpose: above 1, the coverage is always too low
    vg = vg.model_copy(update={"resample_threshold": threshold})
    return config(kind="random", view_graph=vg)


def test_low_coverage_resamples_the_graph_from_fresh_candidates():
    agent = LocalSearchAgent(graph_config(1.01), POINTS, START)  # coverage is always too low
    graphs = [graph_after(agent) for _ in range(5)]
    distinct = [
        g for i, g in enumerate(graphs) if not any(np.array_equal(g, h) for h in graphs[:i])
    ]
    assert len(distinct) > 1, "the graph was never resampled"
    for g in graphs:
        assert len(g) == 6 and np.allclose(g[0], START.position), "node 0 is where the camera was"
    for i, g in enumerate(distinct):
        for h in distinct[:i]:
            assert not np.any(np.all(np.isclose(g[1:, None], h[None, 1:]), axis=2)), (
                "reused candidates"
            )


def test_enough_coverage_keeps_the_graph():
    agent = LocalSearchAgent(graph_config(0.0), POINTS, START)
    graphs = [graph_after(agent) for _ in range(3)]
    assert all(np.array_equal(g, graphs[0]) for g in graphs)
    assert len(agent.view_graph_edges()) >= len(graphs[0]) - 1
    # a new piece of map is taken in and planning goes on
    action = agent.plan()
    cloud = np.array([[2.0, 2.9, 1.5]])
    agent.update(Observation(agent.camera_pose, point_cloud=cloud, action_id=action.action_id))
    assert agent.occupancy.occupied_points(cloud)[0]
    assert len(graph_after(agent)) == 6


def test_moves_go_to_graph_nodes():
    agent = LocalSearchAgent(config(kind="random"), POINTS, START)
    for _ in range(5):
        action = agent.plan()
        if isinstance(action, MoveAction):
            nodes = agent.view_graph_positions()
            assert np.min(np.linalg.norm(nodes - action.viewpoint.position, axis=1)) < 1e-9
            assert action.action_id.endswith(
                f"move-{int(np.argmin(np.linalg.norm(nodes - action.viewpoint.position, axis=1)))}"
            )
        agent.update(Observation(agent.camera_pose, action_id=action.action_id))


# ----------------------------------------------------------------------------- end to end
def search(
    cfg: LocalSearchConfig, max_steps: int = 40
) -> tuple[LocalSearchAgent, list[str], list[dict]]:
    """Run a search with the truthful detector: the agent, the action ids, each plan's stats."""
    pose = START
    agent = LocalSearchAgent(cfg, POINTS, pose)
    agent.update(Observation(pose, detect(agent, pose)))
    trace, stats = [], []
    for _ in range(max_steps):
        if agent.done:
            break
        action = agent.plan()
        stats.append(agent.last_stats)
        if isinstance(action, MoveAction):
            pose = action.viewpoint
        trace.append(action.action_id)
        agent.update(
            Observation(pose, detect(agent, pose), action_id=action.action_id, elapsed_s=1.0)
        )
    return agent, trace, stats


def test_seeded_pouct_search_finds_both_targets():
    agent, trace, stats = search(config(targets=("cup", "book"), seed=3))
    assert agent.done, f"not found after {len(trace)} steps: {trace}"
    for oid, f in agent.found().items():
        assert np.linalg.norm(np.asarray(f.position) - TARGETS[oid]) < 0.05
    planned = [st for st in stats if "num_sims" in st]
    assert planned and all(st["num_sims"] == 100 for st in planned)
    # the same seed plays the same search
    again, trace2, _ = search(config(targets=("cup", "book"), seed=3))
    assert trace2 == trace and again.path_length == pytest.approx(agent.path_length)


def test_find_counts_only_detections_near_the_view_axis():
    axis_target = START.position + 1.0 * START.rotation[:, 2]  # straight ahead
    off_axis = START.transform(np.array([[0.8, 0.0, 1.0]]))[0]  # 38.7 deg off the axis
    for where, expect in ((axis_target, True), (off_axis, False)):
        agent = LocalSearchAgent(
            config(kind="greedy", find_angle_deg=30.0, detector=WHOLE_BOX), POINTS, START
        )
        agent.update(Observation(START, [cup_detection(where)]))
        find = agent.plan()
        assert isinstance(find, FindAction)
        agent.update(Observation(START, [cup_detection(where)], action_id=find.action_id))
        assert ("cup" in agent.found()) is expect


def test_a_find_that_found_nothing_is_not_repeated_before_a_move():
    """Planning judges the Find cone on voxel centres, reality on the object: at the cone's edge
    they can disagree, and the planner must not Find from the same pose for ever."""
    off_axis = START.transform(np.array([[0.8, 0.0, 1.0]]))[0]  # 38.7 deg off the axis
    agent = LocalSearchAgent(config(find_angle_deg=30.0, seed=1), POINTS, START)
    agent.update(Observation(START, [cup_detection(off_axis)]))
    agent._find_failed = False
    agent._pending = FindAction("0-find")  # as if the planner had chosen Find here
    agent.update(Observation(START, [cup_detection(off_axis)], action_id="0-find"))
    assert "cup" not in agent.found() and agent._find_failed
    for _ in range(3):
        action = agent.plan()
        assert not isinstance(action, FindAction), "Find again from where it just failed"
        if isinstance(action, MoveAction):
            break
        agent.update(Observation(START, [cup_detection(off_axis)], action_id=action.action_id))
    agent.update(Observation(action.viewpoint, [], action_id=action.action_id))
    assert not agent._find_failed  # after a move, Find is offered again


@pytest.mark.parametrize("seconds", [None, 2.0, 0.5])
def test_the_planner_discounts_moves_by_their_duration(seconds):
    """With planner.seconds_per_step, a Move counts as its seconds / seconds_per_step steps in
    POUCT's discount (one step without it); Find stays one step."""
    cfg = config(planner=PlannerConfig(kind="pouct", num_sims=20, seconds_per_step=seconds))
    agent = LocalSearchAgent(cfg, POINTS, START)
    agent.plan()
    tables = agent._tables
    model = MosModel(tables)
    state = MosState(agent._views.current, 0, (0,))
    far = max(range(len(tables.moves)), key=lambda j: tables.view_cost[state.view][j * D])
    _, _, reward, steps = model.sample(state, tables.moves[far])
    cost = -reward
    assert steps == (1 if seconds is None else max(1, round(cost / seconds)))
    assert seconds is None or steps > 1, "the farthest move must take more than one step"
    assert model.sample(state, FIND)[3] == 1


class NeverConsulted:
    def plan(self, ctx):
        raise AssertionError("the planner was consulted")


def test_a_sure_find_is_taken_without_planning():
    """A detection (with its box) within the Find cone makes Find certain to count it: the agent
    takes Find without asking the planner; off the axis, the planner decides."""
    on_axis = START.position + 1.0 * START.rotation[:, 2]
    agent = LocalSearchAgent(config(find_angle_deg=30.0), POINTS, START)
    agent.planner = NeverConsulted()
    agent.update(Observation(START, [cup_detection(on_axis)]))
    find = agent.plan()
    assert isinstance(find, FindAction) and agent.last_stats == {"sure_find": True}
    agent.update(Observation(START, [cup_detection(on_axis)], action_id=find.action_id))
    assert "cup" in agent.found()

    off_axis = START.transform(np.array([[0.8, 0.0, 1.0]]))[0]  # 38.7 deg off the axis
    agent = LocalSearchAgent(config(find_angle_deg=30.0), POINTS, START)
    agent.update(Observation(START, [cup_detection(off_axis)]))
    agent.planner = NeverConsulted()
    with pytest.raises(AssertionError, match="consulted"):
        agent.plan()
    label_only = LocalSearchAgent(config(find_angle_deg=30.0), POINTS, START)
    label_only.update(Observation(START, [Detection("cup")]))
    label_only.planner = NeverConsulted()
    with pytest.raises(AssertionError, match="consulted"):
        label_only.plan()  # without a box, where it is is a belief, not a certainty


def test_no_sure_find_again_after_a_find_that_found_nothing():
    """The detector can report a target in the cone that Find then does not count (a
    detector's box is not the truth): after such a Find the planner decides, until a move."""
    on_axis = START.position + 1.0 * START.rotation[:, 2]
    agent = LocalSearchAgent(config(find_angle_deg=30.0), POINTS, START)
    agent.update(Observation(START, [cup_detection(on_axis)]))
    find = agent.plan()
    assert isinstance(find, FindAction) and agent.last_stats == {"sure_find": True}
    agent.update(Observation(START, [], action_id=find.action_id))  # it was not there after all
    assert "cup" not in agent.found() and agent._find_failed
    agent.update(Observation(START, [cup_detection(on_axis)]))  # an unsolicited frame sees it
    agent.planner = NeverConsulted()
    with pytest.raises(AssertionError, match="consulted"):
        agent.plan()


def test_a_target_marked_found_elsewhere_is_neither_searched_nor_found():
    on_axis = START.position + 1.0 * START.rotation[:, 2]
    agent = LocalSearchAgent(config(targets=("cup", "book"), find_angle_deg=30.0), POINTS, START)
    agent.update(Observation(START, [cup_detection(on_axis)]))
    agent.mark_found(FoundObject("cup", tuple(on_axis), 3.0))
    assert agent.found()["cup"].time_s == 3.0 and not agent.done
    agent.planner = NeverConsulted()
    with pytest.raises(AssertionError, match="consulted"):
        agent.plan()  # the cup in view is no reason to Find any more
    agent.mark_found(FoundObject("book", (1.2, 1.6, 0.15), 4.0))
    assert agent.done
    with pytest.raises(KeyError, match="not a target.*cup"):
        agent.mark_found(FoundObject("mug", (0.0, 0.0, 0.0), 5.0))
