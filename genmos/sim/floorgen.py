"""The seeded floor generator: office and home floors of 50 to 1,000 m^2 as world files.

``generate_floor(area_m2, seed)`` lays out a rectangular floor of the requested area (to the
nearest 5 cm of its length): one or more *bands* of rooms off a corridor (rooms on one side
below 90 m^2, on both sides above), the bands joined by a spine corridor along the west side
when there are several. Every room has a doorway of 0.9-1.2 m to its corridor, some a second
one to the next room. Furniture comes from a catalogue (desks with chairs, tables with chairs,
coffee tables, shelves, cabinets, couches, counters) chosen by the room's kind; each piece
stands flush against a wall or at least ``GAP`` m from it, ``GAP`` m from every other piece
(the base passes between any two), and never in a corridor or the keep-out square of a doorway.
Spots are named places on, under, behind and inside the pieces.

The generator checks its own floor with :mod:`genmos.sim.reach` for the default robot: every
room must hold reachable floor, and every spot no reachable viewpoint sees is dropped (a top
board above the camera's reach, a spot behind a couch with no way to look in). A floor whose
rooms are not all reachable is laid out again from the same generator.

Deterministic: one ``numpy.random.Generator`` seeded with ``seed`` makes every choice, and the
YAML text is the same bytes for the same seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

AREA_RANGE = (50.0, 1000.0)  # m^2
DOOR_WIDTH = (0.9, 1.2)  # m
WALL = 0.1  # inner wall thickness (m)
GAP = 0.7  # free space kept between pieces, and between a piece and a wall it does not touch
DOOR_KEEP = 1.1  # depth of the furniture-free square on each side of a doorway (m)
MAX_LAYOUTS = 8


class FloorGenError(ValueError):
    """Bad generator arguments, or no valid floor for them."""


@dataclass(frozen=True)
class Rect:
    x0: float
    y0: float
    x1: float
    y1: float

    def grow(self, d: float) -> Rect:
        return Rect(self.x0 - d, self.y0 - d, self.x1 + d, self.y1 + d)

    def overlaps(self, o: Rect) -> bool:
        return self.x0 < o.x1 and o.x0 < self.x1 and self.y0 < o.y1 and o.y0 < self.y1

    def inside(self, o: Rect) -> bool:
        eps = 1e-9
        return (
            self.x0 >= o.x0 - eps
            and self.y0 >= o.y0 - eps
            and self.x1 <= o.x1 + eps
            and self.y1 <= o.y1 + eps
        )

    @property
    def centre(self) -> tuple[float, float]:
        return (self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2


@dataclass(frozen=True)
class Room:
    """A room of the layout: its name, kind and interior (inside the wall faces)."""

    name: str
    kind: str
    interior: Rect


@dataclass(frozen=True)
class Doorway:
    """A doorway's centre, width, and the axis its wall runs along."""

    x: float
    y: float
    width: float
    along: str  # "x" or "y"


@dataclass(frozen=True)
class GeneratedFloor:
    """A generated floor: the world file's data, and the layout it was made from."""

    area_m2: float
    seed: int
    world: dict[str, Any]
    rooms: tuple[Room, ...]
    corridors: tuple[Rect, ...]
    doors: tuple[Doorway, ...]
    dropped_spots: tuple[str, ...]

    def scenario(self, name: str | None = None):
        """The :class:`~genmos.sim.scenarios.Scenario` of the world (for ``SimWorld``)."""
        from genmos.sim.worldfile import parse_world

        return parse_world(self.world, name or f"floor-{self.area_m2:g}-{self.seed}")

    def write(self, path) -> Path:
        """Write the world file (atomically) at ``path``; returns the path (a mission's
        ``world: ./floor.yaml`` reads it)."""
        from genmos.fileio import atomic_write_text

        return atomic_write_text(path, self.yaml())

    def yaml(self) -> str:
        """The world file's text (same bytes for the same seed and area)."""
        head = (
            f"# A generated {self.world['description'].split(':')[0]}: "
            f"genmos world generate --area {self.area_m2:g} --seed {self.seed}\n"
            '# The format: docs/simulation.md, "World files".\n'
        )
        return head + yaml.dump(
            self.world,
            Dumper=_Dumper,
            sort_keys=False,
            default_flow_style=None,
            width=100,
            allow_unicode=False,
        )


