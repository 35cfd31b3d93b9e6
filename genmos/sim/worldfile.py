"""World files: a simulated scene written as YAML, checked, and turned into a :class:`Scenario`.

A world file describes what a :class:`~genmos.sim.scenarios.Scenario` holds: the floor (a
rectangle, walled around), inner walls (segments or boxes with doorways), furniture (explicit
boxes, the parametric pieces of :mod:`genmos.sim.scenarios` or pybullet_data models), named
spots where targets can be, fixed placements, surfaces for distractors, the robot's start and
the search region. The format is documented in docs/simulation.md ("World files").

The three shipped scenes are world files in ``genmos/sim/worlds/`` (their one definition);
``world: lobby`` names one, ``world: ./my_office.yaml`` (in a mission's sim robot params) reads
a user's file, relative to the mission file.

Errors: :class:`WorldError` with one ``file:line: path: problem`` line per problem, formatted
by the mission schema's machinery (unknown keys with a "did you mean", wrong types, bounds).
:func:`sanity_problems` adds what a schema cannot see: furniture, spots and start inside the
floor, the start on free floor.
"""

from __future__ import annotations

import difflib
import functools
import math
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BeforeValidator, Field, ValidationError, model_validator

from genmos import yamlio
from genmos.problems import Problems
from genmos.sections import FieldProblem, Vec3
from genmos.sections import finite_numbers as _numbers
from genmos.sim import scenarios as sc
from genmos.spec import SpecSection as _Section
from genmos.spec import _line_of, format_loc, validation_messages

SHIPPED = ("lobby", "tables", "kitchen")  # genmos/sim/worlds/<name>.yaml


class WorldError(Problems):
    """A world file that does not validate; ``errors`` holds one line per problem."""

    kind = "world"


# --- value types ---------------------------------------------------------------------------------


def _xy(value: Any) -> tuple[float, float]:
    nums = _numbers(value, 2)
    if nums is None:
        raise ValueError(f"expected 2 numbers [x, y] in metres, got {value!r}")
    return tuple(nums)


def _rgba(value: Any) -> tuple[float, float, float, float]:
    nums = _numbers(value, 4)
    if nums is None or not all(0 <= v <= 1 for v in nums):
        raise ValueError(f"expected 4 numbers [r, g, b, a] between 0 and 1, got {value!r}")
    return tuple(nums)


XY = Annotated[tuple[float, float], BeforeValidator(_xy)]
RGBA = Annotated[tuple[float, float, float, float], BeforeValidator(_rgba)]
Side = Literal["+x", "-x", "+y", "-y"]


def _ordered(lo, hi, key: str = "max") -> None:
    if any(b <= a for a, b in zip(lo, hi)):
        raise FieldProblem(
            (key,), f"must be greater than min {list(lo)} on every axis, got {list(hi)}"
        )


class _MinMax(_Section):
    """A section with corners ``min`` and ``max`` (given by the subclass), checked in order."""

    @model_validator(mode="after")
    def _check_order(self):
        _ordered(self.min, self.max)
        return self


class _Rect(_MinMax):
    min: XY = Field(description="lowest corner [x, y] (m)")
    max: XY = Field(description="highest corner [x, y] (m)")


# --- floor and walls -----------------------------------------------------------------------------


class Floor(_Rect):
    """The floor: a rectangle with walls around it."""

    wall_height: float = Field(2.0, gt=0, description="height of the walls around the floor (m)")
    wall_thickness: float = Field(0.1, gt=0, description="thickness of the walls around it (m)")


class Door(_Section):
    at: float = Field(description="distance of the doorway's centre from the wall's start (m)")
    width: float = Field(gt=0, description="width of the gap (m)")


