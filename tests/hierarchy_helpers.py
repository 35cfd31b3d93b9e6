"""What the HierarchicalSearch tests share: a search in the benchmark lobby from a fixed start,
answering its region requests and steps as the benchmark does, and a global planner that
returns scripted choices."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from genmos.agent import MoveAction, Observation, RegionRequest
from genmos.bench.hier import config
from genmos.geometry import Box3D, yaw_pitch_pose
from genmos.global2d.hierarchy import HierarchicalSearch
from genmos.local3d.config import TargetSpec
from genmos.planning.pomdp import Move

SEED = 1
START = yaw_pitch_pose([2.8, 0.45, 1.0], np.radians(90), np.radians(20))


def make_search(world, **changes) -> HierarchicalSearch:
    """The benchmark's configuration, with a uniform prior unless ``targets`` says otherwise
    (the exact checks below count voxels, so equal weights keep them readable)."""
    changes.setdefault("targets", (TargetSpec("cat", (0.1,) * 3),))
    return HierarchicalSearch(replace(config(SEED), **changes), world.points, START)


def points_in(world, box: Box3D) -> np.ndarray:
    inside = np.all((world.points >= box.min) & (world.points <= box.max), axis=1)
    return world.points[inside]


def answer(hs: HierarchicalSearch, world, request: RegionRequest) -> None:
    hs.update(
        Observation(
            hs.camera_pose, point_cloud=points_in(world, request.box), action_id=request.action_id
        )
    )


def step(hs: HierarchicalSearch, world, action) -> None:
    """Execute a move or find in the lobby and report it (as the benchmark does)."""
    pose = action.viewpoint if isinstance(action, MoveAction) else hs.camera_pose
    hs.update(Observation(pose, world.detect(pose), action_id=action.action_id))


class ScriptedPlanner:
    """Returns the given global choices in turn (callables get the planning context)."""

    def __init__(self, choices):
        self.choices = list(choices)

    def plan(self, ctx):
        choice = self.choices.pop(0)
        return choice(ctx) if callable(choice) else choice


def far_node(ctx) -> Move:
    """A move to the graph node farthest from the current view's node."""
    here = ctx.graph.positions[ctx.views.node_of[ctx.current_view]]
    return Move(int(np.argmax(np.linalg.norm(ctx.graph.positions - here, axis=1))))