class _Dumper(yaml.SafeDumper):
    """Safe YAML without anchors and aliases (every piece writes its own colour)."""

    def ignore_aliases(self, data) -> bool:
        return True


def _r(v: float, step: float = 0.001) -> float:
    return float(round(round(float(v) / step) * step, 3))


# --- layout: bands of rooms off corridors ---------------------------------------------------------


@dataclass
class _Layout:
    length: float
    height: float
    walls: list[dict]
    rooms: list[Room]
    corridors: list[Rect]
    doors: list[Doorway]
    start: tuple[float, float, float]  # x, y, yaw


ROOM_KINDS = {
    "office": (("office", 4), ("meeting", 2), ("kitchen", 1), ("storage", 1), ("lounge", 1)),
    "home": (("living", 3), ("dining", 2), ("kitchen", 2), ("study", 2), ("storage", 1)),
}


def _partition(rng: np.random.Generator, a: float, b: float, mean: float) -> list[float]:
    """Cuts of [a, b] into rooms about ``mean`` m wide (on a 5 cm grid)."""
    n = max(1, int(round((b - a) / mean)))
    w = rng.uniform(0.8, 1.2, n)
    cuts = a + np.cumsum(np.concatenate([[0.0], w])) / w.sum() * (b - a)
    cuts = [_r(c, 0.05) for c in cuts]
    cuts[0], cuts[-1] = _r(a), _r(b)
    return cuts


def _layout(rng: np.random.Generator, area: float, style: str) -> _Layout:
    corridor = _r(rng.uniform(1.6, 2.2), 0.05)
    depth = _r(rng.uniform(3.5, 5.0), 0.05)
    # one band of rooms along a corridor for a small floor, unless it would be a long strip
    # (more than 2.9 times as long as deep): then two bands back to back, as on larger floors
    single = area < 90 and area < 2.9 * (depth + corridor) ** 2
    band = depth + corridor if single else 2 * depth + corridor
    n_bands = 1 if single else max(1, int(round(math.sqrt(area) / band)))  # about square
    height = _r(n_bands * band)
    length = _r(area / height, 0.05)
    spine = corridor if n_bands > 1 else 0.0
    kinds, weights = zip(*ROOM_KINDS[style])
    p = np.array(weights, float) / sum(weights)
    walls: list[dict] = []
    rooms: list[Room] = []
    corridors: list[Rect] = []
    doors: list[Doorway] = []
    if spine:
        corridors.append(Rect(0.0, 0.0, spine, height))
    half = WALL / 2
    for b in range(n_bands):
        y0 = b * band
        if single:
            strips = [(y0, y0 + depth, "+y")]  # rooms, and the side their corridor is on
            cy = (y0 + depth, y0 + depth + corridor)
        else:
            strips = [(y0, y0 + depth, "+y"), (y0 + depth + corridor, y0 + band, "-y")]
            cy = (y0 + depth, y0 + depth + corridor)
        corridors.append(Rect(spine, _r(cy[0]), length, _r(cy[1])))
        if b + 1 < n_bands:  # back-to-back rooms of two bands
            walls.append({"start": [spine, _r(y0 + band)], "end": [length, _r(y0 + band)]})
        for sy0, sy1, side in strips:
            sy0, sy1 = _r(sy0), _r(sy1)
            wall_y = sy1 if side == "+y" else sy0
            cuts = _partition(rng, spine, length, rng.uniform(3.5, 5.0))
            if spine:
                walls.append({"start": [spine, sy0], "end": [spine, sy1]})
            corridor_doors = []
            for k, (a, c) in enumerate(zip(cuts, cuts[1:])):
                lo_x = a + (half if (k or spine) else 0.0)
                hi_x = c - (half if k + 1 < len(cuts) - 1 else 0.0)
                lo_y = sy0 + (half if sy0 > 0 else 0.0)
                hi_y = sy1 - (half if sy1 < height else 0.0)
                interior = Rect(_r(lo_x), _r(lo_y), _r(hi_x), _r(hi_y))
                kind = str(rng.choice(kinds, p=p))
                rooms.append(Room(f"room {len(rooms) + 1}", kind, interior))
                width = _r(rng.uniform(*DOOR_WIDTH), 0.05)
                margin = width / 2 + 0.2
                at = _r(rng.uniform(lo_x + margin, max(hi_x - margin, lo_x + margin)), 0.05)
                corridor_doors.append({"at": _r(at - spine), "width": width})
                doors.append(Doorway(at, wall_y, width, "x"))
                if k + 1 < len(cuts) - 1:  # the wall to the next room, sometimes with a door
                    wall = {"start": [c, sy0], "end": [c, sy1]}
                    if rng.random() < 0.3:
                        w2 = _r(rng.uniform(*DOOR_WIDTH), 0.05)
                        m2 = w2 / 2 + 0.25
                        span = (
                            (sy0 + m2, sy1 - m2 - DOOR_KEEP)
                            if side == "+y"
                            else (
                                sy0 + m2 + DOOR_KEEP,
                                sy1 - m2,
                            )
                        )
                        if span[1] > span[0]:
                            at2 = _r(rng.uniform(*span), 0.05)
                            wall["doors"] = [{"at": _r(at2 - sy0), "width": w2}]
                            doors.append(Doorway(c, at2, w2, "y"))
                    walls.append(wall)
            walls.append(
                {"start": [spine, wall_y], "end": [length, wall_y], "doors": corridor_doors}
            )
    c0 = corridors[1] if spine else corridors[0]
    start = (_r(spine + 0.8), _r((c0.y0 + c0.y1) / 2), 0.0)
    return _Layout(length, height, walls, rooms, corridors, doors, start)


