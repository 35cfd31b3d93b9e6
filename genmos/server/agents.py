"""How the server turns CreateAgent / CreatePlanner config bytes into a search agent.

An :class:`AgentBuilder` parses the YAML config eagerly (so a malformed config fails at
CreateAgent with a message naming the field) and builds the agent once UpdateSearchRegion brings
the map. Builders are chosen by name when the server starts (``genmos serve --agent NAME``),
never from a string inside a client's config.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from genmos import yamlio
from genmos.agent import SearchAgent
from genmos.geometry import Box3D, Pose
from genmos.local3d.config import PlannerConfig

MAX_CONFIG_BYTES = 1 << 20


class AgentBuilder(Protocol):
    """Parses configs and builds agents for one kind of search."""

    def parse(self, config: dict[str, Any]) -> Any:
        """Validate a config mapping; raise ValueError naming the bad field."""

    def with_planner(self, parsed: Any, planner: PlannerConfig) -> Any:
        """The parsed config with its planner replaced."""

    def estimate_bytes(self, parsed: Any) -> int:
        """The memory the agent of this config will take, about (genmos.server.memory)."""

    def build(
        self,
        parsed: Any,
        point_cloud: np.ndarray | None,
        camera_pose: Pose,
        region_box: Box3D | None,
    ) -> SearchAgent:
        """Build the agent from the first UpdateSearchRegion."""


def load_yaml_mapping(data: bytes, field: str = "config") -> dict[str, Any]:
    """Config bytes -> mapping (:func:`genmos.yamlio.load`: safe, bounded aliases, depth and
    size, no duplicate keys); ValueError with the reason otherwise."""
    if len(data) > MAX_CONFIG_BYTES:
        raise ValueError(f"{field}: {len(data)} bytes, more than the {MAX_CONFIG_BYTES} allowed")
    try:
        value, _ = yamlio.load(data, field, max_bytes=MAX_CONFIG_BYTES)
    except yamlio.YamlError as exc:
        at = f" at line {exc.line}" if exc.line else ""
        at += f", column {exc.column}" if exc.line and exc.column else ""
        problem = exc.problem.removeprefix("YAML syntax error: ")
        raise ValueError(f"{field}: invalid YAML{at}: {problem}") from None
    if value is None:
        value = {}
    if not isinstance(value, dict):
        raise ValueError(
            f"{field}: expected a YAML mapping (key: value lines), got {type(value).__name__}"
        )
    return value


def planner_from_dict(d: dict[str, Any]) -> PlannerConfig:
    """A planner mapping (optionally under a ``planner:`` key) -> PlannerConfig, checked by the
    planner section itself: CreatePlanner takes what a mission's ``search.planner`` takes, with
    the same messages (prefixed ``planner.``)."""
    from genmos.spec import MissionError, parse

    if set(d) == {"planner"} and isinstance(d["planner"], dict):
        d = d["planner"]
    try:
        return parse(dict(d), PlannerConfig)
    except MissionError as exc:
        raise ValueError("; ".join(f"planner.{e}" for e in exc.errors)) from None


class EchoBuilder:
    """Builds :class:`genmos.server.echo.EchoAgent` (protocol tests, overhead benchmarks)."""

    def __init__(self, data_dir: Path | None = None):
        self.data_dir = data_dir  # the echo agent reads no files

    def parse(self, config: dict[str, Any]) -> Any:
        from genmos.server.echo import EchoConfig

        return EchoConfig.from_dict(config)

    def estimate_bytes(self, parsed: Any) -> int:
        return (1 << 20) + 8 * parsed.grid**3 * (len(parsed.targets) + 1)

    def with_planner(self, parsed: Any, planner: PlannerConfig) -> Any:
        return dataclasses.replace(parsed, planner=planner)

    def build(self, parsed, point_cloud, camera_pose, region_box) -> SearchAgent:
        from genmos.server.echo import EchoAgent

        if region_box is not None:
            parsed = dataclasses.replace(
                parsed, region=(tuple(region_box.min), tuple(region_box.max))
            )
        return EchoAgent(parsed, point_cloud, camera_pose)


@dataclass(frozen=True)
class GenmosConfig:
    """A validated agent config (``genmos.spec.AgentSpec``) and a CreatePlanner override."""

    spec: Any
    planner: PlannerConfig | None = None


class GenmosBuilder:
    """The real agents: a mission file's agent sections (targets, search, area, seed) ->
    LocalSearchAgent (``search.mode: local``) or HierarchicalSearch (``hierarchical``).

    ``data_dir``: the only folder whose files a config may name (None: no files at all)."""

    def __init__(self, data_dir: Path | None = None):
        self.data_dir = data_dir

    def parse(self, config: dict[str, Any]) -> GenmosConfig:
        try:
            from genmos.factory import agent_spec
        except ModuleNotFoundError as exc:
            raise ValueError(
                f"config: this server cannot parse agent configs ({exc.name} is not available); "
                "start it with `genmos serve --agent echo` for protocol tests"
            ) from None
        from genmos.server.files import confine_prior_paths

        return GenmosConfig(confine_prior_paths(agent_spec(config), self.data_dir))

    def with_planner(self, parsed: GenmosConfig, planner: PlannerConfig) -> GenmosConfig:
        return dataclasses.replace(parsed, planner=planner)

    def estimate_bytes(self, parsed: GenmosConfig) -> int:
        from genmos.server.memory import agent_spec_bytes

        return agent_spec_bytes(parsed.spec)

    def build(self, parsed: GenmosConfig, point_cloud, camera_pose, region_box) -> SearchAgent:
        # One place builds agents from agent sections, for missions and the server alike.
        from genmos.factory import agent_for, local_config

        spec = parsed.spec
        config = local_config(spec, point_cloud=point_cloud)
        if region_box is not None:
            lo, hi = region_box.min, region_box.max
            config = dataclasses.replace(
                config, region_box=(tuple(map(float, lo)), tuple(map(float, hi)))
            )
        if parsed.planner is not None:  # CreatePlanner sets the (local) 3D planner
            config = dataclasses.replace(config, planner=parsed.planner)
        return agent_for(spec, config, point_cloud, camera_pose)


BUILDERS: dict[str, Callable[..., AgentBuilder]] = {"genmos": GenmosBuilder, "echo": EchoBuilder}