class Wall(_Section):
    """An inner wall: a segment ``start`` -> ``end`` (along x or y) of a ``thickness``, or a box
    ``min`` / ``max``; doorways are full-height gaps along it."""

    start: XY | None = Field(None, description="one end of the wall's centre line [x, y] (m)")
    end: XY | None = Field(None, description="the other end [x, y] (m)")
    thickness: float = Field(0.1, gt=0, description="thickness of a segment wall (m)")
    min: XY | None = Field(None, description="lowest corner [x, y] of a box wall (m)")
    max: XY | None = Field(None, description="highest corner [x, y] of a box wall (m)")
    height: float | None = Field(None, gt=0, description="height (m); default: the floor's walls")
    doors: list[Door] = Field(default_factory=list, description="doorways along the wall")

    @model_validator(mode="after")
    def _check(self):
        segment = self.start is not None or self.end is not None
        box = self.min is not None or self.max is not None
        if segment == box:
            raise FieldProblem((), "give either start and end (a segment) or min and max (a box)")
        if segment:
            if self.start is None or self.end is None:
                raise FieldProblem(
                    ("end" if self.end is None else "start",), "a segment needs start and end"
                )
            (x0, y0), (x1, y1) = self.start, self.end
            if (x0 != x1) == (y0 != y1):
                raise FieldProblem(
                    ("end",),
                    f"a wall runs along x or along y (same x or same y as start {list(self.start)}), got {list(self.end)}",
                )
        else:
            if self.min is None or self.max is None:
                raise FieldProblem(
                    ("max" if self.max is None else "min",), "a box wall needs min and max"
                )
            _ordered(self.min, self.max)
        length = self.length
        gaps = sorted((d.at - d.width / 2, d.at + d.width / 2, i) for i, d in enumerate(self.doors))
        for a, b, i in gaps:
            if a < 0 or b > length:
                raise FieldProblem(
                    ("doors", i, "at"),
                    f"the doorway {a:g}..{b:g} m does not fit in the wall (0..{length:g} m long); "
                    "'at' is its centre's distance from the wall's start",
                )
        for (_, b, _), (a, _, j) in zip(gaps, gaps[1:]):
            if a < b:
                raise FieldProblem(("doors", j, "at"), "overlaps the previous doorway of this wall")
        return self

    @property
    def length(self) -> float:
        if self.start is not None:
            (x0, y0), (x1, y1) = self.start, self.end
            return abs(x1 - x0) + abs(y1 - y0)
        (x0, y0), (x1, y1) = self.min, self.max
        return max(x1 - x0, y1 - y0)

    def boxes(self, default_height: float) -> tuple[sc.Box, ...]:
        """The wall as boxes, cut at its doorways."""
        h = self.height or default_height
        if self.start is not None:
            (x0, y0), (x1, y1) = self.start, self.end
            t = self.thickness / 2
            along_x = y0 == y1
            sign = 1.0 if (x1 - x0 if along_x else y1 - y0) > 0 else -1.0
            origin = x0 if along_x else y0
            lo_c, hi_c = (y0 - t, y0 + t) if along_x else (x0 - t, x0 + t)
        else:
            (x0, y0), (x1, y1) = self.min, self.max
            along_x = x1 - x0 >= y1 - y0
            sign, origin = 1.0, (x0 if along_x else y0)
            lo_c, hi_c = (y0, y1) if along_x else (x0, x1)
        cuts = [0.0]
        for d in sorted(self.doors, key=lambda d: d.at):
            cuts += [d.at - d.width / 2, d.at + d.width / 2]
        cuts.append(self.length)
        out = []
        for a, b in zip(cuts[::2], cuts[1::2]):
            if b - a <= 1e-9:
                continue
            u0, u1 = sorted((origin + sign * a, origin + sign * b))
            lo, hi = ((u0, lo_c), (u1, hi_c)) if along_x else ((lo_c, u0), (hi_c, u1))
            out.append(((lo[0], lo[1], 0.0), (hi[0], hi[1], float(h))))
        return tuple(out)


# --- furniture -----------------------------------------------------------------------------------