# --- the catalogue -------------------------------------------------------------------------------

WOOD = [0.55, 0.35, 0.2, 1]
LIGHT_WOOD = [0.8, 0.65, 0.45, 1]
GREY = [0.6, 0.6, 0.62, 1]
FABRIC = [0.25, 0.3, 0.45, 1]
COUNTER = [0.85, 0.85, 0.8, 1]

ROOM_ITEMS = {  # what a room of each kind tries to hold, in order (the first ones matter most)
    "office": ("desk", "desk", "cabinet", "shelf", "desk", "chair"),
    "meeting": ("table", "cabinet", "shelf"),
    "kitchen": ("counter", "table", "cabinet", "chair"),
    "storage": ("shelf", "cabinet", "shelf", "cabinet"),
    "lounge": ("couch", "coffee table", "shelf", "chair"),
    "living": ("couch", "coffee table", "shelf", "cabinet", "chair"),
    "dining": ("table", "cabinet", "shelf"),
    "study": ("desk", "shelf", "couch", "cabinet"),
}


def _quarter(side: str, local: tuple[float, float, float, float], rect: Rect) -> Rect:
    """Map a rectangle in the item's own frame (x along the wall, y from the wall into the
    room, the item's footprint being [0, w] x [0, d]) into the placed footprint ``rect``,
    whose wall is ``side`` (the side of the room the wall is on)."""
    a0, b0, a1, b1 = local
    w = (rect.x1 - rect.x0) if side in ("-y", "+y") else (rect.y1 - rect.y0)
    if side == "-y":
        return Rect(rect.x0 + a0, rect.y0 + b0, rect.x0 + a1, rect.y0 + b1)
    if side == "+y":
        return Rect(rect.x0 + w - a1, rect.y1 - b1, rect.x0 + w - a0, rect.y1 - b0)
    if side == "-x":
        return Rect(rect.x0 + b0, rect.y0 + w - a1, rect.x0 + b1, rect.y0 + w - a0)
    return Rect(rect.x1 - b1, rect.y0 + a0, rect.x1 - b0, rect.y0 + a1)


FACING = {"-y": "+y", "+y": "-y", "-x": "+x", "+x": "-x"}  # the way into the room


def _item_size(rng, item: str) -> tuple[float, float, bool]:
    """(width along the wall, depth, stands against a wall) of an item's footprint."""
    u = lambda a, b: _r(rng.uniform(a, b), 0.05)  # noqa: E731
    if item == "desk":
        return u(1.2, 1.6), u(0.6, 0.8) + 0.55, True  # desk, a chair in front
    if item == "table":
        return u(1.2, 2.0) + 1.1, u(0.8, 1.0) + 1.1, False  # chairs on every side
    if item == "coffee table":
        return u(0.8, 1.1), u(0.5, 0.6), False
    if item == "shelf":
        return u(0.8, 1.6), u(0.35, 0.45), True
    if item == "cabinet":
        return u(0.6, 1.2), u(0.45, 0.6), True
    if item == "couch":
        return u(1.6, 2.2), u(0.8, 0.9) + u(0.35, 0.45), True  # couch, the gap behind it
    if item == "counter":
        return u(1.5, 2.5), 0.6, True
    return 0.45, 0.45, False  # chair


