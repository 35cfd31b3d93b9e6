"""The mission file schema (pydantic v2) and its error messages.

A mission file is YAML; :func:`load_mission` reads and validates it and raises
:class:`MissionError` listing every problem as ``path: what is wrong; the fix``, with the line
number where the file has one, e.g. ``mission.yaml:14: targets[1].size: expected 3 positive
numbers in metres, got [0.1, 0]``. Unknown keys are rejected (with a "did you mean").

Units: metres, seconds, degrees (and m/s, deg/s). Every key is documented in docs/missions.md;
the ``description`` of each field below is the one-line version.
"""

from __future__ import annotations

import difflib
import math
import re
import reprlib
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from genmos import yamlio
from genmos.local3d.config import MotionModel, PlannerConfig, ViewGraphConfig
from genmos.local3d.observation import DetectorModel


class MissionError(ValueError):
    """A mission (file or dict) that does not validate; ``errors`` holds one line per problem."""

    def __init__(self, errors: list[str], source: str | None = None):
        self.errors = [_bounded(str(e), 4 * MAX_MESSAGE) for e in errors]
        self.source = source
        head = f"{source}: " if source else ""
        super().__init__(
            head + f"{len(errors)} error(s) in the mission:\n  " + "\n  ".join(self.errors)
        )


# --- value types with the messages users see ---------------------------------------------------


def _numbers(value: Any, n: int) -> list[float] | None:
    if isinstance(value, str | bytes) or not hasattr(value, "__len__") or len(value) != n:
        return None
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            return None
        out.append(float(v))
    return out


def _vec3(value: Any) -> tuple[float, float, float]:
    nums = _numbers(value, 3)
    if nums is None:
        raise ValueError(f"expected 3 numbers [x, y, z] in metres, got {value!r}")
    return tuple(nums)


def _size3(value: Any) -> tuple[float, float, float]:
    nums = _numbers(value, 3)
    if nums is None or min(nums) <= 0:
        raise ValueError(f"expected 3 positive numbers in metres, got {value!r}")
    return tuple(nums)


def _range2(value: Any) -> tuple[float, float]:
    nums = _numbers(value, 2)
    if nums is None or nums[0] > nums[1]:
        raise ValueError(f"expected [low, high] with low <= high, got {value!r}")
    return tuple(nums)


def _int_range2(value: Any) -> tuple[int, int]:
    nums = _numbers(value, 2)
    if nums is None or any(x != int(x) or x < 1 for x in nums) or nums[0] > nums[1]:
        raise ValueError(f"expected [min, max] whole numbers >= 1 with min <= max, got {value!r}")
    return int(nums[0]), int(nums[1])


Vec3 = Annotated[tuple[float, float, float], BeforeValidator(_vec3)]
Size3 = Annotated[tuple[float, float, float], BeforeValidator(_size3)]
Range2 = Annotated[tuple[float, float], BeforeValidator(_range2)]
IntRange2 = Annotated[tuple[int, int], BeforeValidator(_int_range2)]
_NAME = r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$"
_VG, _PL, _MM, _DM = ViewGraphConfig(), PlannerConfig(), MotionModel(), DetectorModel()


class FieldProblem(ValueError):
    """A model-level check that blames one key below the model (``subpath``), for exact paths."""

    def __init__(self, subpath: tuple, message: str):
        self.subpath = tuple(subpath)
        super().__init__(message)


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


# --- sections ----------------------------------------------------------------------------------


class Bounds(_Section):
    min: Vec3 = Field(description="lowest corner [x, y, z] of the search area (m, world frame)")
    max: Vec3 = Field(description="highest corner [x, y, z] of the search area (m, world frame)")

    @model_validator(mode="after")
    def _ordered(self):
        if any(hi <= lo for lo, hi in zip(self.min, self.max)):
            raise FieldProblem(
                ("max",),
                f"must be greater than min {list(self.min)} on every axis (x, y, z), got {list(self.max)}",
            )
        return self


