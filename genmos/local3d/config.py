"""Configuration of a 3D local search: its sections, each declared once with the paper's defaults.

:class:`ViewGraphConfig`, :class:`PlannerConfig` and :class:`MotionModel` (and
:class:`~genmos.local3d.observation.DetectorModel`) are pydantic sections
(:class:`genmos.sections.Section`): the agents use them, and the mission schema and the server's
CreatePlanner validate with them, so defaults, bounds and docs live here only.
:class:`Motion` and :class:`Camera` are the mission file's forms of :class:`MotionModel` (deg/s)
and :class:`~genmos.local3d.camera.FrustumCamera` (``fov_deg``), their defaults taken from them.
:class:`LocalSearchConfig` assembles a search (a pydantic dataclass: validated on construction
and on ``dataclasses.replace``). Units: metres, seconds, radians per second; camera angles in
degrees.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import field
from typing import Any, Literal

import pydantic
from pydantic import ConfigDict, Field, model_validator

from genmos.local3d.camera import FrustumCamera
from genmos.local3d.observation import DetectorModel
from genmos.sections import (
    MAX_CAMERA_FAR_M,
    MAX_DEPTH,
    MAX_NUM_SIMS,
    MAX_PLANNING_TIME_S,
    FieldProblem,
    IntRange2,
    OctreeSize,
    Range2,
    Section,
    Vec3,
    VoxelSide,
)

# planner.macro_looks' bound: looks a Move takes at its node as one action
MAX_MACRO_LOOKS = 4
# planner.revisit_cost's bound: a return dearer than this is a ban, not a cost
MAX_REVISIT_COST_S = 100.0


@dataclasses.dataclass(frozen=True)
class TargetSpec:
    """A target: id (the detector's label), size (m, for Find and detection boxes), prior.

    ``prior`` names a prior plugin (:mod:`genmos.plugins.builtin`: ``uniform``, ``occupancy``,
    ``support``, ``groundtruth`` (needs ``prior_params["position"]``), ``from-file``, ``values``
    (``prior_params["values"]`` dense array), or an installed plugin's); ``prior_params`` are
    its params.
    """

    object_id: str
    size: tuple[float, float, float] = (0.1, 0.1, 0.1)
    prior: str = "uniform"
    prior_params: dict[str, Any] = field(default_factory=dict)


#: fixed headings per view-graph node (genmos.local3d.views), by default and at most (the view
#: tables hold a row per view: 32 headings x 5 tilts is four times today's tables)
DEFAULT_HEADINGS = 8
MAX_HEADINGS = 32


class ViewGraphConfig(Section):
    """Belief-dependent view-position graph (paper IV-C, reference parameters)."""

    num_nodes: int = Field(10, ge=2, description="view positions in the graph")
    num_candidates: int = Field(1000, ge=1, description="positions sampled to pick the nodes from")
    degree: IntRange2 = Field((3, 5), description="[min, max] edges per node")
    min_separation: float = Field(0.75, ge=0, description="minimum distance between nodes (m)")
    resample_threshold: float = Field(
        0.4, ge=0, le=1, description="resample when the nodes cover less belief than this"
    )
    height_range: Range2 = Field((0.3, 1.2), description="[min, max] camera height (m)")
    inflation: float = Field(
        0.1, ge=0, le=10, description="obstacle inflation for collision checks (m)"
    )
    score_level: int = Field(2, ge=0, description="octree level used to score positions")
    score_radius: float = Field(
        1.5, gt=0, description="radius around a position that scores it (m)"
    )
    # "visible": a candidate scores the mass it has in line of sight within score_radius (a
    # camera there could see it by turning); "near": all mass within score_radius (the paper's
    # rule, which ranks a low node beside a shelf as high as one that sees over its top)
    score_by: Literal["visible", "near"] = Field(
        "visible",
        description="visible: score a candidate by the belief in line of sight within "
        "score_radius; near: by all belief within it (the paper)",
    )
    # Views per node beyond the fixed 8 headings x 5 tilts, aimed where the belief mass in line
    # of sight of the node is when the views are built (genmos.local3d.views.belief_look_
    # directions): the fixed views can split a small cluster of belief between two frustums,
    # or hold it outside the Find cone.
    belief_looks: int = Field(
        0,
        ge=0,
        le=8,
        description="views per node aimed at the belief mass (besides the fixed headings x 5 tilts)",
    )
    # The fixed views' headings per node, evenly spaced from +x, each at the 5 tilts: with 8
    # (45 deg apart) a 38 deg wide frustum leaves gaps between neighbouring headings, where a
    # small raised surface seen from a few positions only (a low table top) can fall; 16 close
    # them. Every table sized by the views per node follows (build time and memory grow with it).
    headings: int = Field(
        DEFAULT_HEADINGS,
        ge=1,
        le=MAX_HEADINGS,
        description=f"fixed view headings per node, each at 5 tilts (1-{MAX_HEADINGS}; "
        f"{DEFAULT_HEADINGS}: 45 deg apart)",
    )
    # Nodes added to a freshly sampled graph (every one but the search's first), one at a
    # time, where they see the most of the belief peak that no view of the graph sees
    # (genmos.local3d.peak_cover): a shelf top above most camera heights scores low against
    # the open room and could stay unseen all search.
    cover_peak: int = Field(
        0,
        ge=0,
        le=4,
        description="nodes added to each resampled graph to see the belief peak no view sees",
    )
    # At least this many nodes (the robot's own included) at or above high_min_height: nodes
    # are picked by the mass they see, which favours low ones (floor under furniture), and a
    # camera below a table top cannot see what lies on it. 0: the nodes as scored.
    high_nodes: int = Field(
        0, ge=0, description="nodes kept at or above high_min_height (0: as scored)"
    )
    high_min_height: float = Field(
        0.7, ge=0, description="camera height (m) a node must reach to count for high_nodes"
    )

    @pydantic.field_validator("headings", mode="before")
    @classmethod
    def _headings_not_bool(cls, v: Any) -> Any:
        if isinstance(v, bool):  # True would pass as 1 heading
            raise ValueError(f"expected a whole number of headings (1-{MAX_HEADINGS}), got {v}")
        return v

    @model_validator(mode="after")
    def _check_high_nodes(self) -> ViewGraphConfig:
        if self.high_nodes > self.num_nodes:
            raise FieldProblem(
                ("high_nodes",),
                f"high_nodes {self.high_nodes} is more than num_nodes {self.num_nodes}: lower high_nodes "
                "or raise num_nodes",
            )
        if self.high_nodes and not (
            self.height_range[0] <= self.high_min_height < self.height_range[1]
        ):
            raise FieldProblem(
                ("high_min_height",),
                f"high_min_height {self.high_min_height} m is outside height_range {tuple(self.height_range)}: "
                "no candidate could be high; pick a height in it",
            )
        return self


class PlannerConfig(Section):
    """``kind``: pouct | random | greedy, or frontier (global level only: frontier exploration,
    :mod:`genmos.global2d.frontier`). POUCT parameters as in pomdp-py.

    Checked strictly: a setting typed wrong (``num_sims: true``, ``turn_in_place: "yes"``) is
    refused, not coerced, in mission files and CreatePlanner alike.
    """

    model_config = ConfigDict(strict=True)

    kind: Literal["pouct", "random", "greedy", "frontier"] = Field(
        "pouct", description="pouct | random | greedy | frontier (hierarchical.planner only)"
    )
    num_sims: int = Field(200, ge=1, le=MAX_NUM_SIMS, description="POUCT simulations per step")
    max_depth: int = Field(8, ge=1, le=MAX_DEPTH, description="POUCT search depth")
    exploration_const: float = Field(1000.0, ge=0, description="POUCT UCB constant")
    discount: float = Field(0.95, gt=0, le=1, description="reward discount factor")
    planning_time: float = Field(
        -1.0,
        le=MAX_PLANNING_TIME_S,
        description="seconds per step; -1 plans by num_sims instead",
    )
    # The Look after a Move: "target" faces an unfound target of the sampled state (the paper);
    # "belief" is the view the robot will really take there (most belief mass in view), which
    # keeps the planner from valuing a node by every direction it could look in at once.
    implicit_look: Literal["belief", "target"] = Field(
        "belief",
        description="the Look after a Move in planning: belief (the view the robot will take) "
        "or target (faces a target of the sampled state, as in the paper)",
    )
    turn_in_place: bool = Field(
        True, description="offer a Move to the robot's own node: turn in place to another view"
    )
    rollout: Literal["state", "observed"] = Field(
        "state",
        description="POUCT's rollout: state (heads for the sampled state's targets, the paper's) "
        "or observed (Finds from the simulated observations, heads for an independent belief "
        "sample)",
    )
    reuse_tree: bool = Field(
        False,
        description="POUCT keeps its tree between steps: the next plan starts from the branch of "
        "the Move taken and the observation got (its simulations count toward num_sims)",
    )
    look_around: int = Field(
        1,
        ge=1,
        le=4,
        description="looks the planner chains at a node: a turn in place after a look there "
        "takes the node's next look, the best at what the looks before left unseen (1: the "
        "same look again, today's)",
    )
    look_around_share: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        description="with look_around > 1, a chained look is kept only if it sees at least this "
        "share of the belief mass the node's first look sees (0: every look that adds mass)",
    )
    # The two-look Move: a node's best look often leaves the mass beside it unseen, and the
    # planner, valuing a node by one look, left after it and came back for the rest (a return
    # crossing the room). With more looks a Move is one action that takes them in turn until
    # one detects a target, so a node is valued by what its looks see together without the
    # tree being deepened by turns; the robot takes the looks it planned.
    macro_looks: int = Field(
        1,
        ge=1,
        le=MAX_MACRO_LOOKS,
        description="looks a planned Move to another node takes there as one action: the "
        "node's best look, then while nothing is detected the best at what the looks before "
        "left unseen (1: one look, today's)",
    )
    macro_looks_share: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        allow_inf_nan=False,
        description="with macro_looks > 1, a Move's next look is kept only if it sees at least "
        "this share of the belief mass the node's first look sees (0: every look that adds "
        "mass)",
    )
    # The memory of visits: the views' seen volume already lowers the belief where the robot
    # looked; what the belief does not hold is the travel a return costs, and with chained
    # looks or a flat belief the root's Moves are within noise of each other, so the robot
    # crossed the room again and again. A return then needs a reason worth this much.
    revisit_cost: float = Field(
        0.0,
        ge=0.0,
        le=MAX_REVISIT_COST_S,
        allow_inf_nan=False,
        description="seconds a planned Move back to a node the robot has been at (a frame "
        "taken there) costs more than its travel; a turn in place does not (0: no memory, "
        "today's)",
    )
    # What revisit_cost remembers. node: a Move back to a node charges it, whichever way the
    # robot will look there (a return to look another way pays the crossing too). view: any
    # planned action (a Move or a turn in place) that lands on a view already taken pays it, a
    # view taken when a frame's camera stood within REFUSED_M of the view's position with its
    # axis within the camera's half field of view of the view's: a near node's other looks free.
    revisit_by: Literal["node", "view"] = Field(
        "node",
        description="what revisit_cost charges: node (a Move back to a node the robot has been "
        "at) or view (any action landing on a view already taken: within 0.15 m and the "
        "camera's half field of view of a frame's pose)",
    )
    # Discount by time, not by step: an action counts as (its seconds / seconds_per_step)
    # steps for the discount and the depth (None: every action is one step). A far Move then
    # weighs what it costs; a short turn in place stays one step. The 3D planner's; the global
    # 2D level has HierarchicalConfig's own.
    seconds_per_step: float | None = Field(
        2.0,
        gt=0,
        description="discount by time: an action counts as its seconds / seconds_per_step "
        "steps (null: every action is one step)",
    )

    @model_validator(mode="after")
    def _time(self):
        if self.planning_time != -1 and self.planning_time <= 0:
            raise FieldProblem(
                ("planning_time",),
                f"expected -1 (use num_sims) or > 0 seconds, got {self.planning_time}",
            )
        return self


class MotionModel(Section):
    """Robot speed: translation (m/s) and rotation (rad/s); moves cost time accordingly."""

    speed: float = Field(1.0, gt=0, description="translation speed (m/s)")
    turn_speed: float = Field(0.87, gt=0, description="rotation speed (rad/s)")


_MOTION = MotionModel.model_fields


class Motion(Section):
    """The mission file's robot speeds: :class:`MotionModel` with the rotation in deg/s."""

    speed: float = Field(_MOTION["speed"].default, gt=0, description=_MOTION["speed"].description)
    turn_speed: float = Field(
        math.degrees(_MOTION["turn_speed"].default), gt=0, description="rotation speed (deg/s)"
    )

    def model(self) -> MotionModel:
        return MotionModel(speed=self.speed, turn_speed=math.radians(self.turn_speed))


_FRUSTUM = FrustumCamera()


class Camera(Section):
    """The mission file's camera frustum (:class:`~genmos.local3d.camera.FrustumCamera`)."""

    fov_deg: float = Field(_FRUSTUM.fov, gt=0, lt=180, description="vertical field of view (deg)")
    aspect: float = Field(_FRUSTUM.aspect, gt=0, description="image width / height")
    near: float = Field(_FRUSTUM.near, ge=0, description="nearest depth seen (m)")
    far: float = Field(
        _FRUSTUM.far, gt=0, le=MAX_CAMERA_FAR_M, description="farthest depth seen (m)"
    )

    @model_validator(mode="after")
    def _depths(self):
        if self.near >= self.far:
            raise FieldProblem(("near",), f"must be less than far ({self.far} m), got {self.near}")
        return self

    def frustum(self) -> FrustumCamera:
        return FrustumCamera(fov=self.fov_deg, aspect=self.aspect, near=self.near, far=self.far)

    @classmethod
    def of(cls, camera: FrustumCamera) -> Camera:
        return cls(fov_deg=camera.fov, aspect=camera.aspect, near=camera.near, far=camera.far)


Box = tuple[tuple[float, float, float], tuple[float, float, float]]


@pydantic.dataclasses.dataclass(
    frozen=True, config=ConfigDict(arbitrary_types_allowed=True, allow_inf_nan=False)
)
class LocalSearchConfig:
    """Everything a :class:`~genmos.local3d.agent.LocalSearchAgent` needs besides the map.

    The octree is ``octree_size`` voxels of ``resolution`` m; it is placed with its minimum corner
    at ``origin`` (default: centred on ``region_box`` horizontally, bottom at its floor).
    """

    targets: tuple[TargetSpec, ...]
    octree_size: OctreeSize = Field(32, description="voxels a side of the 3D octree (a power of 2)")
    resolution: VoxelSide = Field(0.1, gt=0, description="side of a ground voxel (m)")
    region_box: Box | None = None
    origin: Vec3 | None = Field(
        None, description="minimum corner of the octree (m); default: centred on the area"
    )
    occupancy_fill_height: bool = Field(
        False, description="also search below obstacles (under tables...)"
    )
    camera: FrustumCamera = field(default_factory=FrustumCamera)
    detector: DetectorModel = field(default_factory=DetectorModel)
    view_graph: ViewGraphConfig = field(default_factory=ViewGraphConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    motion: MotionModel = field(default_factory=MotionModel)
    find_angle_deg: float = Field(
        30.0, gt=0, le=180, description="Find counts targets within this angle of view"
    )
    # "centre": a voxel of a frame is seen or not by the one line to its centre; "subrays": by
    # the share f of the lines to its eight octant centres that are clear, and a no-detection
    # multiplies it by 1 - f (1 - beta) (a half-hidden small target is half seen, as by a
    # detector at half the voxel's side). The belief update's; the planner's tables keep centres.
    line_of_sight: Literal["centre", "subrays"] = Field(
        "centre",
        description="the belief update's line of sight: centre (one line per voxel) or subrays "
        "(the share of 8 lines to a voxel's octants that are clear, a fractional beta)",
    )
    seed: int = 0