class _Namer:
    def __init__(self):
        self.counts: dict[str, int] = {}

    def __call__(self, kind: str) -> str:
        self.counts[kind] = self.counts.get(kind, 0) + 1
        return f"{kind} {self.counts[kind]}"


def _xy(x: float, y: float) -> list[float]:
    return [_r(x), _r(y)]


def _pieces(rng, item: str, fp: Rect, side: str, name: _Namer):
    """The furniture specs and spot specs of an item placed on footprint ``fp`` (``side``: the
    wall it stands against, or the side its chairs' backs face for a free-standing table)."""
    pieces: list[dict] = []
    spots: list[dict] = []
    d_into = fp.y1 - fp.y0 if side in ("-y", "+y") else fp.x1 - fp.x0

    def local(a0, b0, a1, b1) -> Rect:
        return _quarter(side, (a0, b0, a1, b1), fp)

    def table(r: Rect, height: float, colour, label: str, under: bool = True) -> str:
        n = name(label)
        pieces.append(
            {
                "name": n,
                "color": colour,
                "table": {"min": _xy(r.x0, r.y0), "max": _xy(r.x1, r.y1), "height": _r(height)},
            }
        )
        inset = 0.15
        at = (
            rng.uniform(r.x0 + inset, r.x1 - inset),
            rng.uniform(r.y0 + inset, r.y1 - inset),
        )
        spots.append({"name": f"on {n}", "on_top_of": n, "at": _xy(*at)})
        if under:
            spots.append({"name": f"under {n}", "under": n, "at": _xy(*r.centre)})
        return n

    def chair(x: float, y: float) -> None:
        n = name("chair")
        pieces.append(
            {"name": n, "color": WOOD, "chair": {"position": _xy(x, y), "seat_height": 0.45}}
        )
        spots.append({"name": f"on {n}", "on_top_of": n, "at": _xy(x - 0.05, y)})

    w = fp.x1 - fp.x0 if side in ("-y", "+y") else fp.y1 - fp.y0
    if item == "desk":
        desk_d = d_into - 0.55
        table(local(0, 0, w, desk_d), rng.uniform(0.72, 0.76), LIGHT_WOOD, "desk")
        cx, cy = local(w / 2 - 0.225, desk_d + 0.1, w / 2 + 0.225, desk_d + 0.55).centre
        chair(cx, cy)
    elif item == "table":
        top = Rect(fp.x0 + 0.55, fp.y0 + 0.55, fp.x1 - 0.55, fp.y1 - 0.55)
        table(top, rng.uniform(0.72, 0.76), WOOD, "table")
        cx, cy = top.centre
        for y in (top.y0 - 0.325, top.y1 + 0.325):
            chair(cx, y)
        if rng.random() < 0.5:
            chair(top.x1 + 0.325, cy)
    elif item == "coffee table":
        table(fp, rng.uniform(0.42, 0.48), WOOD, "coffee table")
    elif item in ("shelf", "cabinet"):
        n = name(item)
        height = rng.uniform(1.2, 1.9) if item == "shelf" else rng.uniform(0.75, 0.95)
        boards = int(rng.integers(3, 6)) if item == "shelf" else int(rng.integers(2, 4))
        pieces.append(
            {
                "name": n,
                "color": LIGHT_WOOD if item == "shelf" else GREY,
                "shelf": {
                    "min": _xy(fp.x0, fp.y0),
                    "max": _xy(fp.x1, fp.y1),
                    "height": _r(height),
                    "boards": boards,
                    "open": FACING[side],
                },
            }
        )
        cx, cy = fp.centre
        if item == "shelf":
            for level in range(1, boards):
                spots.append(
                    {
                        "name": f"on {n}, board {level + 1}",
                        "on_top_of": n,
                        "at": _xy(cx, cy),
                        "level": level,
                    }
                )
        else:
            spots.append({"name": f"inside {n}", "inside": n, "at": _xy(cx, cy), "level": 0})
            spots.append({"name": f"on {n}", "on_top_of": n, "at": _xy(cx, cy)})
    elif item == "couch":
        depth = rng.uniform(0.8, 0.9)
        gap = d_into - depth
        r = local(0, gap, w, d_into)
        n = name("couch")
        pieces.append(
            {
                "name": n,
                "color": FABRIC,
                "couch": {"min": _xy(r.x0, r.y0), "max": _xy(r.x1, r.y1), "back": side},
            }
        )
        seat = local(w / 2 - 0.3, gap + 0.35, w / 2 + 0.3, gap + 0.55)
        spots.append({"name": f"on {n}", "on_top_of": n, "at": _xy(*seat.centre)})
        spots.append({"name": f"under {n}", "under": n, "at": _xy(*r.centre)})
        behind = local(0.25, gap / 2 - 0.01, 0.35, gap / 2 + 0.01).centre
        spots.append({"name": f"behind {n}", "behind": n, "at": _xy(*behind)})
    elif item == "counter":
        n = name("counter")
        pieces.append(
            {
                "name": n,
                "color": COUNTER,
                "boxes": [{"min": [*_xy(fp.x0, fp.y0), 0.0], "max": [*_xy(fp.x1, fp.y1), 0.9]}],
            }
        )
        at = local(w * rng.uniform(0.2, 0.8) - 0.05, 0.25, w * 0.5 + 0.05, 0.35).centre
        spots.append({"name": f"on {n}", "on_top_of": n, "at": _xy(*at)})
    else:
        chair(*fp.centre)
    return pieces, spots


