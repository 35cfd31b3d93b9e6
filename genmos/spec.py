"""The agent sections of a mission file (targets, search, area, seed) and their error messages.

This is what a search agent is configured with, wherever the config comes from: a mission file
(``genmos.mission.schema`` adds the robot, the detector, the budget), a gRPC CreateAgent /
CreatePlanner config (``genmos.server``), or Python. :func:`parse` validates a mapping and raises
:class:`MissionError` listing every problem as ``path: what is wrong; the fix``, with the line
number where a YAML node tree is given, e.g. ``mission.yaml:14: targets[1].size: expected 3
positive numbers in metres, got [0.1, 0]``. Unknown keys are rejected (with a "did you mean").

Units: metres, seconds, degrees (and m/s, deg/s). Every key is documented in docs/missions.md;
the ``description`` of each field is the one-line version. The search sections are not written
here: they are the agents' own config sections (``genmos.local3d.config``,
``genmos.global2d.config``, :mod:`genmos.sections`), used as they are or built from their fields.
"""

from __future__ import annotations

import difflib
import reprlib
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    create_model,
    field_validator,
    model_validator,
)

from genmos.global2d.config import RUNTIME_FIELDS, GraphConfig2D, HierarchicalConfig
from genmos.local3d.config import (
    Camera,
    LocalSearchConfig,
    Motion,
    PlannerConfig,
    ViewGraphConfig,
)
from genmos.local3d.observation import DetectorModel
from genmos.problems import Problems
from genmos.sections import (  # noqa: F401 - the value types, re-exported for their users
    FieldProblem,
    IntRange2,
    Range2,
    Section,
    Size3,
    Vec3,
    check_pow2,
    fields_of,
    finite_numbers,
)


class MissionError(Problems):
    """A mission (file or dict) that does not validate; ``errors`` holds one line per problem
    (each bounded in length)."""

    kind = "mission"

    def __init__(self, errors: list[str], source: str | None = None):
        super().__init__([_bounded(str(e), 4 * MAX_MESSAGE) for e in errors], source)


NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$"


