"""Configuration of the hierarchical (2D global + 3D local) search, declared once with the
paper's defaults.

:class:`GraphConfig2D` is a pydantic section; :class:`HierarchicalConfig` a pydantic dataclass
whose user-facing fields (all but ``targets``, ``area_box``, ``local`` and ``seed``) are also
the mission's ``search.hierarchical`` section (built from them by :mod:`genmos.spec`).
"""

from __future__ import annotations

from dataclasses import field
from typing import Literal

import pydantic
from pydantic import ConfigDict, Field, field_validator

from genmos.local3d.config import Box, LocalSearchConfig, PlannerConfig, TargetSpec
from genmos.sections import IntRange2, Range2, Section, VoxelSide


class GraphConfig2D(Section):
    """Topological graph of 2D view positions (like the 3D view graph, on reachable floor).

    ``resample_threshold``: the graph is resampled when the unfound belief its views see (or its
    Stays search) falls below this fraction of what they covered when it was sampled.

    ``selection``: how the nodes are picked from the scored candidates. ``score``: the best
    scores first (each the mass within ``score_radius``), which puts every node around the few
    places of most mass. ``coverage``: each next node the candidate whose disc holds the most
    mass that no node picked so far holds (greedy coverage), so the nodes spread over all the
    belief; on a floor of many rooms a room of mass then always has a node to go to and stay
    at."""

    num_nodes: int = Field(12, ge=2, description="view positions in the 2D graph")
    num_candidates: int = Field(500, ge=1, description="positions sampled to pick the nodes from")
    min_separation: float = Field(1.0, ge=0, description="minimum distance between nodes (m)")
    degree: IntRange2 = Field((3, 5), description="[min, max] edges per node")
    resample_threshold: float = Field(
        0.4,
        ge=0,
        le=1,
        description="resample when the nodes cover less than this fraction of the belief they "
        "covered when sampled",
    )
    score_radius: float = Field(
        1.5, gt=0, description="radius around a position that scores it (m)"
    )
    selection: Literal["score", "coverage"] = Field(
        "score",
        description="pick nodes by their scores (score) or by the mass no picked node covers "
        "yet (coverage)",
    )