def _furnish(rng, lay: _Layout, name: _Namer):
    """Furniture and spots for every room (see the module docstring for the rules)."""
    keep_out = []
    for d in lay.doors:
        h = d.width / 2 + 0.1
        if d.along == "x":
            keep_out.append(Rect(d.x - h, d.y - DOOR_KEEP, d.x + h, d.y + DOOR_KEEP))
        else:
            keep_out.append(Rect(d.x - DOOR_KEEP, d.y - h, d.x + DOOR_KEEP, d.y + h))
    furniture: list[dict] = []
    spots: list[dict] = []
    surfaces: list[dict] = []
    for room in lay.rooms:
        inner = room.interior
        placed: list[Rect] = []
        room_area = (inner.x1 - inner.x0) * (inner.y1 - inner.y0)
        n_items = int(np.clip(round(room_area / 5.0), 1, len(ROOM_ITEMS[room.kind])))
        for item in ROOM_ITEMS[room.kind][:n_items]:
            w, d, at_wall = _item_size(rng, item)
            fp = side = None
            for _ in range(40):
                if at_wall:
                    side = str(rng.choice(["-y", "+y", "-x", "+x"]))
                    along = (inner.x0, inner.x1) if side in ("-y", "+y") else (inner.y0, inner.y1)
                    if along[1] - along[0] < w:
                        continue
                    a = _r(rng.uniform(along[0], along[1] - w), 0.05)
                    a = min(max(a, along[0]), along[1] - w)
                    if side == "-y":
                        cand = Rect(a, inner.y0, a + w, inner.y0 + d)
                    elif side == "+y":
                        cand = Rect(a, inner.y1 - d, a + w, inner.y1)
                    elif side == "-x":
                        cand = Rect(inner.x0, a, inner.x0 + d, a + w)
                    else:
                        cand = Rect(inner.x1 - d, a, inner.x1, a + w)
                else:
                    side = "-y"
                    lo_x, hi_x = inner.x0 + GAP, inner.x1 - GAP - w
                    lo_y, hi_y = inner.y0 + GAP, inner.y1 - GAP - d
                    if hi_x < lo_x or hi_y < lo_y:
                        break
                    x = _r(rng.uniform(lo_x, hi_x), 0.05)
                    y = _r(rng.uniform(lo_y, hi_y), 0.05)
                    cand = Rect(x, y, x + w, y + d)
                if not cand.inside(inner):
                    continue
                if any(cand.overlaps(k) for k in keep_out):
                    continue
                if any(cand.grow(GAP / 2).overlaps(o.grow(GAP / 2)) for o in placed):
                    continue
                fp = cand
                break
            if fp is None:
                continue
            placed.append(fp)
            p, s = _pieces(rng, item, fp, side, name)
            furniture += p
            spots += s
            for piece in p:
                t = piece.get("table")
                if t and len(surfaces) < 12:
                    (x0, y0), (x1, y1) = t["min"], t["max"]
                    surfaces.append(
                        {
                            "min": _xy(x0 + 0.1, y0 + 0.1),
                            "max": _xy(x1 - 0.1, y1 - 0.1),
                            "on_top_of": piece["name"],
                        }
                    )
    return furniture, spots, surfaces


# --- the whole floor ----------------------------------------------------------------------------


