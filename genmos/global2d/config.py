"""Configuration of the hierarchical (2D global + 3D local) search, with the paper's defaults."""

from __future__ import annotations

from dataclasses import dataclass, field

from genmos.local3d.config import LocalSearchConfig, PlannerConfig, TargetSpec


@dataclass(frozen=True)
class GraphConfig2D:
    """Topological graph of 2D view positions (like the 3D view graph, on reachable floor).

    ``resample_threshold``: the graph is resampled when the unfound belief its views see (or its
    Stays search) falls below this fraction of what they covered when it was sampled."""

    num_nodes: int = 12
    num_candidates: int = 500
    min_separation: float = 1.0
    degree: tuple[int, int] = (3, 5)
    resample_threshold: float = 0.4
    score_radius: float = 1.5


@dataclass(frozen=True)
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
        stay_cost: the planner's estimate (s) of what a local search costs.
        local_success: the planner's estimate of the chance a local search finds a target
            that is in its region.
        seconds_per_step: the global planner discounts by time: an action counts as its
            duration over this many seconds steps (a Stay, ``stay_cost`` seconds, many of them),
            and ``planner.max_depth`` counts these steps. None: every action is one step.
    """

    targets: tuple[TargetSpec, ...]
    area_box: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    cell_size: float = 0.3
    floor_band: tuple[float, float] = (-0.1, 0.08)
    obstacle_band: tuple[float, float] = (0.1, 1.0)
    occlusion_band: tuple[float, float] = (0.8, 1.3)
    robot_radius: float = 0.25
    camera_height: float = 1.0
    map_resolution: float = 0.1
    graph: GraphConfig2D = field(default_factory=GraphConfig2D)
    # Chosen on `genmos bench hier` (20 trials, support prior): with the time discount below,
    # 1000 simulations over 30 steps (150 s) and the belief look found the target in 65% of
    # trials; a discount of 0.8 per 5 s step (the future matters less, so the planner stops
    # putting off a Stay for one more glance) in 75%.
    planner: PlannerConfig = field(
        default_factory=lambda: PlannerConfig(
            num_sims=1000, max_depth=30, discount=0.8, implicit_look="belief"
        )
    )
    local: LocalSearchConfig = field(default_factory=lambda: LocalSearchConfig(targets=()))
    local_mass_threshold: float = 0.2
    local_max_steps: int = 15
    stay_cost: float = 30.0
    local_success: float = 0.6
    seconds_per_step: float | None = 5.0
    seed: int = 0
    # stay_cost / local_success: what a 15-step local search takes and clears of its box in the
    # lobby (about 30-45 s, 50-60% of the box's mass).
