"""The parameters of the simulated robot and detector, as a mission file writes them.

``robot: {plugin: sim, params: {...}}`` is checked by :class:`SimRobotParams`,
``detector: {plugin: sim, params: {...}}`` by :class:`SimDetectorParams`. Unknown keys, wrong
types and out-of-range values raise ``ValueError`` naming the key (``params.fov: ...``).
Every default is documented in docs/simulation.md.
"""

from __future__ import annotations

import difflib
from typing import Any, Literal, TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from genmos.sections import check_less
from genmos.sim.worldfile import SHIPPED, get_scenario, is_file_name


class _Params(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class MappingParams(_Params):
    """The depth sensor that builds point clouds (Spot's body cameras plus the raised arm)."""

    fov: float = Field(60.0, gt=0, lt=180, description="vertical field of view (deg)")
    width: int = Field(160, ge=8, le=1024)
    height: int = Field(120, ge=8, le=1024)
    near: float = Field(0.1, gt=0)
    far: float = Field(4.0, gt=0, description="range of the mapping depth (m)")
    yaws: int = Field(8, ge=1, le=64, description="headings per look-around")
    heights: list[float] = Field(default_factory=lambda: [0.5, 1.1], min_length=1)
    pitches_deg: list[float] = Field(default_factory=lambda: [-10.0, 20.0, 50.0], min_length=1)
    voxel: float = Field(0.02, ge=0, description="downsampling voxel (m); 0 keeps every point")
    include_floor: bool = Field(False, description="keep floor points (default: ground removed)")
    spacing: float = Field(
        1.25, gt=0.1, description="standpoint spacing of the whole-area map tour (m)"
    )
    tour_yaws: int = Field(6, ge=1, le=64, description="headings per standpoint of the map tour")
    tour_heights: list[float] = Field(default_factory=lambda: [1.1], min_length=1)
    tour_pitches_deg: list[float] = Field(default_factory=lambda: [15.0, 45.0], min_length=1)
    time_s: float = Field(0.0, ge=0, description="simulated seconds one region look-around costs")

    @model_validator(mode="after")
    def _check(self):
        check_less("near", self.near, "far", self.far)
        return self


class SimRobotParams(_Params):
    """The simulated Spot-like robot and the world it lives in."""

    world: str = Field(
        "lobby",
        description="a shipped scene (lobby, tables, kitchen) or a world file (./my_office.yaml, "
        "relative to the mission file)",
    )
    target_placement: int | Literal["random"] = Field(
        0, description="placement index, or random (uses seed)"
    )
    seed: int = Field(0, ge=0, description="seed of every random choice")
    targets: list[str] | None = Field(
        None, description="targets to put in the world (default: all)"
    )
    distractors: int | None = Field(
        None, ge=0, le=100, description="random_urdfs objects (default: the scenario's)"
    )
    width: int = Field(320, ge=16, le=2048)
    height: int = Field(240, ge=16, le=2048)
    fov: float = Field(
        53.0, gt=0, lt=180, description="vertical field of view (deg); aspect = width/height"
    )
    near: float = Field(0.2, gt=0, description="nearest depth return (m)")
    far: float = Field(1.5, gt=0, description="farthest depth return (m): the camera model's range")
    render_far: float = Field(10.0, gt=0, description="how far the RGB image shows (m)")
    linear_speed: float = Field(1.0, gt=0, description="base speed (m/s)")
    angular_speed: float = Field(0.87, gt=0, description="camera turn speed (rad/s)")
    min_height: float = Field(0.3, ge=0, description="lowest camera height (m)")
    max_height: float = Field(1.2, gt=0, description="highest camera height (m)")
    base_radius: float = Field(0.25, ge=0, description="the base's footprint radius (m)")
    base_height: float = Field(0.7, gt=0, description="the base passes under things above this (m)")
    arm_reach: float = Field(0.8, ge=0, description="horizontal camera distance from the base (m)")
    camera_radius: float = Field(
        0.05, ge=0, description="clearance the camera keeps from obstacles (m)"
    )
    capture_time_s: float = Field(0.0, ge=0, description="simulated seconds per camera frame")
    nav_resolution: float = Field(0.05, gt=0, le=0.5, description="floor grid cell (m)")
    start: list[float] | None = Field(
        None, min_length=5, max_length=5, description="[x, y, camera height, yaw deg, pitch deg]"
    )
    mapping: MappingParams = Field(default_factory=MappingParams)

    @model_validator(mode="after")
    def _check(self):
        if self.world not in SHIPPED and not is_file_name(self.world):
            get_scenario(self.world)  # raises, naming the scenes (and a did-you-mean)
        check_less("near", self.near, "far", self.far)
        if self.far > self.render_far:
            raise ValueError(f"render_far ({self.render_far}) must be >= far ({self.far})")
        check_less("min_height", self.min_height, "max_height", self.max_height)
        return self


class SimDetectorParams(_Params):
    """The simulated detector (segmentation + depth -> detections)."""

    objects: list[str] | None = Field(
        None, description="labels to report (default: every target in view)"
    )
    miss_rate: float = Field(0.0, ge=0, le=1, description="chance a detectable target is missed")
    false_positive_rate: float = Field(
        0.0, ge=0, le=1, description="chance per frame of one false detection"
    )
    min_pixels: int = Field(30, ge=1, description="visible pixels a target needs to be detected")
    max_range: float | None = Field(
        None, gt=0, description="farthest detection (m; default: the depth range)"
    )
    label_only: bool = Field(False, description="report labels without 3D boxes")
    box_pad: float = Field(0.02, ge=0, description="padding added to every box (m)")
    outlier_mads: float = Field(
        4.0, gt=0, description="depth outliers: beyond this many MADs of the median"
    )
    outlier_min: float = Field(
        0.08, ge=0, description="...but never closer than this to the median (m)"
    )
    seed: int = Field(0, ge=0, description="seed of every random choice")


P = TypeVar("P", bound=_Params)


def parse(model: type[P], params: Any, what: str) -> P:
    """Validate ``params`` (a mapping, None or already a ``model``) or raise a ValueError that
    names every bad key as ``params.<key>``."""
    if isinstance(params, model):
        return params
    if params is None:
        params = {}
    if not isinstance(params, dict):
        raise ValueError(f"{what}: params must be a mapping, got {type(params).__name__}")
    try:
        return model.model_validate(params)
    except ValidationError as exc:
        problems = []
        for err in exc.errors():
            path, field, rest = _field_path(model, err["loc"])
            if err["type"] == "extra_forbidden":
                path = (*path, rest)
            loc = ".".join(str(p) for p in path)
            msg = err["msg"].removeprefix("Value error, ")
            if rest is not None and err["type"] != "extra_forbidden" and field is not None:
                # a union's branch failed (e.g. target_placement: int | 'random'): say it once
                msg = f"expected {field.description or field.annotation}, got {err['input']!r}"
                if any(line.startswith(f"params.{loc}:") for line in problems):
                    continue
            elif err["type"] == "extra_forbidden":
                parent = _model_at(model, err["loc"][:-1])
                allowed = sorted(parent.model_fields) if parent else []
                guess = difflib.get_close_matches(str(err["loc"][-1]), allowed, n=1)
                hint = f"did you mean {guess[0]!r}? " if guess else ""
                msg = f"unknown key; {hint}allowed: {', '.join(allowed)}"
            elif "input" in err and err["type"] != "missing" and path:
                msg += f", got {err['input']!r}"
            problems.append(f"params.{loc}: {msg}" if loc else f"params: {msg}")
        raise ValueError(f"{what}: " + "; ".join(problems)) from None


def _field_path(model: type[BaseModel], loc: tuple) -> tuple[tuple, Any, Any]:
    """Split an error location into the leading field names (and list indices), the last field
    reached, and the first part that is not a field (an unknown key or a union branch), if any."""
    path: list = []
    field = None
    current: type[BaseModel] | None = model
    for part in loc:
        if isinstance(part, int):
            path.append(part)
        elif current is not None and part in current.model_fields:
            field = current.model_fields[part]
            path.append(part)
            sub = field.annotation
            current = sub if isinstance(sub, type) and issubclass(sub, BaseModel) else None
        else:
            return tuple(path), field, part
    return tuple(path), field, None


def _model_at(model: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    for part in loc:
        field = model.model_fields.get(part) if isinstance(part, str) else None
        sub = getattr(field, "annotation", None)
        if not (isinstance(sub, type) and issubclass(sub, BaseModel)):
            return None
        model = sub
    return model


def scenario_problems(p: SimRobotParams) -> list[str]:
    """What :meth:`SimRobotDriver.connect` would refuse about ``p`` against its scenario (the
    target names, the placement index, the start inside the room and the camera heights),
    checked without building the world; one ``params.<key>: ...`` line each."""
    try:
        sc = get_scenario(p.world)
    except ValueError as exc:  # a world file that is missing or does not validate
        return [f"params.world: {exc}"]
    problems = []
    if is_file_name(p.world):
        from genmos.sim.worldfile import check_file

        problems += [f"params.world: {line}" for line in check_file(p.world)]
    known = [t.name for t in sc.targets]
    names = known if p.targets is None else list(p.targets)
    unknown = [n for n in names if n not in known]
    if unknown:
        problems.append(
            f"params.targets: scenario {sc.name!r} has no target {unknown[0]!r}; targets: {known}"
        )
    placement = p.target_placement
    if placement == "random":
        if len(names) > len(sc.spots):
            problems.append(
                f"params.target_placement: {len(names)} targets but only {len(sc.spots)} spots"
            )
    elif not 0 <= placement < len(sc.placements):
        problems.append(
            f"params.target_placement: scenario {sc.name!r} has placements "
            f"0..{len(sc.placements) - 1} or 'random', got {placement}"
        )
    if p.start is not None:
        x, y, h = p.start[:3]
        x0, y0, x1, y1 = sc.area
        if not (x0 < x < x1 and y0 < y < y1):
            problems.append(
                f"params.start: base ({x:g}, {y:g}) is outside the {sc.name} room "
                f"(x {x0:g}..{x1:g}, y {y0:g}..{y1:g} m)"
            )
        if not p.min_height <= h <= p.max_height:
            problems.append(
                f"params.start: camera height {h:g} m is outside min_height..max_height "
                f"({p.min_height:g}..{p.max_height:g} m)"
            )
    return problems