class FrontierConfig(Section):
    """Frontier exploration (``planner.kind: frontier`` at the global level): the look-around.

    ``look_pitches_deg``: at each frontier the robot turns in place through headings one
    horizontal field of view apart, taking a frame at each of these pitches (degrees down).
    ``visited_radius``: frontier cells this close to a place the robot already looked around
    from are dropped, so a frontier no look can clear (a cell seen only past a corner) is not
    visited again and again."""

    look_pitches_deg: tuple[float, ...] = Field(
        (20.0, 50.0),
        min_length=1,
        max_length=8,
        description="pitches (deg down) of the frames of each look-around",
    )
    visited_radius: float = Field(
        0.5, ge=0, description="drop frontier cells this close to a past look-around (m)"
    )

    @field_validator("look_pitches_deg")
    @classmethod
    def _pitches(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if any(not -90.0 <= p <= 90.0 for p in v):
            raise ValueError(f"expected pitches from -90 to 90 degrees, got {list(v)}")
        return v


class HandbackLook(Section):
    """The hand-back look (:mod:`genmos.global2d.handback`): when a local search hands back,
    the robot first takes the frame of its views that sees the most belief over the box's
    raised voxels (``min_height`` over its floor: seats, table tops, boards), if that view
    sees at least ``share`` of the belief the box still holds (and, with ``max_distance``, is
    that near the robot: a look that costs little)."""

    share: float = Field(
        0.02, gt=0, le=1, description="least share of the box's belief the look must see"
    )
    min_height: float = Field(
        0.25, gt=0, description="raised voxels: their centre this far over the box's floor (m)"
    )
    max_distance: float | None = Field(
        None, gt=0, description="only views this near the robot (m; null: any in the box)"
    )


def _global_planner() -> PlannerConfig:
    # Chosen on `genmos bench hier` (20 trials, support prior): with the time discount below,
    # 1000 simulations over 30 steps (150 s) and the belief look found the target in 65% of
    # trials; a discount of 0.8 per 5 s step (the future matters less, so the planner stops
    # putting off a Stay for one more glance) in 75%.
    return PlannerConfig(num_sims=1000, max_depth=30, discount=0.8, implicit_look="belief")


# the fields a HierarchicalConfig gets from the search rather than from its user
RUNTIME_FIELDS = ("targets", "area_box", "local", "seed")


@pydantic.dataclasses.dataclass(
    frozen=True, config=ConfigDict(arbitrary_types_allowed=True, allow_inf_nan=False)
)
class HierarchicalConfig:
    """A 2D global search over ``area_box`` whose Stay action runs a 3D local search.

    Args:
        targets: what to find (ids, sizes; priors uniform / occupancy over the area).
        area_box: world (min, max) of the search area; None: the point cloud's bounds.
        cell_size: 2D cell side (m); 0.3 m is the paper's 0.09 m^2.
        floor_band / obstacle_band: heights (m) of the points that show floor, and obstacles
            for the robot's base (reachability is a flood fill of free floor from the robot).
        occlusion_band: heights (m) of obstacles that block the 2D planning field of view.
        robot_radius: obstacles are inflated by this much for reachability (m).
        camera_height: height (m) of the camera at global view positions.
        map_resolution: voxel size (m) of the coarse 3D map of the whole area (the belief of
            record); rounded up to the local voxels times a power of two, so local octrees sit
            on it by whole voxels.
        local: the template of every 3D local search (octree 32 x 0.1 m by default; its
            targets, seed and region are filled in at hand-over).
        local_mass_threshold: a local search ends when the 2D belief mass of its region (over
            unfound targets, averaged) drops below this fraction of what it was at hand-over.
        local_max_steps: ... or after this many local steps.
        local_max_s: ... or (None: never) at its first plan once it has spent this many
            seconds of total system time (its robot time, planning and updates) since it was
            made or resumed: on a large floor a Stay's share of the budget is bounded by time,
            whatever its steps cost, so the rest goes to boxes not searched yet.
        local_leave_share: ... or (None: never) once its last steps clear less than this share
            of what its first steps cleared (each step's yield: how much the 2D share of its
            region dropped; :data:`~genmos.global2d.handover.LEAVE_WINDOW` steps each, after at
            least twice that many): a search whose box is nearly done hands the time to fresh
            boxes rather than to the last few voxels of this one.
        stay_seen_weight: a Stay places its box (:meth:`~genmos.global2d.handover.
            LocalSearches.box_center`) by the unfound 2D mass with each cell already in a
            frame's 2D field of view counting this share less (None: no discount; 1: only the
            cells not looked at yet count): the mass left where the floor was seen is in hidden
            voxels a box there mostly re-searches, so the box goes where the floor is unseen.
        stay_seen_view: what counts as looked at for ``stay_seen_weight``: ``fan`` (each
            cell in a frame's 2D field of view, whole; the 2D occluders are the map's occlusion
            band, so a cell behind a low couch seen over its back counts as looked at though
            its floor was never seen) or ``voxels`` (per cell, the share of its column's
            belief mass in map voxels a frame's 3D visible volume held, the voxels the frame
            was folded into: a cell counts only as far as its mass was seen).
        stay_reach: a Stay may take the robot up to this path length (m) along the floor to
            a box that does not hold it (:func:`~genmos.global2d.views2d.reach_box_center`: of
            the boxes with a reachable cell this near, at least BOX_MARGIN inside their edges,
            the one with the most mass a Stay's box is placed by), if that box holds more than
            the best box holding the robot: the robot first moves into it, then the local search
            starts there. None: the box must hold the robot. The global model's Stay at each
            node is the same rule from that node.
        handback_look: a local search that hands back first takes one frame at its box's
            raised surfaces (:class:`HandbackLook`; None: never).
        max_local_searches: at most this many local searches are kept (their octrees, views and
            planners); past it the least recently used is dropped. Its beliefs are in the
            record already (every frame it took was written back, and the 2D belief is the
            record's marginal), so a return there makes a fresh search from the record.
        stay_cost: the planner's estimate (s) of what a local search costs.
        local_success: the planner's estimate of the chance a local search finds a target
            that is in its region.
        planner: the global planner; ``kind: frontier`` is frontier exploration instead of the
            2D POMDP (:class:`~genmos.global2d.frontier.FrontierSearch`, with ``frontier``).
        seconds_per_step: the global planner discounts by time: an action counts as its
            duration over this many seconds steps (a Stay, ``stay_cost`` seconds, many of them),
            and ``planner.max_depth`` counts these steps. None: every action is one step.
    """

    targets: tuple[TargetSpec, ...]
    area_box: Box | None = None
    cell_size: VoxelSide = Field(0.3, gt=0, description="side of a 2D belief cell (m)")
    planner: PlannerConfig = Field(
        default_factory=_global_planner, description="the global 2D planner"
    )
    graph: GraphConfig2D = Field(
        default_factory=GraphConfig2D, description="the global graph of 2D view positions"
    )
    frontier: FrontierConfig = Field(
        default_factory=FrontierConfig,
        description="frontier exploration's look-around (with planner.kind: frontier)",
    )
    floor_band: Range2 = Field(
        (-0.1, 0.08), description="[low, high] heights of points that show floor (m)"
    )
    obstacle_band: Range2 = Field(
        (0.1, 1.0), description="[low, high] heights of obstacles to the base (m)"
    )
    occlusion_band: Range2 = Field(
        (0.8, 1.3),
        description="[low, high] heights of obstacles that block the 2D field of view (m)",
    )
    robot_radius: float = Field(0.25, ge=0, description="obstacle inflation for reachability (m)")
    camera_height: float = Field(
        1.0, gt=0, description="camera height at global view positions (m)"
    )
    map_resolution: VoxelSide = Field(
        0.1, gt=0, description="voxel of the coarse 3D map of the whole area (m)"
    )
    local: LocalSearchConfig = field(default_factory=lambda: LocalSearchConfig(targets=()))
    local_mass_threshold: float = Field(
        0.2,
        gt=0,
        le=1,
        description="a local search ends when its region keeps less than this share of its mass",
    )
    local_max_steps: int = Field(15, ge=1, description="... or after this many local steps")
    local_max_s: float | None = Field(
        None,
        gt=0,
        description="... or once it has spent this many seconds of total time since it was "
        "made or resumed (null: never)",
    )
    local_leave_share: float | None = Field(
        None,
        gt=0,
        le=1,
        description="... or once its last steps clear less than this share of what its first "
        "ones cleared (null: never)",
    )
    stay_seen_weight: float | None = Field(
        None,
        gt=0,
        le=1,
        description="a Stay's box is placed by the unfound mass with cells already looked at "
        "counting this share less (null: no discount)",
    )
    stay_seen_view: Literal["fan", "voxels"] = Field(
        "fan",
        description="what stay_seen_weight counts as looked at: fan (cells in a frame's 2D "
        "field of view) or voxels (the share of a column's mass in voxels a frame saw in 3D)",
    )
    stay_reach: float | None = Field(
        None,
        gt=0,
        description="a Stay may first move the robot this far along the floor (m) to the box "
        "of most mass in reach (null: the box must hold the robot)",
    )
    handback_look: HandbackLook | None = Field(
        None,
        description="before a local search hands back, one look at its box's raised surfaces "
        "(null: none)",
    )
    # a lobby search (300 s, local searches of 30-45 s) makes fewer than 16: unchanged there
    max_local_searches: int = Field(
        16, ge=1, description="local searches kept; past it the least recently used is dropped"
    )
    # stay_cost / local_success: what a 15-step local search takes and clears of its box in the
    # lobby (about 30-45 s, 50-60% of the box's mass).
    stay_cost: float = Field(
        30.0, ge=0, description="the planner's estimate of a local search's cost (s)"
    )
    local_success: float = Field(
        0.6,
        gt=0,
        le=1,
        description="the planner's estimate of a local search finding a target in its region",
    )
    seconds_per_step: float | None = Field(
        5.0,
        gt=0,
        description="the global planner discounts by time: an action counts as its duration "
        "over this many seconds steps (null: every action one step)",
    )
    seed: int = 0
