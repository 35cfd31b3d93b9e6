"""The sweep file: what is swept (a mission or a benchmark), over which values, into which cells.

A sweep file is YAML read with the mission loader's safe reader; :func:`load_sweep` validates it
and raises :class:`SweepError` listing every problem as ``file:line: where: what; the fix``.
It names what one cell runs, ``mission: FILE`` (relative to the sweep file) or ``bench: paper``
/ ``bench: hier``, and the values to run it with:

- ``grid:`` parameter -> list of values (or ``range(a, b[, step])``, or one value); every
  combination is a cell;
- ``points:`` a list of explicit cells, each a mapping parameter -> value;
- ``fixed:`` parameter -> value, set in every cell;
- ``seeds:`` a list or ``range(...)`` crossed with every cell (``seed`` can be a grid
  parameter instead);
- ``output:`` the results CSV (default: the sweep file's name with ``.csv``).

Mission parameters are key paths into the mission file (``search.planner.num_sims``,
``targets[0].prior``, ``robot.params.world``, ``seed``), checked against the mission schema
(unknown keys are named, with a "did you mean"), and every cell's mission is validated before
anything runs. ``world: NAME`` sets the simulated robot's world (``robot.params.world``);
``world: FILE.yaml`` takes another mission file as the cell's base. Benchmark parameters are
listed in :data:`BENCH_PARAMS`. ``range(...)`` is read by a small grammar, never evaluated.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import itertools
import json
import math
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel

from genmos import yamlio
from genmos.problems import Problems

MAX_CELLS = 100_000  # a sweep larger than this is most likely a typo in a range
TOP_KEYS = ("mission", "bench", "grid", "points", "fixed", "seeds", "output", "name")

# bench parameters: name -> (description, check); a check returns an error text or None
_PRIORS = ("uniform", "occupancy", "groundtruth")
_PLANNERS = ("pouct", "random", "greedy")


def _int_at_least(lo: int):
    def check(v):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            return f"expected a whole number >= {lo}, got {v!r}"
        return None

    return check


def _one_of(options):
    def check(v):
        return None if v in options else f"expected one of {list(options)}, got {v!r}"

    return check


def _pow2(v):
    if isinstance(v, bool) or not isinstance(v, int) or v < 2 or v & (v - 1):
        return f"expected a power of 2 (8, 16, 32, 64), got {v!r}"
    return None


def _paper_setting(v):
    from genmos.bench.paper import BY_NAME

    return None if v in BY_NAME else f"expected a Table I setting {list(BY_NAME)}, got {v!r}"


BENCH_PARAMS: dict[str, dict[str, tuple[str, Any]]] = {
    "paper": {
        "setting": ("a Table I setting as the base (default occupancy-32-pouct)", _paper_setting),
        "prior": ("uniform | occupancy | groundtruth", _one_of(_PRIORS)),
        "octree_size": ("voxels a side of the octree (power of 2)", _pow2),
        "planner": ("pouct | random | greedy", _one_of(_PLANNERS)),
        "num_sims": ("POUCT simulations per step", _int_at_least(1)),
        "max_depth": ("POUCT search depth", _int_at_least(1)),
        "max_steps": ("steps of a trial (default 100)", _int_at_least(1)),
        "placement": ("resting | floating targets", _one_of(("resting", "floating"))),
        "seed": ("world and agent seed", _int_at_least(0)),
    },
    "hier": {
        "max_steps": ("steps of a trial (default 200)", _int_at_least(1)),
        "seed": ("world and agent seed", _int_at_least(0)),
    },
}


class SweepError(Problems):
    """A sweep file that does not validate; ``errors`` holds one line per problem."""

    kind = "sweep"


@dataclass(frozen=True)
class Cell:
    """One run of a sweep: its parameters (as written) and what they resolve to."""

    params: dict  # parameter -> value, in the sweep's column order
    kind: str  # "mission" | "paper" | "hier"
    config: dict  # the resolved mission dict, or the bench parameters
    base_dir: str = ""  # where a mission's relative paths point

    @property
    def key(self) -> str:
        """A stable hash of what the cell runs (the resolved config, not how it was written)."""
        text = json.dumps({"kind": self.kind, "config": self.config}, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def setting(self) -> str:
        """The cell's parameters but the seed: the group its success and time are summed in."""
        return repr({k: v for k, v in self.params.items() if k != "seed"})