class BoxSpec(_MinMax):
    min: Vec3 = Field(description="lowest corner [x, y, z] (m)")
    max: Vec3 = Field(description="highest corner [x, y, z] (m)")


class TableSpec(_Rect):
    height: float = Field(gt=0, description="height of the top's upper face (m)")
    top: float = Field(0.04, gt=0, description="thickness of the top (m)")
    leg: float = Field(0.05, gt=0, description="side of the square legs (m)")


class CouchSpec(_Rect):
    back: Side = Field(description="side of the backrest: +x, -x, +y or -y")
    clearance: float = Field(0.22, ge=0, description="free space under the seat (m)")
    seat: float = Field(0.45, gt=0, description="height of the seat (m)")


class ChairSpec(_Section):
    position: XY = Field(description="centre of the seat [x, y] (m); the backrest is on +x")
    seat_height: float = Field(0.75, gt=0, description="height of the seat (m)")


class ShelfSpec(_Rect):
    height: float = Field(gt=0, description="height of the top board (m)")
    boards: int = Field(4, ge=2, le=20, description="boards, the first on the floor")
    open: Side = Field("-x", description="the open side: +x, -x, +y or -y")


# the box models of pybullet_data furniture, copied from their URDF files (at position x, y)
MODEL_BOXES = {
    "table/table.urdf": lambda x, y: sc.pybullet_table("", x, y).boxes,
    "table_square/table_square.urdf": lambda x, y: sc.pybullet_square_table("", x, y).boxes,
}


class ModelSpec(_Section):
    path: str = Field(description="a pybullet_data model, e.g. table/table.urdf")
    position: XY = Field(description="where its origin stands [x, y] (m)")
    yaw: float = Field(0.0, description="heading (deg); a multiple of 90 for the catalogued tables")
    scale: float = Field(1.0, gt=0, description="size factor")

    @model_validator(mode="after")
    def _check(self):
        import pybullet_data

        parts = Path(self.path).parts
        if Path(self.path).is_absolute() or ".." in parts:
            raise FieldProblem(("path",), "a path inside pybullet_data (no '..', not absolute)")
        if not (Path(pybullet_data.getDataPath()) / self.path).is_file():
            raise FieldProblem(("path",), f"no model {self.path!r} in pybullet_data")
        if self.path in MODEL_BOXES and self.yaw % 90:
            raise FieldProblem(
                ("yaw",), f"expected a multiple of 90 deg for {self.path}, got {self.yaw:g}"
            )
        return self

    def boxes(self) -> tuple[sc.Box, ...]:
        x, y = self.position
        if self.path not in MODEL_BOXES:
            return (_model_aabb(self.path, x, y, self.yaw, self.scale),)
        boxes = MODEL_BOXES[self.path](x, y)
        if self.scale == 1.0 and self.yaw % 360 == 0:
            return boxes  # as the catalogue writes them, bit for bit
        quarter = int(round(self.yaw / 90)) % 4
        out = []
        for lo, hi in boxes:
            corners = []
            for px, py in ((lo[0], lo[1]), (hi[0], hi[1])):
                dx, dy = (px - x) * self.scale, (py - y) * self.scale
                for _ in range(quarter):
                    dx, dy = -dy, dx
                corners.append((x + dx, y + dy))
            (ax, ay), (bx, by) = corners
            out.append(
                (
                    (min(ax, bx), min(ay, by), lo[2] * self.scale),
                    (max(ax, bx), max(ay, by), hi[2] * self.scale),
                )
            )
        return tuple(out)


@functools.lru_cache(maxsize=256)
def _model_aabb(path: str, x: float, y: float, yaw: float, scale: float) -> sc.Box:
    """The bounding box of a pybullet_data model placed at (x, y) (its box model when none is
    catalogued), from a throw-away pybullet client."""
    import pybullet as pb
    import pybullet_data

    client = pb.connect(pb.DIRECT)
    try:
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
        quat = pb.getQuaternionFromEuler([0.0, 0.0, math.radians(yaw)])
        body = pb.loadURDF(
            path, [x, y, 0.0], quat, useFixedBase=True, globalScaling=scale, physicsClientId=client
        )
        lo, hi = pb.getAABB(body, physicsClientId=client)
        return tuple(float(v) for v in lo), tuple(float(v) for v in hi)
    finally:
        pb.disconnect(physicsClientId=client)