class Area(_Section):
    bounds: Bounds | None = Field(
        None, description="the search area box; default: the bounding box of the point cloud"
    )
    point_cloud: str = Field(
        "robot",
        description="where the map comes from: 'robot' (the driver's point_cloud()), 'none', "
        "or a .npy/.pcd/.ply file (relative to the mission file)",
    )

    @model_validator(mode="after")
    def _has_extent(self):
        if self.bounds is None and self.point_cloud == "none":
            raise FieldProblem(
                ("bounds",), "required when point_cloud is 'none' (the area comes from one of them)"
            )
        return self


class Plugin(_Section):
    plugin: str = Field(
        pattern=_NAME, description="name of an installed plugin (see 'genmos plugins')"
    )
    params: dict[str, Any] = Field(
        default_factory=dict, description="passed to the plugin's factory as is"
    )


class Robot(Plugin):
    call_timeout_s: float = Field(
        120.0,
        gt=0,
        description="a driver call (connect, point_cloud, capture) that takes longer fails the mission (s)",
    )


def _prior(value: Any) -> Any:
    return {"name": value} if isinstance(value, str) else value


class PriorSpec(_Section):
    name: str = Field(
        "uniform",
        pattern=_NAME,
        description="uniform | occupancy | groundtruth | from-file | a plugin's",
    )
    params: dict[str, Any] = Field(default_factory=dict, description="the prior's parameters")


class Target(_Section):
    id: str = Field(
        description="the target's id, which is the detector's label for it (e.g. 'teddy bear')"
    )
    size: Size3 = Field((0.1, 0.1, 0.1), description="[x, y, z] size of the object (m)")
    prior: Annotated[PriorSpec, BeforeValidator(_prior)] = Field(
        default_factory=PriorSpec, description="a prior name, or {name: ..., params: {...}}"
    )

    @field_validator("id")
    @classmethod
    def _label(cls, v: str) -> str:
        # detector labels may hold spaces (COCO's "teddy bear"), not at the ends nor control chars
        if not v or v != v.strip() or any(ord(c) < 32 for c in v):
            raise ValueError(
                f"expected a non-empty label without leading/trailing spaces, got {v!r}"
            )
        return v


class Camera(_Section):
    fov_deg: float = Field(60.0, gt=0, lt=180, description="vertical field of view (deg)")
    aspect: float = Field(1.0, gt=0, description="image width / height")
    near: float = Field(0.2, ge=0, description="nearest depth seen (m)")
    far: float = Field(2.0, gt=0, description="farthest depth seen (m)")

    @model_validator(mode="after")
    def _depths(self):
        if self.near >= self.far:
            raise FieldProblem(("near",), f"must be less than far ({self.far} m), got {self.near}")
        return self


class DetectorQuality(_Section):
    alpha: float = Field(
        _DM.alpha, gt=0, description="belief factor for voxels labelled the object"
    )
    beta: float = Field(_DM.beta, gt=0, description="belief factor for voxels seen free")
    grazing: float = Field(
        _DM.grazing,
        ge=0,
        le=1,
        description="a voxel seen only at a grazing angle is labelled free with beta ** grazing",
    )


class ViewGraph(_Section):
    num_nodes: int = Field(_VG.num_nodes, ge=2, description="view positions in the graph")
    num_candidates: int = Field(
        _VG.num_candidates, ge=1, description="positions sampled to pick the nodes from"
    )
    degree: IntRange2 = Field(_VG.degree, description="[min, max] edges per node")
    min_separation: float = Field(
        _VG.min_separation, ge=0, description="minimum distance between nodes (m)"
    )
    resample_threshold: float = Field(
        _VG.resample_threshold,
        ge=0,
        le=1,
        description="resample when the nodes cover less belief than this",
    )
    height_range: Range2 = Field(_VG.height_range, description="[min, max] camera height (m)")
    inflation: float = Field(
        _VG.inflation, ge=0, description="obstacle inflation for collision checks (m)"
    )
    score_level: int = Field(
        _VG.score_level, ge=0, description="octree level used to score positions"
    )
    score_radius: float = Field(
        _VG.score_radius, gt=0, description="radius around a position that scores it (m)"
    )
    score_by: Literal["visible", "near"] = Field(
        _VG.score_by,
        description="visible: score a candidate by the belief in line of sight within "
        "score_radius; near: by all belief within it (the paper)",
    )