@dataclass
class Sweep:
    name: str
    kind: str
    columns: list[str]  # the parameters, in order
    cells: list[Cell] = field(default_factory=list)
    output: Path = Path("sweep.csv")
    source: str = ""


# --- values: lists, one value, range(a, b[, step]) ----------------------------------------------

_RANGE = re.compile(r"\s*range\(\s*(-?\d+)\s*,\s*(-?\d+)\s*(?:,\s*(-?\d+)\s*)?\)\s*")


def parse_values(value: Any) -> list:
    """The values of a grid entry: a list, ``range(a, b[, step])`` (integers), or one value."""
    if isinstance(value, str) and value.strip().startswith("range"):
        m = _RANGE.fullmatch(value)
        if not m:
            hint = "; in a {flow mapping} quote it: 'range(0, 20)'" if ")" not in value else ""
            raise ValueError(
                "expected range(start, stop) or range(start, stop, step) of whole numbers, "
                f"got {value!r}{hint}"
            )
        a, b, step = int(m.group(1)), int(m.group(2)), int(m.group(3) or 1)
        if step == 0:
            raise ValueError(f"range step must not be 0, got {value!r}")
        span = range(a, b, step)
        if len(span) > MAX_CELLS:
            raise ValueError(f"{value!r} has {len(span):,} values; at most {MAX_CELLS:,}")
        out = list(span)
        if not out:
            raise ValueError(f"{value!r} is empty (stop must be past start)")
        return out
    if isinstance(value, list):
        if not value:
            raise ValueError("expected at least one value, got []")
        return value
    if isinstance(value, dict):
        raise ValueError(f"expected a list of values or range(a, b), got a mapping {value!r}")
    return [value]


# --- parameter paths -----------------------------------------------------------------------------

_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_\-]*)((?:\[\d+\])*)")


def parse_path(path: str) -> list[str | int]:
    """``targets[0].prior`` -> ``["targets", 0, "prior"]``; raises ValueError when malformed."""
    parts: list[str | int] = []
    for piece in str(path).split("."):
        m = _PART.fullmatch(piece)
        if not m:
            raise ValueError(
                f"expected a key path like search.planner.num_sims or targets[0].prior, got {path!r}"
            )
        parts.append(m.group(1))
        parts += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return parts


def _model_of(annotation) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        found = _model_of(arg)
        if found is not None:
            return found
    return None


def check_mission_path(parts: list[str | int]) -> str | None:
    """An error text if ``parts`` is no key path of the mission schema, else None."""
    from genmos.mission.schema import Mission

    model: type[BaseModel] | None = Mission
    where = ""
    i = 0
    while i < len(parts):
        part = parts[i]
        if isinstance(part, int) or model is None:
            return f"{where or 'the mission'} has no {'item' if isinstance(part, int) else 'key'} {part!r} below it"
        fields = model.model_fields
        if part not in fields:
            guess = difflib.get_close_matches(part, list(fields), n=1)
            hint = f"did you mean {guess[0]!r}? " if guess else ""
            return f"unknown key {part!r} in {where or 'the mission'}; {hint}allowed: {', '.join(fields)}"
        where = f"{where}.{part}" if where else part
        ann = fields[part].annotation
        origin = typing.get_origin(ann)
        if origin is dict or ann is dict:
            return None  # free-form (plugin params): anything below is the plugin's
        if origin is list:
            if i + 1 < len(parts) and isinstance(parts[i + 1], int):
                where += f"[{parts[i + 1]}]"
                i += 1
            elif i + 1 < len(parts):
                return f"{where} is a list: index it, e.g. {where}[0].{parts[i + 1]}"
            (ann,) = typing.get_args(ann) or (None,)
        model = _model_of(ann)
        i += 1
    return None


