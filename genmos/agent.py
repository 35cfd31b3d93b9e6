"""The search-agent facade: what a mission runner, a server or a script drives.

Both the 3D local agent (:class:`genmos.local3d.agent.LocalSearchAgent`) and the hierarchical
one (:class:`genmos.global2d.hierarchy.HierarchicalSearch`) implement :class:`SearchAgent`, so a
driver loop is the same for either::

    action = agent.plan()
    # MoveAction: move the camera to action.viewpoint; FindAction: declare what is in view;
    # RegionRequest: send a point cloud of action.box
    agent.update(Observation(camera_pose=..., detections=..., action_id=action.action_id))

Everything here is plain data (numpy arrays and dataclasses), so it crosses gRPC unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from genmos.geometry import Box3D, Pose
from genmos.types import BeliefGrid, Detection, UpdateReport


@dataclass(frozen=True)
class MoveAction:
    """Move the camera to ``viewpoint`` (a 6-DoF pose in the world, optical frame)."""

    action_id: str
    viewpoint: Pose
    name: str = "move"


@dataclass(frozen=True)
class FindAction:
    """Declare found the targets seen in the current view (no motion)."""

    action_id: str
    name: str = "find"


@dataclass(frozen=True)
class RegionRequest:
    """The agent needs a point cloud of ``box`` (world) before it can go on (hierarchical Stay)."""

    action_id: str
    box: Box3D
    name: str = "region"


Action = MoveAction | FindAction | RegionRequest


@dataclass
class Observation:
    """What the robot reports after executing an action.

    Args:
        camera_pose: the camera pose when the frame was taken (world, optical frame).
        detections: this frame's detections (empty: nothing seen).
        point_cloud: optional (N, 3) world points (a new map piece, or the answer to a RegionRequest).
        action_id: the action this observation follows; ``None`` for an unsolicited frame.
        action_finished: False while the action is still running (partial feedback).
        elapsed_s: robot time the action took (moves cost time), added to the search clock.
    """

    camera_pose: Pose
    detections: list[Detection] = field(default_factory=list)
    point_cloud: np.ndarray | None = None
    action_id: str | None = None
    action_finished: bool = True
    elapsed_s: float = 0.0


@dataclass(frozen=True)
class FoundObject:
    """A target the agent declared found, where (world centre, m) and when (search time, s)."""

    object_id: str
    position: tuple[float, float, float]
    time_s: float


@dataclass(frozen=True)
class BeliefSummary:
    """The belief peak of one target: most likely position (world, m) and its probability."""

    object_id: str
    peak_position: tuple[float, float, float]
    peak_prob: float
    found: bool


def check_can_plan(pending: Action | None) -> None:
    """Raise RuntimeError if ``pending`` (the last planned action) has not been reported."""
    if pending is not None:
        raise RuntimeError(
            f"action {pending.action_id!r} has not been reported finished; "
            "call update() with its observation first"
        )


def check_action_id(pending: Action | None, observation: Observation) -> None:
    """Raise ValueError if ``observation`` names an action other than ``pending``."""
    if observation.action_id is not None and (
        pending is None or observation.action_id != pending.action_id
    ):
        expected = None if pending is None else pending.action_id
        raise ValueError(f"action_id: got {observation.action_id!r}, expected {expected!r}")


@runtime_checkable
class SearchAgent(Protocol):
    """What every search agent offers; see the module docstring for the loop.

    The last four members have defaults an agent inherits by subclassing ``SearchAgent``
    (whether anything is left to search, and what a server needs beyond the loop: the belief
    levels, a planner change, a map piece).
    """

    def plan(self) -> Action:
        """Plan the next action. Raises RuntimeError if the last action was not reported."""

    def update(self, observation: Observation) -> UpdateReport:
        """Feed back the robot's observation (pose, detections, optional point cloud)."""

    def found(self) -> dict[str, FoundObject]:
        """Targets declared found so far."""

    def beliefs(self) -> dict[str, BeliefSummary]:
        """Belief peak of every target."""

    def object_belief(self, object_id: str, level: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Voxel centres (K, 3) with non-zero probability and their probabilities (K,)."""

    @property
    def done(self) -> bool:
        """True once every target is found."""

    @property
    def exhausted(self) -> bool:
        """True when nothing is left to search while a target is unfound (frontier exploration
        with every reachable frontier visited): a caller ends the search as *explored* instead
        of calling plan(), which would raise. Agents that always have an action: False."""
        return False

    def belief_grid(self) -> BeliefGrid | None:
        """The levels and voxel size of :meth:`object_belief` (None: not an octree)."""
        return None

    def set_planner(self, planner) -> None:
        """Replace the planner (a ``PlannerConfig``) of a built agent; NotImplementedError if
        this agent cannot."""
        raise NotImplementedError(f"{type(self).__name__} cannot change its planner once built")

    def update_search_region(self, point_cloud: np.ndarray | None, camera_pose: Pose) -> None:
        """Fold in a piece of map that answers no action: by default an unsolicited
        :class:`Observation` holding the points (so the frame at ``camera_pose`` counts too)."""
        self.update(Observation(camera_pose=camera_pose, point_cloud=point_cloud))


def search_exhausted(agent: SearchAgent) -> bool:
    """Whether ``agent`` has nothing left to search while a target is unfound: its
    :attr:`~SearchAgent.exhausted` (False for an agent written before it) and not ``done``.
    What the server's replies carry, from an agent in its process or in a worker."""
    return not agent.done and bool(getattr(agent, "exhausted", False))