def check_area(area_m2: float) -> float:
    """``area_m2`` as a float in :data:`AREA_RANGE`, or a :class:`FloorGenError` naming it."""
    lo, hi = AREA_RANGE
    try:
        a = float(area_m2)
    except (TypeError, ValueError):
        raise FloorGenError(f"--area: expected a number of m^2, got {area_m2!r}") from None
    if not (math.isfinite(a) and lo <= a <= hi):
        raise FloorGenError(
            f"--area: the generator makes floors of {lo:g} to {hi:g} m^2, got {a:.6g} (choose an area in that range)"
        )
    return a


def _world_dict(lay: _Layout, style: str, furniture, spots, surfaces, placements) -> dict:
    x, y, yaw = lay.start
    area = lay.length * lay.height
    return {
        "description": f"{style} floor: {len(lay.rooms)} rooms off corridors, "
        f"{lay.length:g} m x {lay.height:g} m ({area:.0f} m^2)",
        "floor": {"min": [0.0, 0.0], "max": [_r(lay.length), _r(lay.height)]},
        "walls": lay.walls,
        "furniture": furniture,
        "spots": spots,
        "placements": placements,
        "surfaces": surfaces,
        "distractors": min(6, len(surfaces)),
        "start": {"position": [x, y], "height": 1.0, "yaw": yaw, "pitch": 20.0},
        "search_region": {"min": [0.0, 0.0, 0.0], "max": [_r(lay.length), _r(lay.height), 1.5]},
    }


def _placements(rng, names: list[str], targets=("cat", "mug", "duck"), n: int = 3) -> list[dict]:
    if len(names) < len(targets):
        return []
    out = []
    for _ in range(n):
        pick = rng.choice(len(names), size=len(targets), replace=False)
        out.append({t: names[int(k)] for t, k in zip(targets, pick)})
    return out


def generate_floor(area_m2: float, seed: int, robot=None) -> GeneratedFloor:
    """A floor of about ``area_m2`` m^2 (50..1,000) from ``seed``; its spots all reachable and
    visible for ``robot`` (a :class:`genmos.sim.reach.RobotReach`; default: the sim robot's
    defaults). Raises :class:`FloorGenError` for a bad area or seed."""
    from genmos.sim import reach
    from genmos.sim.worldfile import WorldError, parse_world

    area = check_area(area_m2)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise FloorGenError(f"--seed: expected an integer >= 0, got {seed!r}")
    rng = np.random.default_rng(int(seed))
    style = str(rng.choice(["office", "home"]))
    robot = robot or reach.RobotReach.from_params()
    for _ in range(MAX_LAYOUTS):
        lay = _layout(rng, area, style)
        furniture, spots, surfaces = _furnish(rng, lay, _Namer())
        if not spots:
            continue
        data = _world_dict(lay, style, furniture, spots, surfaces, [])
        try:
            scenario = parse_world(data, "generated")
        except WorldError as exc:  # a generator bug: say it, never write a bad file
            raise FloorGenError(f"the generated world does not validate: {exc}") from exc
        report = reach.check(scenario, robot)
        if not report.start_ok or not _rooms_reachable(lay, report, robot.resolution):
            continue
        ok = report.ok_spots
        kept = [s for s, good in zip(spots, ok) if good]
        if len(kept) < 3:
            continue
        dropped = tuple(s["name"] for s, good in zip(spots, ok) if not good)
        data = _world_dict(
            lay, style, furniture, kept, surfaces, _placements(rng, [s["name"] for s in kept])
        )
        parse_world(data, "generated")  # the final file validates too
        return GeneratedFloor(
            area_m2=area,
            seed=int(seed),
            world=data,
            rooms=tuple(lay.rooms),
            corridors=tuple(lay.corridors),
            doors=tuple(lay.doors),
            dropped_spots=dropped,
        )
    raise FloorGenError(
        f"no valid floor of {area:g} m^2 for seed {seed} after {MAX_LAYOUTS} layouts; "
        "try another seed"
    )


def _rooms_reachable(lay: _Layout, report, res: float) -> bool:
    """Every room's interior holds floor reachable from the start."""
    for room in lay.rooms:
        r = room.interior
        i0, i1 = int(r.x0 / res) + 1, int(r.x1 / res) - 1
        j0, j1 = int(r.y0 / res) + 1, int(r.y1 / res) - 1
        if not report.reachable[i0:i1, j0:j1].any():
            return False
    return True