_KINDS = ("boxes", "table", "couch", "chair", "shelf", "model")


class FurnitureSpec(_Section):
    name: str = Field(min_length=1, description="the piece's name (the label of its pixels)")
    color: RGBA = Field((0.6, 0.6, 0.6, 1.0), description="[r, g, b, a] of box-drawn pieces")
    boxes: list[BoxSpec] | None = Field(None, min_length=1, description="explicit boxes")
    table: TableSpec | None = Field(None, description="a table: top on four legs")
    couch: CouchSpec | None = Field(None, description="a couch on short legs, backrest, arms")
    chair: ChairSpec | None = Field(None, description="a bar-height chair")
    shelf: ShelfSpec | None = Field(None, description="an open shelf with boards")
    model: ModelSpec | None = Field(None, description="a pybullet_data model")

    @model_validator(mode="after")
    def _one_kind(self):
        given = [k for k in _KINDS if getattr(self, k) is not None]
        if len(given) != 1:
            raise FieldProblem(
                (given[1],) if given else (),
                f"give exactly one of {', '.join(_KINDS)}"
                + (f"; got {', '.join(given)}" if given else ""),
            )
        return self

    def to_furniture(self) -> sc.Furniture:
        if self.boxes is not None:
            boxes = tuple((b.min, b.max) for b in self.boxes)
        elif self.table is not None:
            t = self.table
            boxes = sc.table_boxes(*t.min, *t.max, t.height, top=t.top, leg=t.leg)
        elif self.couch is not None:
            c = self.couch
            boxes = sc.couch_boxes(*c.min, *c.max, c.back, clearance=c.clearance, seat=c.seat)
        elif self.chair is not None:
            boxes = sc.tall_chair_boxes(*self.chair.position, seat_height=self.chair.seat_height)
        elif self.shelf is not None:
            s = self.shelf
            boxes = sc.wall_shelf_boxes(*s.min, *s.max, s.height, boards=s.boards, open_side=s.open)
        else:
            m = self.model
            asset = sc.Asset(m.path, (*m.position, 0.0), math.radians(m.yaw), m.scale)
            return sc.Furniture(self.name, m.boxes(), (1.0, 1.0, 1.0, 1.0), asset)
        return sc.Furniture(self.name, tuple(boxes), self.color)


# --- spots, surfaces, start ----------------------------------------------------------------------


SPOT_KINDS = ("position", "on_top_of", "under", "behind", "inside")
BEHIND_REACH = 1.0  # a spot behind a piece is on the floor within this distance of it (m)


