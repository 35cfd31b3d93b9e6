"""From a validated mission to the objects that run it: agent configs, plugins, priors, agents.

- :func:`agent_config_from_dict`: a mission's (or agent sections') ``search`` / ``targets`` /
  ``area`` as a :class:`~genmos.local3d.config.LocalSearchConfig` (through :mod:`genmos.factory`,
  which builds agents for the runner and the gRPC server alike).
- :func:`check_mission`: every plugin name and params of a mission, checked against the installed
  plugins (factories construct light, so this connects to nothing), and the files it names.
  Priors are plugins (the built-in ones too); the agents look them up in the registry.
- :func:`make_agent`: the local, hierarchical or remote agent for a mission.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from genmos.factory import (  # noqa: F401 - agent construction, re-exported for its users
    agent_for,
    frustum,
    hierarchical_config,
    local_config,
    region_box,
    target_specs,
)
from genmos.geometry import Pose
from genmos.local3d.camera import FrustumCamera
from genmos.local3d.config import Camera, LocalSearchConfig
from genmos.mission.schema import AgentSpec, Mission, MissionError, parse
from genmos.plugins.manager import PluginError, PluginRegistry
from genmos.spec import MAP_SOURCES


def agent_spec_from_dict(d: Mapping[str, Any]) -> AgentSpec:
    """Validate an agent config (targets, search, area, seed) or a whole mission dict."""
    model = Mission if isinstance(d, Mapping) and ("robot" in d or "detector" in d) else AgentSpec
    return parse(dict(d) if isinstance(d, Mapping) else d, model)


def agent_config_from_dict(
    d: Mapping[str, Any],
    *,
    camera: FrustumCamera | None = None,
    point_cloud: np.ndarray | None = None,
    seed: int | None = None,
) -> LocalSearchConfig:
    """The :class:`LocalSearchConfig` described by ``d`` (raises :class:`MissionError`).

    ``d`` holds ``targets`` and optionally ``search``, ``area``, ``seed`` (as in a mission file,
    which is accepted whole too). ``camera`` is used when ``search.camera`` is absent (e.g. the
    robot's camera model); ``point_cloud`` gives the area when ``area.bounds`` is absent.
    """
    return local_config(agent_spec_from_dict(d), camera=camera, point_cloud=point_cloud, seed=seed)


def agent_config_from_yaml(text: str | bytes, **kwargs) -> LocalSearchConfig:
    """:func:`agent_config_from_dict` on YAML text (e.g. gRPC ``CreateAgent`` config bytes)."""
    from genmos.mission.schema import read_yaml

    data, _ = read_yaml(text, "config")
    if not isinstance(data, Mapping):
        raise MissionError(["config: expected a mapping with targets: and search:"])
    return agent_config_from_dict(data, **kwargs)


def agent_yaml(spec: AgentSpec, camera: FrustumCamera | None = None) -> str:
    """The agent sections as YAML (what a remote genmos server's CreateAgent is sent)."""
    data = spec.model_dump(mode="json", include=set(AgentSpec.model_fields), exclude_unset=True)
    if spec.search.camera is None and camera is not None:
        data.setdefault("search", {})["camera"] = Camera.of(camera).model_dump(mode="json")
    return yaml.safe_dump(data, sort_keys=False)


# --- paths, plugins, priors ----------------------------------------------------------------------


def _relative_path(value: Any) -> bool:
    return isinstance(value, str) and value.startswith(("./", "../"))


def resolve_paths(mission: Mission, base_dir: str | Path) -> Mission:
    """Make the mission's file paths (point cloud, from-file priors, and robot and detector
    params written ``./file`` or ``../file``) absolute from ``base_dir``
    (the mission file's folder), so the mission runs from any working directory; raises
    :class:`MissionError` for a path the system cannot use (NUL byte, name too long)."""
    from genmos.mission.paths import absolute_file

    def absolute(p: str, where: str) -> str:
        try:
            return absolute_file(p, base_dir)
        except ValueError as exc:
            raise MissionError([f"{where}: {exc}"]) from None

    area = mission.area
    if area.point_cloud not in MAP_SOURCES:
        area = area.model_copy(
            update={"point_cloud": absolute(area.point_cloud, "area.point_cloud")}
        )
    targets = []
    for i, t in enumerate(mission.targets):
        if t.prior.name == "from-file" and isinstance(t.prior.params.get("path"), str):
            path = absolute(t.prior.params["path"], f"targets[{i}].prior.params.path")
            params = {**t.prior.params, "path": path}
            t = t.model_copy(update={"prior": t.prior.model_copy(update={"params": params})})
        targets.append(t)
    update: dict = {"area": area, "targets": targets}
    for key in ("robot", "detector"):  # plugin params that are "./..." paths (world: ./x.yaml)
        section = getattr(mission, key)
        params = {
            k: absolute(v, f"{key}.params.{k}") if _relative_path(v) else v
            for k, v in section.params.items()
        }
        if params != section.params:
            update[key] = section.model_copy(update={"params": params})
    if mission.server_auth is not None:
        auth = mission.server_auth.model_dump().items()
        files = {k: absolute(v, f"server_auth.{k}") for k, v in auth if v}
        update["server_auth"] = mission.server_auth.model_copy(update=files)
    return mission.model_copy(update=update)


def check_mission(mission: Mission, registry: PluginRegistry) -> list[str]:
    """What a schema cannot see: plugin names and params, files (empty: all fine).

    Call after :func:`resolve_paths`. Plugin factories are called (they construct light)."""
    problems = []
    source = mission.area.point_cloud
    if source not in MAP_SOURCES:
        from genmos.mission.clouds import check_file

        problem = check_file(source)
        if problem is not None:
            problems.append(f"area.point_cloud: {problem}")
    for path, kind, section in (
        ("robot", "robot", mission.robot),
        ("detector", "detector", mission.detector),
    ):
        problems += _try_create(registry, kind, section.plugin, section.params, path)
    for i, t in enumerate(mission.targets):
        if t.prior.name == "values":
            problems.append(
                f"targets[{i}].prior.name: 'values' takes an array and cannot come from a mission file; "
                "use from-file with a .npy or .npz"
            )
            continue
        problems += _try_create(
            registry, "prior", t.prior.name, t.prior.params, f"targets[{i}].prior"
        )
    return problems


def _try_create(
    registry: PluginRegistry, kind: str, name: str, params: dict, path: str
) -> list[str]:
    try:
        registry.get(kind, name)
    except PluginError as exc:
        return [f"{path}.{'name' if kind == 'prior' else 'plugin'}: {exc}"]
    try:
        obj = registry.create(kind, name, params)
    except PluginError as exc:
        return [f"{path}: {exc}"]
    except Exception as exc:  # a factory's own validation (ValueError, TypeError, KeyError...)
        return [f"{path}.params: {exc}"]
    problems = []
    check = getattr(obj, "check_params", None)  # RobotDriver.check_params (optional)
    if callable(check):
        try:
            problems = [f"{path}.{line}" for line in check()]
        except Exception as exc:
            problems = [f"{path}: check_params() of the {kind} failed: {exc}"]
    close = getattr(obj, "close", None)
    if callable(close):  # constructed only to check the params: release anything it holds
        try:
            close()
        except Exception as exc:
            return [*problems, f"{path}: close() of an unconnected {kind} failed: {exc}"]
    return problems


# --- agents -------------------------------------------------------------------------------------


def make_agent(
    mission: Mission,
    registry: PluginRegistry,
    point_cloud: np.ndarray | None,
    camera_pose: Pose,
    camera: FrustumCamera | None = None,
    seed: int | None = None,
):
    """The search agent of a mission: remote (``server:``), hierarchical or local."""
    if mission.server is not None:
        return _remote_agent(mission, point_cloud, camera_pose, camera)
    config = local_config(mission, camera=camera, point_cloud=point_cloud, seed=seed)
    return agent_for(mission, config, point_cloud, camera_pose, registry)


def _remote_agent(mission: Mission, point_cloud, camera_pose, camera):
    """Remote mode seam: ``genmos.client.remote_agent(address, config_yaml, point_cloud,
    camera_pose)`` returns a SearchAgent proxy running on a genmos server."""
    try:
        from genmos import client
    except ModuleNotFoundError as exc:
        raise MissionError(
            [
                f"server: remote mode needs the genmos client, which is not available ({exc}); remove server:"
            ]
        ) from None
    auth = mission.server_auth
    credentials = None if auth is None else client.Credentials(**auth.model_dump())
    return client.remote_agent(
        mission.server,
        agent_yaml(mission, camera),
        point_cloud,
        camera_pose,
        credentials=credentials,
    )