class Planner(_Section):
    # strict: a planner setting typed wrong (num_sims: true, turn_in_place: "yes") is refused,
    # not coerced; CreatePlanner checks its mappings with this section too
    model_config = ConfigDict(strict=True, allow_inf_nan=False)

    kind: Literal["pouct", "random", "greedy"] = Field(
        _PL.kind, description="pouct | random | greedy"
    )
    num_sims: int = Field(_PL.num_sims, ge=1, description="POUCT simulations per step")
    max_depth: int = Field(_PL.max_depth, ge=1, description="POUCT search depth")
    exploration_const: float = Field(_PL.exploration_const, ge=0, description="POUCT UCB constant")
    discount: float = Field(_PL.discount, gt=0, le=1, description="reward discount factor")
    planning_time: float = Field(
        _PL.planning_time, description="seconds per step; -1 plans by num_sims instead"
    )
    implicit_look: Literal["belief", "target"] = Field(
        _PL.implicit_look,
        description="the Look after a Move in planning: belief (the view the robot will take) "
        "or target (faces a target of the sampled state, as in the paper)",
    )
    turn_in_place: bool = Field(
        _PL.turn_in_place,
        description="offer a Move to the robot's own node: turn in place to another view",
    )
    seconds_per_step: float | None = Field(
        _PL.seconds_per_step,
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


class Motion(_Section):
    speed: float = Field(_MM.speed, gt=0, description="translation speed (m/s)")
    turn_speed: float = Field(
        math.degrees(_MM.turn_speed), gt=0, description="rotation speed (deg/s)"
    )


class Graph2D(_Section):
    """The global graph of 2D view positions (genmos.global2d.config.GraphConfig2D)."""

    num_nodes: int = Field(12, ge=2, description="view positions in the 2D graph")
    num_candidates: int = Field(500, ge=1, description="positions sampled to pick the nodes from")
    min_separation: float = Field(1.0, ge=0, description="minimum distance between nodes (m)")
    degree: IntRange2 = Field((3, 5), description="[min, max] edges per node")
    resample_threshold: float = Field(
        0.4, ge=0, le=1, description="resample when the nodes cover less belief than this"
    )
    score_radius: float = Field(
        1.5, gt=0, description="radius around a position that scores it (m)"
    )


class Hierarchical(_Section):
    """2D global + 3D local search (genmos.global2d.config.HierarchicalConfig); the defaults
    are that dataclass's (a test keeps them equal)."""

    cell_size: float = Field(0.3, gt=0, description="side of a 2D belief cell (m)")
    local_octree_size: int = Field(
        32, description="voxels a side of each local 3D octree (a power of 2)"
    )
    local_resolution: float = Field(0.1, gt=0, description="side of a local 3D voxel (m)")
    planner: Planner = Field(
        # as HierarchicalConfig: time-discounted, belief looks (see its comment)
        default_factory=lambda: Planner(
            num_sims=1000, max_depth=30, discount=0.8, implicit_look="belief"
        ),
        description="the global 2D planner",
    )
    graph: Graph2D = Field(
        default_factory=Graph2D, description="the global graph of 2D view positions"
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
    map_resolution: float = Field(
        0.1, gt=0, description="voxel of the coarse 3D map of the whole area (m)"
    )
    local_mass_threshold: float = Field(
        0.2,
        gt=0,
        le=1,
        description="a local search ends when its region keeps less than this share of its mass",
    )
    local_max_steps: int = Field(15, ge=1, description="... or after this many local steps")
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

    _pow2 = field_validator("local_octree_size")(lambda n: _check_pow2(n))


def _check_pow2(n: int) -> int:
    if n < 2 or n & (n - 1):
        raise ValueError(f"expected a power of 2 (8, 16, 32, 64, ...), got {n}")
    return n


class Search(_Section):
    mode: Literal["local", "hierarchical"] = Field(
        "local", description="local (3D only) | hierarchical (2D + 3D)"
    )
    octree_size: int = Field(
        32, description="voxels a side of the 3D octree (a power of 2); local mode"
    )
    resolution: float = Field(0.1, gt=0, description="side of a ground voxel (m); local mode")
    origin: Vec3 | None = Field(
        None, description="minimum corner of the octree (m); default: centred on the area"
    )
    occupancy_fill_height: bool = Field(
        False, description="also search below obstacles (under tables...)"
    )
    camera: Camera | None = Field(
        None, description="camera frustum; default: the robot driver's camera_model()"
    )
    detector_model: DetectorQuality = Field(
        default_factory=DetectorQuality, description="detector quality"
    )
    view_graph: ViewGraph = Field(
        default_factory=ViewGraph, description="the 3D view-position graph"
    )
    planner: Planner = Field(default_factory=Planner, description="the 3D planner")
    motion: Motion = Field(default_factory=Motion, description="robot speeds")
    find_angle_deg: float = Field(
        30.0, gt=0, le=180, description="Find counts targets within this angle of view"
    )
    hierarchical: Hierarchical | None = Field(
        None, description="2D + 3D parameters; only with mode: hierarchical"
    )

    _pow2 = field_validator("octree_size")(lambda n: _check_pow2(n))

    @model_validator(mode="after")
    def _mode(self):
        if self.mode == "hierarchical":
            # a key set to its default ignores nothing (e.g. a dumped and re-read mission)
            local_only = sorted(
                k
                for k in {"octree_size", "resolution", "origin"} & self.model_fields_set
                if getattr(self, k) != type(self).model_fields[k].default
            )
            if local_only:
                raise FieldProblem(
                    (local_only[0],),
                    "applies to mode: local only; for a hierarchical search set "
                    "search.hierarchical.local_octree_size / local_resolution",
                )
            if self.hierarchical is None:
                object.__setattr__(self, "hierarchical", Hierarchical())
        elif self.hierarchical is not None:
            raise FieldProblem(
                ("hierarchical",), "only used with mode: hierarchical; remove it or set the mode"
            )
        return self


class Budget(_Section):
    time_s: float = Field(
        180.0,
        gt=0,
        description="search time: planning + belief updates + observing + robot moves (s)",
    )
    steps: int = Field(100, ge=1, description="plan-act-observe steps")
    move_retries: int = Field(2, ge=0, description="retries of a failed or timed-out move")
    move_timeout_s: float = Field(60.0, gt=0, description="time allowed for one move (s)")


def _address(value: Any) -> Any:
    if value is None:
        return None
    m = re.fullmatch(r"(\[[0-9a-fA-F:]+\]|[A-Za-z0-9.\-]+):(\d{1,5})", str(value))
    if not m or not 0 < int(m.group(2)) < 65536:
        raise ValueError(f"expected host:port, e.g. 127.0.0.1:50051, got {value!r}")
    return str(value)


class AgentSpec(_Section):
    """What a search agent needs: targets, search parameters, area, seed (CreateAgent config)."""

    targets: list[Target] = Field(min_length=1, description="the objects to find")
    search: Search = Field(default_factory=Search, description="search parameters")
    area: Area = Field(default_factory=Area, description="where to search")
    seed: int = Field(0, ge=0, description="seed of every random choice")

    @model_validator(mode="after")
    def _unique_ids(self):
        seen: dict[str, int] = {}
        for i, t in enumerate(self.targets):
            if t.id in seen:
                raise FieldProblem(
                    ("targets", i, "id"),
                    f"duplicate id {t.id!r} (also targets[{seen[t.id]}]); ids must be unique",
                )
            seen[t.id] = i
        return self


class ServerAuth(_Section):
    """How ``genmos run`` proves itself to a ``server:`` started with TLS and/or tokens (the
    options of ``genmos serve``; paths are relative to the mission file)."""

    tls_ca: str | None = Field(None, description="CA file that signed the server's certificate")
    tls_cert: str | None = Field(None, description="this client's certificate (mutual TLS)")
    tls_key: str | None = Field(None, description="the private key of tls_cert")
    token_file: str | None = Field(None, description="file with the bearer token")

    @model_validator(mode="after")
    def _pair(self) -> ServerAuth:
        if (self.tls_cert is None) != (self.tls_key is None):
            raise FieldProblem(("tls_cert",), "give tls_cert and tls_key together")
        return self


class Mission(AgentSpec):
    """A whole mission file."""

    name: str = Field("mission", description="a name for the mission (reports, logs)")
    robot: Robot = Field(description="the robot driver plugin and its params")
    detector: Plugin = Field(description="the detector plugin and its params")
    budget: Budget = Field(default_factory=Budget, description="when to stop")
    output: str | None = Field(
        None, description="report folder; default: reports/<name> (overridden by --report)"
    )
    server: Annotated[str | None, BeforeValidator(_address)] = Field(
        None, description="host:port of a genmos server to run the agent on (remote mode)"
    )
    server_auth: ServerAuth | None = Field(
        None, description="TLS files and token file for server: (remote mode)"
    )
    record: Annotated[bool, Field(strict=True)] = Field(
        True,
        description="write search.rrd, the rerun recording of the run, into the report folder "
        "(view it with: genmos show REPORT_DIR); false, or genmos run --no-record, to skip it",
    )


# --- reading and error formatting ---------------------------------------------------------------


def format_loc(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def _model_at(model: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    """The model class reached by following ``loc`` (for listing allowed keys)."""
    for part in loc:
        if isinstance(part, int):
            continue
        field = model.model_fields.get(part)
        if field is None:
            return None
        model = _unwrap_model(field.annotation)
        if model is None:
            return None
    return model


def _unwrap_model(annotation) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()) or ():
        found = _unwrap_model(arg)
        if found is not None:
            return found
    return None


def _field_at(model: type[BaseModel], loc: tuple):
    parent = _model_at(model, loc[:-1])
    if parent is None or not loc or isinstance(loc[-1], int):
        return None
    return parent.model_fields.get(loc[-1])


_QUOTE = reprlib.Repr()
_QUOTE.maxlevel = 3
_QUOTE.maxlist = _QUOTE.maxtuple = _QUOTE.maxdict = _QUOTE.maxset = 6
_QUOTE.maxstring = _QUOTE.maxother = 60
MAX_MESSAGE = 400  # characters of one error line (a quoted value never floods a log or a reply)


def _quote(value: Any) -> str:
    """``repr(value)`` shortened with "..." (reprlib: never walks more than it shows)."""
    return _QUOTE.repr(value)


def _bounded(message: str, limit: int = MAX_MESSAGE) -> str:
    return message if len(message) <= limit else message[: limit - 1] + "…"


def _describe(err: dict, root: type[BaseModel]) -> tuple[tuple, str]:
    loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and p.startswith("function-")))
    kind, msg, ctx, value = err["type"], err["msg"], err.get("ctx") or {}, err.get("input")
    if kind == "extra_forbidden":
        parent = _model_at(root, loc[:-1])
        allowed = sorted(parent.model_fields) if parent else []
        guess = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        hint = f"did you mean {guess[0]!r}? " if guess else ""
        return loc, f"unknown key; {hint}allowed keys here: {', '.join(allowed)}"
    field = _field_at(root, loc)
    what = f" ({field.description})" if field is not None and field.description else ""
    if kind == "missing":
        return loc, f"required key is missing; add it{what}"
    if kind == "value_error":
        error = ctx.get("error", msg)
        if isinstance(error, FieldProblem):
            loc = loc + error.subpath
        return loc, str(error).removeprefix("Value error, ")
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        ops = {
            "greater_than": ("gt", ">"),
            "greater_than_equal": ("ge", ">="),
            "less_than": ("lt", "<"),
            "less_than_equal": ("le", "<="),
        }
        key, op = ops[kind]
        return loc, f"expected a number {op} {ctx[key]}{what}, got {_quote(value)}"
    if kind == "literal_error":
        return loc, f"expected one of {ctx.get('expected')}, got {_quote(value)}"
    if kind == "string_pattern_mismatch":
        return loc, f"expected a name of letters, digits, '_', '-', '.'{what}, got {_quote(value)}"
    if kind == "too_short":
        return loc, f"expected at least {ctx.get('min_length', 1)} item(s){what}"
    if kind in ("model_type", "dict_type"):
        return loc, f"expected a mapping of keys{what}, got {type(value).__name__} {_quote(value)}"
    if kind == "list_type":
        return loc, f"expected a list{what}, got {type(value).__name__} {_quote(value)}"
    return loc, f"{msg[0].lower() + msg[1:]}{what}, got {_quote(value)}"


def _line_of(node: yaml.Node | None, loc: tuple) -> int | None:
    """1-based line of the YAML node at ``loc`` (or of its deepest existing ancestor)."""
    line = None
    for part in loc:
        if node is None:
            break
        line = node.start_mark.line + 1
        nxt = None
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                if k.value == part:
                    nxt = k if part == loc[-1] else v
                    break
        elif (
            isinstance(node, yaml.SequenceNode) and isinstance(part, int) and part < len(node.value)
        ):
            nxt = node.value[part]
        node = nxt
    if node is not None:
        line = node.start_mark.line + 1
    return line


def validation_messages(
    exc: ValidationError,
    root: type[BaseModel],
    node: yaml.Node | None = None,
    filename: str | None = None,
) -> list[str]:
    out = []
    for err in exc.errors(include_url=False):
        loc, msg = _describe(err, root)
        path = format_loc(loc) or "(top level)"
        line = _line_of(node, loc) if node is not None else None
        prefix = f"{filename}:{line}: " if filename and line else ""
        out.append((line or 0, _bounded(f"{prefix}{path}: {msg}")))
    return [m for _, m in sorted(out, key=lambda lm: lm[0])]  # in file order


def parse(
    data: Any,
    model: type[BaseModel] = Mission,
    *,
    node: yaml.Node | None = None,
    filename: str | None = None,
) -> BaseModel:
    """Validate a dict as ``model``; raises :class:`MissionError` with every problem."""
    if not isinstance(data, dict):
        what = "empty" if data is None else f"a {type(data).__name__}"
        raise MissionError(
            [f"the mission must be a mapping of keys (targets:, robot:, ...), got {what}"], filename
        )
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise MissionError(validation_messages(exc, model, node, filename), filename) from None


def read_yaml(text: str | bytes, filename: str | None = None) -> tuple[Any, yaml.Node | None]:
    """Parse YAML with :func:`genmos.yamlio.load` (safe, bounded, no duplicate keys); returns
    the data and the node tree (for line numbers). Raises :class:`MissionError`."""
    try:
        return yamlio.load(text, filename or "<text>")
    except yamlio.YamlError as exc:
        raise MissionError([str(exc)], filename) from None


def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission file; raises :class:`MissionError`."""
    path = Path(path)
    try:
        data, node = yamlio.load_file(path)
    except OSError as exc:
        raise MissionError(
            [f"cannot read the mission file: {exc.strerror or exc}"], str(path)
        ) from None
    except yamlio.YamlError as exc:
        raise MissionError([str(exc)], path.name) from None
    return parse(data, Mission, node=node, filename=path.name)