class SpotSpec(_Section):
    """Where a target can be: an explicit ``position``, or ``on_top_of`` / ``under`` /
    ``behind`` / ``inside`` a piece (not ``on:``, which YAML reads as the boolean true)."""

    name: str = Field(min_length=1, description="the spot's name (placements use it)")
    position: Vec3 | None = Field(None, description="bottom centre of the object [x, y, z] (m)")
    on_top_of: str | None = Field(None, description="on the top of this piece of furniture")
    under: str | None = Field(None, description="on the floor under this piece of furniture")
    behind: str | None = Field(
        None, description=f"on the floor at 'at', beside this piece (within {BEHIND_REACH:g} m)"
    )
    inside: str | None = Field(
        None, description="on a board of this piece that another of its boxes covers"
    )
    at: XY | None = Field(None, description="[x, y] on/under the piece; default: its centre")
    level: int | None = Field(
        None,
        ge=0,
        description="with on_top_of / inside: which surface from the bottom (0); default: the "
        "top (on_top_of) or the bottom (inside)",
    )

    @model_validator(mode="after")
    def _one_way(self):
        given = [k for k in SPOT_KINDS if getattr(self, k) is not None]
        if len(given) != 1:
            raise FieldProblem(
                (given[1],) if len(given) > 1 else (),
                f"give exactly one of {', '.join(SPOT_KINDS)}"
                + (f"; got {', '.join(given)}" if given else ""),
            )
        if self.position is not None and (self.at is not None or self.level is not None):
            raise FieldProblem(
                ("at" if self.at is not None else "level",),
                "only with on_top_of, under, behind or inside",
            )
        if self.behind is not None and self.at is None:
            raise FieldProblem(("at",), "a spot behind a piece needs at: [x, y] on the floor")
        if self.level is not None and self.on_top_of is None and self.inside is None:
            raise FieldProblem(("level",), "only with on_top_of or inside")
        return self

    @property
    def piece(self) -> str | None:
        """The piece of furniture the spot refers to, if any."""
        return self.on_top_of or self.under or self.behind or self.inside


class SurfaceSpec(_Rect):
    """A rectangle where distractors may lie, at height ``z`` or on a piece of furniture."""

    z: float | None = Field(None, description="height (m)")
    on_top_of: str | None = Field(
        None, description="on the top of this piece (at the rectangle's centre)"
    )
    level: int | None = Field(
        None, ge=0, description="with on_top_of: which surface from the bottom"
    )

    @model_validator(mode="after")
    def _one_height(self):
        if (self.z is None) == (self.on_top_of is None):
            raise FieldProblem((), "give either z or on_top_of")
        return self


class StartSpec(_Section):
    position: XY = Field(description="the base's [x, y] (m)")
    height: float = Field(1.0, gt=0, description="camera height (m)")
    yaw: float = Field(0.0, description="heading (deg, 0 = +x, counter-clockwise)")
    pitch: float = Field(20.0, ge=-90, le=90, description="downward pitch of the camera (deg)")


class TargetSpec(_Section):
    name: str = Field(min_length=1, description="the target's name (its detector label)")
    model: str = Field(description="a pybullet_data model, e.g. duck_vhacd.urdf")
    scale: float = Field(1.0, gt=0, description="size factor")


DEFAULT_TARGETS = (sc.CAT, sc.MUG, sc.DUCK)


class World(_Section):
    """A whole world file."""

    name: str | None = Field(None, description="the world's name; default: the file's name")
    description: str = Field("", description="one line for people")
    floor: Floor = Field(description="the floor rectangle, walled around")
    walls: list[Wall] = Field(default_factory=list, description="inner walls with doorways")
    furniture: list[FurnitureSpec] = Field(default_factory=list, description="the furniture")
    targets: list[TargetSpec] | None = Field(
        None, description="the target models; default: cat, mug and duck"
    )
    spots: list[SpotSpec] = Field(min_length=1, description="where targets can be")
    placements: list[dict[str, str]] = Field(
        default_factory=list, description="fixed placements: target -> spot (index 0 first)"
    )
    surfaces: list[SurfaceSpec] = Field(default_factory=list, description="for distractors")
    distractors: int = Field(6, ge=0, le=100, description="random_urdfs objects scattered")
    start: StartSpec = Field(description="where the robot starts")
    search_region: BoxSpec | None = Field(
        None, description="the region a mission searches; default: the floor, 0-1.5 m high"
    )

    @model_validator(mode="after")
    def _references(self):
        pieces: dict[str, int] = {}
        for i, f in enumerate(self.furniture):
            if f.name in pieces:
                raise FieldProblem(("furniture", i, "name"), f"duplicate name {f.name!r}")
            pieces[f.name] = i
        spots = {}
        for i, s in enumerate(self.spots):
            if s.name in spots:
                raise FieldProblem(("spots", i, "name"), f"duplicate name {s.name!r}")
            spots[s.name] = i
            for key in SPOT_KINDS[1:]:
                _known(getattr(s, key), pieces, ("spots", i, key), "piece of furniture")
        for i, s in enumerate(self.surfaces):
            _known(s.on_top_of, pieces, ("surfaces", i, "on_top_of"), "piece of furniture")
        targets = (
            [t.name for t in self.targets] if self.targets else [t.name for t in DEFAULT_TARGETS]
        )
        for i, placement in enumerate(self.placements):
            for target, spot in placement.items():
                _known(target, dict.fromkeys(targets), ("placements", i, target), "target")
                _known(spot, spots, ("placements", i, target), "spot")
            missing = [t for t in targets if t not in placement]
            if missing:
                raise FieldProblem(("placements", i), f"no spot for target(s) {', '.join(missing)}")
            if len(set(placement.values())) < len(placement):
                raise FieldProblem(("placements", i), "two targets share a spot")
        return self


