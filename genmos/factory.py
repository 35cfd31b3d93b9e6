"""Agents built from their config: validated agent sections -> LocalSearchAgent / HierarchicalSearch.

The one place that turns an :class:`~genmos.spec.AgentSpec` (targets, search, area, seed) into
the agents' configs (:func:`local_config`, :func:`hierarchical_config`: the sections are the
agents' own classes, so this only assembles them) and into an agent (:func:`agent_for`). Both
the mission runner (``genmos.mission.build``) and the gRPC server (``genmos.server.agents``) use
it; it imports neither.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from genmos.agent import SearchAgent
from genmos.geometry import Pose
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import LocalSearchConfig, TargetSpec
from genmos.spec import AgentSpec, MissionError, parse


def agent_spec(d: Mapping[str, Any]) -> AgentSpec:
    """Validate agent sections (a mapping with ``targets`` and optionally ``search``, ``area``,
    ``seed``); raises :class:`~genmos.spec.MissionError` naming every bad field."""
    return parse(dict(d) if isinstance(d, Mapping) else d, AgentSpec)


def frustum(spec: AgentSpec, default: FrustumCamera | None = None) -> FrustumCamera:
    """The spec's camera, or ``default`` (the robot's), or the default frustum."""
    c = spec.search.camera
    if c is None:
        return default or FrustumCamera()
    return c.frustum()


def region_box(spec: AgentSpec, point_cloud: np.ndarray | None = None):
    """The area as ((min xyz), (max xyz)): its bounds, or the point cloud's bounding box."""
    if spec.area.bounds is not None:
        return (tuple(spec.area.bounds.min), tuple(spec.area.bounds.max))
    if point_cloud is not None and len(point_cloud):
        pts = np.asarray(point_cloud, dtype=float)
        return (tuple(map(float, pts.min(axis=0))), tuple(map(float, pts.max(axis=0))))
    return None


def target_specs(spec: AgentSpec) -> tuple[TargetSpec, ...]:
    return tuple(
        TargetSpec(
            object_id=t.id,
            size=tuple(t.size),
            prior=t.prior.name,
            prior_params=dict(t.prior.params),
        )
        for t in spec.targets
    )


def local_config(
    spec: AgentSpec,
    *,
    camera: FrustumCamera | None = None,
    point_cloud: np.ndarray | None = None,
    seed: int | None = None,
) -> LocalSearchConfig:
    """The validated agent sections as a LocalSearchConfig (in hierarchical mode: the config
    of one local region, with the hierarchical octree size and resolution)."""
    s = spec.search
    if s.mode == "hierarchical":
        size, res, origin = s.hierarchical.local_octree_size, s.hierarchical.local_resolution, None
    else:
        size, res, origin = s.octree_size, s.resolution, s.origin
    return LocalSearchConfig(
        targets=target_specs(spec),
        octree_size=size,
        resolution=res,
        region_box=region_box(spec, point_cloud),
        origin=origin,
        occupancy_fill_height=s.occupancy_fill_height,
        camera=frustum(spec, camera),
        detector=s.detector_model,
        view_graph=s.view_graph,
        planner=s.planner,
        motion=s.motion.model(),
        find_angle_deg=s.find_angle_deg,
        line_of_sight=s.line_of_sight,
        seed=spec.seed if seed is None else int(seed),
    )


def hierarchical_config(
    spec: AgentSpec, local: LocalSearchConfig, point_cloud: np.ndarray | None = None
):
    """The ``search.hierarchical`` section as a genmos.global2d HierarchicalConfig; ``local``
    (from :func:`local_config`) is the template of every local 3D search."""
    from genmos.global2d.config import RUNTIME_FIELDS, HierarchicalConfig

    h = spec.search.hierarchical
    shared = {
        k: getattr(h, k) for k in HierarchicalConfig.__pydantic_fields__ if k not in RUNTIME_FIELDS
    }
    return HierarchicalConfig(
        targets=local.targets,
        area_box=region_box(spec, point_cloud),
        local=local,
        seed=local.seed,
        **shared,
    )


def agent_for(
    spec: AgentSpec,
    config: LocalSearchConfig,
    point_cloud: np.ndarray | None,
    camera_pose: Pose,
    registry: Any = None,
) -> SearchAgent:
    """The in-process agent for validated agent sections and their :func:`local_config` (which
    the caller may have adjusted): LocalSearchAgent, HierarchicalSearch, or FrontierSearch
    (hierarchical with ``planner.kind: frontier``), exploring with ``area.point_cloud:
    explore``. The targets' priors
    are looked up in ``registry`` (default: the installed plugins)."""
    if spec.search.mode == "hierarchical":
        try:
            from genmos.global2d import hierarchy
        except ModuleNotFoundError as exc:
            raise MissionError(
                [
                    f"search.mode: hierarchical search is not available in this build ({exc}); use mode: local"
                ]
            ) from None
        h = hierarchical_config(spec, config, point_cloud)
        explore = spec.area.point_cloud == "explore"  # the map grows from the frames' points
        if h.planner.kind == "frontier":
            from genmos.global2d.frontier import FrontierSearch

            return FrontierSearch(h, point_cloud, camera_pose, registry=registry, explore=explore)
        return hierarchy.HierarchicalSearch(
            h, point_cloud, camera_pose, registry=registry, explore=explore
        )
    from genmos.local3d.agent import LocalSearchAgent

    return LocalSearchAgent(config, point_cloud, camera_pose, registry=registry)