class SpecSection(BaseModel):
    """A section of a mission that is not an agent's own config (area, targets...)."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


# --- sections ----------------------------------------------------------------------------------


class Bounds(SpecSection):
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


# area.point_cloud values that name no file: the driver's map, no map, or explore (no map: the
# map grows from the points of the robot's frames)
MAP_SOURCES = ("robot", "none", "explore")


class Area(SpecSection):
    bounds: Bounds | None = Field(
        None, description="the search area box; default: the bounding box of the point cloud"
    )
    point_cloud: str = Field(
        "robot",
        description="where the map comes from: 'robot' (the driver's point_cloud()), 'none', "
        "'explore' (nothing known beforehand: the map grows from the points of the robot's "
        "frames; hierarchical search only) or a .npy/.pcd/.ply file (relative to the mission "
        "file)",
    )

    @model_validator(mode="after")
    def _has_extent(self):
        if self.bounds is None and self.point_cloud in ("none", "explore"):
            raise FieldProblem(
                ("bounds",),
                f"required when point_cloud is {self.point_cloud!r} (the area comes from one of "
                "them)",
            )
        return self


def _prior(value: Any) -> Any:
    return {"name": value} if isinstance(value, str) else value


class PriorSpec(SpecSection):
    name: str = Field(
        "uniform",
        pattern=NAME_PATTERN,
        description="uniform | occupancy | groundtruth | from-file | a plugin's",
    )
    params: dict[str, Any] = Field(default_factory=dict, description="the prior's parameters")


class Target(SpecSection):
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


# the search sections, under the names the mission file's error paths and docs use
DetectorQuality = DetectorModel
ViewGraph = ViewGraphConfig
Planner = PlannerConfig
Graph2D = GraphConfig2D
Hierarchical = create_model(
    "Hierarchical",
    __base__=Section,
    __doc__="2D global + 3D local search: the user-facing fields of "
    "genmos.global2d.config.HierarchicalConfig (and its local octree's size and resolution).",
    **fields_of(HierarchicalConfig, "cell_size"),
    **{
        f"local_{k}": v
        for k, v in fields_of(
            LocalSearchConfig,
            "octree_size",
            "resolution",
            octree_size="voxels a side of each local 3D octree (a power of 2)",
            resolution="side of a local 3D voxel (m)",
        ).items()
    },
    **fields_of(
        HierarchicalConfig,
        *(
            k
            for k in HierarchicalConfig.__pydantic_fields__
            if k not in RUNTIME_FIELDS and k != "cell_size"
        ),
    ),
)
_LOCAL = fields_of(
    LocalSearchConfig,
    "octree_size",
    "resolution",
    "origin",
    "occupancy_fill_height",
    "find_angle_deg",
    "line_of_sight",
    octree_size="voxels a side of the 3D octree (a power of 2); local mode",
    resolution="side of a ground voxel (m); local mode",
)


class Search(Section):
    """The search parameters: the local search's own fields (LocalSearchConfig's) and sections."""

    mode: Literal["local", "hierarchical"] = Field(
        "local", description="local (3D only) | hierarchical (2D + 3D)"
    )
    octree_size: int = _LOCAL["octree_size"][1]
    resolution: float = _LOCAL["resolution"][1]
    origin: Vec3 | None = _LOCAL["origin"][1]
    occupancy_fill_height: bool = _LOCAL["occupancy_fill_height"][1]
    camera: Camera | None = Field(
        None, description="camera frustum; default: the robot driver's camera_model()"
    )
    detector_model: DetectorModel = Field(
        default_factory=DetectorModel, description="detector quality"
    )
    view_graph: ViewGraphConfig = Field(
        default_factory=ViewGraphConfig, description="the 3D view-position graph"
    )
    planner: PlannerConfig = Field(default_factory=PlannerConfig, description="the 3D planner")
    motion: Motion = Field(default_factory=Motion, description="robot speeds")
    find_angle_deg: float = _LOCAL["find_angle_deg"][1]
    line_of_sight: Literal["centre", "subrays"] = _LOCAL["line_of_sight"][1]
    hierarchical: Hierarchical | None = Field(
        None, description="2D + 3D parameters; only with mode: hierarchical"
    )

    @model_validator(mode="after")
    def _mode(self):
        if self.planner.kind == "frontier":
            raise FieldProblem(
                ("planner", "kind"),
                "frontier is a global planner: use mode: hierarchical and set "
                "search.hierarchical.planner.kind: frontier",
            )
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


class AgentSpec(SpecSection):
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

    @model_validator(mode="after")
    def _explore_is_hierarchical(self):
        if self.area.point_cloud == "explore" and self.search.mode != "hierarchical":
            raise FieldProblem(
                ("area", "point_cloud"),
                "'explore' needs search.mode: hierarchical (the map grows as the robot observes, "
                f"and a {self.search.mode} search needs it beforehand); set search.mode: "
                "hierarchical, or give the map (robot, none or a file)",
            )
        return self

    @model_validator(mode="after")
    def _groundtruth_in_area(self):
        bounds = self.area.bounds
        for i, t in enumerate(self.targets):
            position = t.prior.params.get("position") if t.prior.name == "groundtruth" else None
            nums = finite_numbers(position, 3) if bounds is not None else None
            if nums is None:
                continue  # no bounds to check against, or the prior itself refuses the value
            if any(not lo <= x <= hi for x, lo, hi in zip(nums, bounds.min, bounds.max)):
                raise FieldProblem(
                    ("targets", i, "prior", "params", "position"),
                    f"{nums} lies outside the search area (area.bounds min {list(bounds.min)}, "
                    f"max {list(bounds.max)}); fix the position or the bounds",
                )
        return self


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
    model: type[BaseModel] = AgentSpec,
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