def set_path(data: dict, parts: list[str | int], value: Any) -> None:
    """Set ``value`` at ``parts`` in a mission dict (creating missing sections)."""
    node: Any = data
    for j, part in enumerate(parts[:-1]):
        nxt = parts[j + 1]
        if isinstance(part, int):
            if not isinstance(node, list) or part >= len(node):
                have = len(node) if isinstance(node, list) else 0
                raise ValueError(
                    f"index [{part}] is out of range: the mission has {have} items there"
                )
            node = node[part]
            continue
        if not isinstance(node, dict):
            raise ValueError(f"{part!r}: the mission has a value, not a mapping, above it")
        if node.get(part) is None:
            node[part] = [] if isinstance(nxt, int) else {}
        node = node[part]
    last = parts[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            have = len(node) if isinstance(node, list) else 0
            raise ValueError(f"index [{last}] is out of range: the mission has {have} items there")
        node[last] = value
    else:
        if not isinstance(node, dict):
            raise ValueError(f"{last!r}: the mission has a value, not a mapping, above it")
        node[last] = value


# --- the file ------------------------------------------------------------------------------------


def _line(node: yaml.Node | None, *keys: str) -> int | None:
    line = None
    for key in keys:
        if not isinstance(node, yaml.MappingNode):
            break
        nxt = None
        for k, v in node.value:
            if k.value == key:
                line, nxt = k.start_mark.line + 1, v
                break
        node = nxt
    return line


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file, expanding it into cells; raises :class:`SweepError`."""
    path = Path(path)
    data, node = yamlio.load_file(path, kind="sweep", error=SweepError)
    return parse_sweep(data, path.resolve().parent, node=node, filename=path.name)


def parse_sweep(
    data: Any, base_dir: Path, *, node: yaml.Node | None = None, filename: str = "sweep"
) -> Sweep:
    """Validate sweep data (a dict) and expand its cells; raises :class:`SweepError`."""
    errors: list[str] = []

    def err(msg: str, *keys: str) -> None:
        line = _line(node, *keys)
        errors.append(f"{filename}:{line}: {msg}" if line else f"{filename}: {msg}")

    if not isinstance(data, dict):
        raise SweepError(["the sweep must be a mapping (mission: or bench:, grid:, ...)"], filename)
    for key in data:
        if key not in TOP_KEYS:
            guess = difflib.get_close_matches(str(key), TOP_KEYS, n=1)
            hint = f"did you mean {guess[0]!r}? " if guess else ""
            err(f"{key}: unknown key; {hint}allowed: {', '.join(TOP_KEYS)}", key)
    if ("mission" in data) == ("bench" in data):
        err("name what one cell runs: either mission: FILE or bench: paper | hier (not both)")
        raise SweepError(errors, filename)
    kind = "mission" if "mission" in data else data["bench"]
    if kind != "mission" and kind not in BENCH_PARAMS:
        err(f"bench: expected one of {list(BENCH_PARAMS)}, got {kind!r}", "bench")
        raise SweepError(errors, filename)

    grid: dict[str, list] = {}
    fixed: dict[str, Any] = {}
    for section, target in (("grid", grid), ("fixed", fixed)):
        entries = data.get(section) or {}
        if not isinstance(entries, dict):
            err(f"{section}: expected a mapping parameter -> values, got {entries!r}", section)
            continue
        for param, values in entries.items():
            try:
                vals = parse_values(values) if section == "grid" else [values]
            except ValueError as exc:
                err(f"{section}.{param}: {exc}", section, param)
                continue
            problem = _check_param(kind, str(param), vals)
            if problem:
                err(f"{section}.{param}: {problem}", section, param)
            target[str(param)] = vals if section == "grid" else values
    points = data.get("points") or []
    if not isinstance(points, list) or not all(isinstance(p, dict) for p in points):
        err("points: expected a list of mappings parameter -> value", "points")
        points = []
    for n, point in enumerate(points):
        for param, value in point.items():
            problem = _check_param(kind, str(param), [value])
            if problem:
                err(f"points[{n}].{param}: {problem}", "points")
    seeds: list = []
    if "seeds" in data:
        try:
            seeds = parse_values(data["seeds"])
        except ValueError as exc:
            err(f"seeds: {exc}", "seeds")
        if "seed" in grid or any("seed" in p for p in points):
            err("seeds: the seed is also a grid or point parameter; keep one of them", "seeds")
        bad = [s for s in seeds if isinstance(s, bool) or not isinstance(s, int) or s < 0]
        if bad:
            err(f"seeds: expected whole numbers >= 0, got {bad[0]!r}", "seeds")
    if not grid and not points:
        err("nothing to sweep: give grid: (parameter -> values) and/or points: (a list of cells)")
    if errors:
        raise SweepError(_in_file_order(errors), filename)

    total = (math.prod(len(v) for v in grid.values()) if grid else 0) + len(points)
    total *= max(1, len(seeds))
    if total > MAX_CELLS:
        raise SweepError(
            [
                f"{filename}: {total:,} cells; at most {MAX_CELLS:,} (split the sweep in several files)"
            ],
            filename,
        )
    columns = list(dict.fromkeys([*grid, *(k for p in points for k in p), *fixed]))
    if seeds:
        columns.append("seed")
    combos = [dict(zip(grid, vals)) for vals in itertools.product(*grid.values())] if grid else []
    combos += [{str(k): v for k, v in p.items()} for p in points]
    cell_params = []
    for combo in combos:
        for seed in seeds or [None]:
            params = {**fixed, **combo}
            if seed is not None:
                params["seed"] = seed
            cell_params.append({c: params[c] for c in columns if c in params})

    base = None
    if kind == "mission":
        base = _read_base(data["mission"], base_dir, filename, node)
    cells, seen = [], {}
    for params in cell_params:
        try:
            cell = _resolve(kind, params, base, base_dir)
        except (ValueError, SweepError) as exc:
            errors += [f"{filename}: cell {params}: {e}" for e in _messages(exc)]
            continue
        if cell.key in seen:
            continue  # the same run written twice (a point that is also in the grid)
        seen[cell.key] = True
        cells.append(cell)
    if errors:
        raise SweepError(
            errors[:20] + ([f"... and {len(errors) - 20} more"] if len(errors) > 20 else []),
            filename,
        )

    name = str(data.get("name") or Path(filename).stem)
    output = Path(str(data.get("output") or f"{Path(filename).stem}.csv"))
    if not output.is_absolute():
        output = base_dir / output
    return Sweep(name, kind, columns, cells, output, filename)


def _in_file_order(errors: list[str]) -> list[str]:
    def line(msg: str) -> int:
        m = re.match(r"[^:]*:(\d+):", msg)
        return int(m.group(1)) if m else 0

    return sorted(errors, key=line)


def _messages(exc: Exception) -> list[str]:
    return list(getattr(exc, "errors", None) or [str(exc)])


def _check_param(kind: str, param: str, values: list) -> str | None:
    if kind != "mission":
        known = BENCH_PARAMS[kind]
        if param not in known:
            guess = difflib.get_close_matches(param, list(known), n=1)
            hint = f"did you mean {guess[0]!r}? " if guess else ""
            return f"unknown parameter of bench {kind}; {hint}allowed: {', '.join(known)}"
        check = known[param][1]
        for v in values:
            problem = check(v)
            if problem:
                return problem
        return None
    if param == "world":
        bad = [v for v in values if not isinstance(v, str) or not v]
        return f"expected a sim world name or a mission file, got {bad[0]!r}" if bad else None
    try:
        parts = parse_path(param)
    except ValueError as exc:
        return str(exc)
    return check_mission_path(parts)


def _read_base(mission: Any, base_dir: Path, filename: str, node) -> dict:
    from genmos.mission.schema import MissionError, read_yaml

    path = base_dir / str(mission)
    try:
        data, _ = read_yaml(path.read_bytes(), path.name)
    except OSError as exc:
        line = _line(node, "mission")
        where = f"{filename}:{line}" if line else filename
        raise SweepError(
            [f"{where}: mission: cannot read {path}: {exc.strerror or exc}"], filename
        ) from None
    except MissionError as exc:
        raise SweepError(exc.errors, filename) from None
    if not isinstance(data, dict):
        raise SweepError([f"{filename}: mission: {path} is not a mission (a mapping)"], filename)
    return {"data": data, "dir": str(path.parent)}


def _resolve(kind: str, params: dict, base: dict | None, base_dir: Path) -> Cell:
    if kind != "mission":
        return Cell(dict(params), kind, dict(params), "")
    from genmos.mission.schema import Mission, parse

    data, mdir = copy.deepcopy(base["data"]), base["dir"]
    world = params.get("world")
    if isinstance(world, str) and world.endswith((".yaml", ".yml")):
        other = _read_base(world, base_dir, "world", None)
        data, mdir = copy.deepcopy(other["data"]), other["dir"]
    elif world is not None:
        set_path(data, ["robot", "params", "world"], world)
    for param, value in params.items():
        if param != "world":
            try:
                set_path(data, parse_path(param), value)
            except ValueError as exc:
                raise ValueError(f"{param}: {exc}") from None
    parse(data, Mission)  # raises MissionError (one line per problem) for a bad cell
    return Cell(dict(params), "mission", data, mdir)