def _known(name: str | None, names: dict, loc: tuple, what: str) -> None:
    if name is None or name in names:
        return
    guess = difflib.get_close_matches(name, list(names), n=1)
    hint = f"did you mean {guess[0]!r}? " if guess else ""
    raise FieldProblem(loc, f"no {what} {name!r}; {hint}known: {', '.join(map(repr, names))}")


# --- from the model to a Scenario ----------------------------------------------------------------


def _top(piece: sc.Furniture, xy: tuple[float, float], level: int | None) -> float | None:
    """Height of the ``level``-th distinct top (from the bottom; default: the highest) among the
    piece's boxes above ``xy``; None when no box is above it."""
    x, y = xy
    tops = sorted({hi[2] for lo, hi in piece.boxes if lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1]})
    if not tops or (level is not None and level >= len(tops)):
        return None
    return tops[-1 if level is None else level]


def _centre(piece: sc.Furniture) -> tuple[float, float]:
    xs = [v for lo, hi in piece.boxes for v in (lo[0], hi[0])]
    ys = [v for lo, hi in piece.boxes for v in (lo[1], hi[1])]
    return (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2


def _check_behind(piece: sc.Furniture, at: tuple[float, float], loc: tuple) -> None:
    """A spot behind ``piece`` is on the floor beside it: not under any of its boxes, and
    within :data:`BEHIND_REACH` of its footprint."""
    x, y = at
    gaps = []
    for lo, hi in piece.boxes:
        dx = max(lo[0] - x, 0.0, x - hi[0])
        dy = max(lo[1] - y, 0.0, y - hi[1])
        gaps.append(math.hypot(dx, dy))
    if min(gaps) <= 0.0:
        raise FieldProblem(
            loc, f"[{x:g}, {y:g}] is under {piece.name!r}, not behind it (use under:)"
        )
    if min(gaps) > BEHIND_REACH:
        raise FieldProblem(
            loc,
            f"[{x:g}, {y:g}] is {min(gaps):.2f} m from {piece.name!r}; a spot behind a piece is "
            f"within {BEHIND_REACH:g} m of it (or give position:)",
        )


def build_scenario(world: World, name: str) -> sc.Scenario:
    """The :class:`Scenario` a validated world describes; raises :class:`FieldProblem` (with
    the path from the top) for a spot or surface that is not over its piece."""
    furniture = tuple(f.to_furniture() for f in world.furniture)
    by_name = {f.name: f for f in furniture}
    spots = []
    for i, s in enumerate(world.spots):
        if s.position is not None:
            spots.append(sc.Spot(s.name, s.position))
            continue
        piece = by_name[s.piece]
        at = s.at if s.at is not None else _centre(piece)
        if s.behind is not None:
            spots.append(sc.Spot(s.name, (at[0], at[1], 0.0)))
            _check_behind(piece, at, ("spots", i, "at"))
            continue
        level = 0 if s.inside is not None and s.level is None else s.level
        z = _top(piece, at, level)
        if z is None:
            key = "level" if level is not None and _top(piece, at, None) is not None else "at"
            raise FieldProblem(
                ("spots", i, key),
                f"no {'surface ' + str(level) + ' of ' if key == 'level' else 'box of '}"
                f"{piece.name!r} above [{at[0]:g}, {at[1]:g}]",
            )
        if s.inside is not None and _top(piece, at, None) <= z:
            raise FieldProblem(
                ("spots", i, "level" if s.level is not None else "inside"),
                f"surface {level} of {piece.name!r} at [{at[0]:g}, {at[1]:g}] is its top: "
                "nothing of it is above, so the spot is on it, not inside (use on_top_of, or "
                "a lower level)",
            )
        spots.append(sc.Spot(s.name, (at[0], at[1], 0.0 if s.under else z)))
    surfaces = []
    for i, s in enumerate(world.surfaces):
        z = s.z
        if s.on_top_of is not None:
            centre = ((s.min[0] + s.max[0]) / 2, (s.min[1] + s.max[1]) / 2)
            z = _top(by_name[s.on_top_of], centre, s.level)
            if z is None:
                raise FieldProblem(
                    ("surfaces", i, "on_top_of"),
                    f"{s.on_top_of!r} has no such surface above the rectangle's centre",
                )
        surfaces.append(sc.Surface(s.min, s.max, z))
    f = world.floor
    targets = (
        tuple(sc.TargetModel(t.name, t.model, t.scale) for t in world.targets)
        if world.targets
        else DEFAULT_TARGETS
    )
    region = world.search_region
    st = world.start
    return sc.Scenario(
        name=world.name or name,
        description=world.description,
        area=(*f.min, *f.max),
        furniture=furniture,
        targets=targets,
        spots=tuple(spots),
        placements=tuple(dict(p) for p in world.placements),
        surfaces=tuple(surfaces),
        robot_start=sc.RobotStart(
            *st.position, height=st.height, yaw_deg=st.yaw, pitch_deg=st.pitch
        ),
        search_region=(region.min, region.max) if region else ((*f.min, 0.0), (*f.max, 1.5)),
        distractors=world.distractors,
        wall_height=f.wall_height,
        wall_thickness=f.wall_thickness,
        walls=tuple(b for w in world.walls for b in w.boxes(f.wall_height)),
    )


# --- reading -------------------------------------------------------------------------------------


def parse_world(
    data: Any, name: str, node: yaml.Node | None = None, filename: str | None = None
) -> sc.Scenario:
    """Validate YAML data as a world and build its scenario; raises :class:`WorldError`."""
    if not isinstance(data, dict):
        what = "empty" if data is None else f"a {type(data).__name__}"
        raise WorldError(
            [f"a world must be a mapping of keys (floor:, furniture:, ...), got {what}"], filename
        )
    try:
        world = World.model_validate(data)
    except ValidationError as exc:
        raise WorldError(validation_messages(exc, World, node, filename), filename) from None
    try:
        return build_scenario(world, name)
    except FieldProblem as exc:
        raise WorldError([_located(exc.subpath, str(exc), node, filename)], filename) from None


def _located(loc: tuple, message: str, node, filename: str | None) -> str:
    line = _line_of(node, loc) if node is not None else None
    prefix = f"{filename}:{line}: " if filename and line else ""
    return f"{prefix}{format_loc(loc) or '(top level)'}: {message}"


def read_world(path: str | Path) -> tuple[sc.Scenario, yaml.Node | None]:
    """Read and validate a world file; returns the scenario and the YAML node tree (for line
    numbers). Raises :class:`WorldError`."""
    path = Path(path)
    data, node = yamlio.load_file(path, kind="world", error=WorldError)
    return parse_world(data, path.stem, node, path.name), node


@functools.lru_cache(maxsize=8)
def _shipped(name: str) -> sc.Scenario:
    ref = resources.files("genmos.sim") / "worlds" / f"{name}.yaml"
    with resources.as_file(ref) as path:
        return read_world(path)[0]


def is_file_name(world: str) -> bool:
    """A ``world:`` that names a file (ends in .yaml / .yml) rather than a shipped scene."""
    return world.lower().endswith((".yaml", ".yml"))


def get_scenario(world: str) -> sc.Scenario:
    """A shipped scene by name (``lobby``) or a world file by path; raises ``ValueError``
    (a :class:`WorldError` for a file that does not validate)."""
    if world in SHIPPED:
        return _shipped(world)
    if is_file_name(world):
        return read_world(world)[0]
    guess = difflib.get_close_matches(world, SHIPPED, n=1)
    hint = f"did you mean {guess[0]!r}? " if guess else ""
    raise ValueError(
        f"world: unknown scene {world!r}; {hint}choose one of {', '.join(SHIPPED)}, "
        "or a world file (./my_office.yaml, relative to the mission file)"
    )


# --- geometric sanity ----------------------------------------------------------------------------


def sanity_problems(
    scenario: sc.Scenario, base_radius: float = 0.25, base_height: float = 0.7
) -> list[tuple[tuple, str]]:
    """What a schema cannot see, as (path, problem) pairs: furniture and walls outside the
    floor, spots and surfaces outside it, the start not on free floor (for a base of
    ``base_radius`` that passes under things above ``base_height``)."""
    import numpy as np

    from genmos.sim.navigation import FloorMap

    x0, y0, x1, y1 = scenario.area
    eps = 1e-9

    def outside(lo, hi) -> bool:
        return lo[0] < x0 - eps or lo[1] < y0 - eps or hi[0] > x1 + eps or hi[1] > y1 + eps

    floor = f"the floor (x {x0:g}..{x1:g}, y {y0:g}..{y1:g} m)"
    out = []
    for i, piece in enumerate(scenario.furniture):
        if any(outside(lo, hi) for lo, hi in piece.boxes):
            out.append((("furniture", i), f"{piece.name!r} reaches outside {floor}"))
    for i, spot in enumerate(scenario.spots):
        if outside(spot.position, spot.position):
            out.append((("spots", i), f"{spot.name!r} at {list(spot.position)} is outside {floor}"))
    for i, s in enumerate(scenario.surfaces):
        if outside(s.lo, s.hi):
            out.append((("surfaces", i), f"the surface reaches outside {floor}"))
    boxes = [b for piece in scenario.furniture for b in piece.boxes] + list(scenario.walls)
    lo = np.array([b[0] for b in boxes], float).reshape(-1, 3)
    hi = np.array([b[1] for b in boxes], float).reshape(-1, 3)
    s = scenario.robot_start
    if outside((s.x, s.y), (s.x, s.y)):
        out.append((("start", "position"), f"[{s.x:g}, {s.y:g}] is outside {floor}"))
    else:
        fm = FloorMap(scenario.area, lo, hi, base_radius, base_height)
        if not fm.is_free((s.x, s.y)):
            out.append(
                (
                    ("start", "position"),
                    f"[{s.x:g}, {s.y:g}] is not free floor: a base of radius {base_radius:g} m "
                    "does not fit there (furniture or a wall is too close)",
                )
            )
    return out


def check_file(path: str | Path, reach: bool = False) -> list[str]:
    """Every problem of a world file (schema, then geometry; with ``reach``, also the floor
    the robot cannot reach and the spots no reachable viewpoint sees, for the sim robot's
    defaults: :mod:`genmos.sim.reach`), one ``file:line: ...`` line each; empty when the world
    is fine."""
    try:
        scenario, node = read_world(path)
    except WorldError as exc:
        return exc.errors
    name = Path(path).name
    found = sanity_problems(scenario)
    if reach and not found:
        from genmos.sim import reach as reach_check

        found = reach_check.problems(scenario, reach_check.check(scenario))
    return [_located(loc, msg, node, name) for loc, msg in found]
