"""Configuration of a 3D local search: plain dataclasses with the paper's defaults.

The mission file (``genmos.mission``) and the gRPC ``CreateAgent`` config both map onto these.
Units: metres, seconds, radians per second; angles in the camera are degrees.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from genmos.local3d.camera import FrustumCamera
from genmos.local3d.observation import DetectorModel


@dataclass(frozen=True)
class TargetSpec:
    """A target: id (the detector's label), size (m, for Find and detection boxes), prior.

    ``prior`` names a prior: ``uniform``, ``occupancy``, ``groundtruth`` (needs
    ``prior_params["position"]``), ``values`` (``prior_params["values"]`` dense array), or an
    installed prior plugin.
    """

    object_id: str
    size: tuple[float, float, float] = (0.1, 0.1, 0.1)
    prior: str = "uniform"
    prior_params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ViewGraphConfig:
    """Belief-dependent view-position graph (paper IV-C, reference parameters)."""

    num_nodes: int = 10
    num_candidates: int = 1000
    degree: tuple[int, int] = (3, 5)
    min_separation: float = 0.75
    resample_threshold: float = 0.4
    height_range: tuple[float, float] = (0.3, 1.2)
    inflation: float = 0.1
    score_level: int = 2  # octree level used to score the belief around a position
    score_radius: float = 1.5  # metres around a position that count as "around" it
    # "visible": a candidate scores the mass it has in line of sight within score_radius (a
    # camera there could see it by turning); "near": all mass within score_radius (the paper's
    # rule, which ranks a low node beside a shelf as high as one that sees over its top)
    score_by: str = "visible"


@dataclass(frozen=True)
class PlannerConfig:
    """``kind``: pouct | random | greedy. POUCT parameters as in pomdp-py."""

    kind: str = "pouct"
    num_sims: int = 200
    max_depth: int = 8
    exploration_const: float = 1000.0
    discount: float = 0.95
    planning_time: float = -1.0  # seconds; -1 plans by num_sims
    # The Look after a Move: "target" faces an unfound target of the sampled state (the paper);
    # "belief" is the view the robot will really take there (most belief mass in view), which
    # keeps the planner from valuing a node by every direction it could look in at once.
    # On `genmos bench paper --only occupancy-32-pouct` (20 trials): belief 95% / 45.5 s,
    # target 75% / 78.3 s.
    implicit_look: str = "belief"
    # Moves include one to the robot's own node: a turn in place to its best view there.
    turn_in_place: bool = True
    # Discount by time, not by step: an action counts as (its seconds / seconds_per_step)
    # steps for the discount and the depth (None: every action is one step). A far Move then
    # weighs what it costs; a short turn in place stays one step. On `genmos bench paper --only
    # occupancy-32-pouct` (20 trials): 2.0 -> 95% / 39.7 s, None -> 95% / 55.4 s (same
    # machine load). The 3D planner's; the global 2D level has HierarchicalConfig's own.
    seconds_per_step: float | None = 2.0


@dataclass(frozen=True)
class MotionModel:
    """Robot speed: translation (m/s) and rotation (rad/s); moves cost time accordingly."""

    speed: float = 1.0
    turn_speed: float = 0.87


@dataclass(frozen=True)
class LocalSearchConfig:
    """Everything a :class:`~genmos.local3d.agent.LocalSearchAgent` needs besides the map.

    The octree is ``octree_size`` voxels of ``resolution`` m; it is placed with its minimum corner
    at ``origin`` (default: centred on ``region_box`` horizontally, bottom at its floor).
    """

    targets: tuple[TargetSpec, ...]
    octree_size: int = 32
    resolution: float = 0.1
    region_box: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    origin: tuple[float, float, float] | None = None
    occupancy_fill_height: bool = False
    camera: FrustumCamera = field(default_factory=FrustumCamera)
    detector: DetectorModel = field(default_factory=DetectorModel)
    view_graph: ViewGraphConfig = field(default_factory=ViewGraphConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    motion: MotionModel = field(default_factory=MotionModel)
    find_angle_deg: float = 30.0  # Find counts detected targets within this angle of the view axis
    seed: int = 0
