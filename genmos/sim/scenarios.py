"""What a simulated scene holds, as plain data, and the furniture and target catalogue.

A :class:`Scenario` lists the room (walls around an axis-aligned area, and inner walls), the furniture (each piece
a set of axis-aligned boxes, drawn either as box primitives or as a pybullet_data model whose
box model is given here), the targets (pybullet_data models), the named spots where a target can
be put (on, under, behind furniture), fixed target placements (index 0 is the paper's setting),
the surfaces distractors are scattered on, and where the robot starts. The scenes themselves
are world files (:mod:`genmos.sim.worldfile`; the shipped ones in ``genmos/sim/worlds/``).

The boxes are the scene's geometry for the robot's collision checks; they match what is drawn
(for the pybullet_data tables, the boxes are copied from their URDF files).

World frame: metres, z up, the floor at z = 0, the room's south-west inner corner at (0, 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

Vec3 = tuple[float, float, float]
Box = tuple[Vec3, Vec3]  # (min xyz, max xyz)
RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class Asset:
    """A pybullet_data model drawn in place of a furniture piece's boxes."""

    path: str  # relative to pybullet_data.getDataPath()
    position: Vec3
    yaw: float = (
        0.0  # radians; furniture assets use multiples of 90 deg so their boxes stay aligned
    )
    scale: float = 1.0


@dataclass(frozen=True)
class Furniture:
    """A piece of furniture: its box model (world frame), colour, and optionally a model to draw."""

    name: str
    boxes: tuple[Box, ...]
    color: RGBA = (0.6, 0.6, 0.6, 1.0)
    asset: Asset | None = None


@dataclass(frozen=True)
class TargetModel:
    """A target object: a pybullet_data model, scaled."""

    name: str
    path: str
    scale: float = 1.0


@dataclass(frozen=True)
class Spot:
    """Where a target can be put: ``position`` is the bottom centre of the object (m)."""

    name: str
    position: Vec3


@dataclass(frozen=True)
class Surface:
    """A horizontal rectangle at height ``z`` where distractors may lie."""

    lo: tuple[float, float]
    hi: tuple[float, float]
    z: float


@dataclass(frozen=True)
class RobotStart:
    """Where the robot starts: base (x, y), camera height (m), heading and downward pitch (deg)."""

    x: float
    y: float
    height: float = 1.0
    yaw_deg: float = 0.0
    pitch_deg: float = 20.0


@dataclass(frozen=True)
class Scenario:
    """A complete simulated scene (see the module docstring)."""

    name: str
    description: str
    area: tuple[float, float, float, float]  # inner walls: xmin, ymin, xmax, ymax
    furniture: tuple[Furniture, ...]
    targets: tuple[TargetModel, ...]
    spots: tuple[Spot, ...]
    placements: tuple[dict[str, str], ...]  # target name -> spot name
    surfaces: tuple[Surface, ...]
    robot_start: RobotStart
    search_region: Box  # the region a mission of this scene searches
    distractors: int = 6
    wall_height: float = 2.0
    wall_thickness: float = 0.1
    notes: dict[str, str] = field(default_factory=dict)
    walls: tuple[Box, ...] = ()  # inner walls (the doorways are gaps between their boxes)

    def spot(self, name: str) -> Spot:
        for spot in self.spots:
            if spot.name == name:
                return spot
        raise KeyError(
            f"scenario {self.name!r} has no spot {name!r}; spots: {[s.name for s in self.spots]}"
        )

    def target(self, name: str) -> TargetModel:
        for target in self.targets:
            if target.name == name:
                return target
        raise KeyError(f"scenario {self.name!r} has no target {name!r}")


# --- furniture builders (boxes) -------------------------------------------------------------------


def _box(x0, y0, z0, x1, y1, z1) -> Box:
    return ((float(x0), float(y0), float(z0)), (float(x1), float(y1), float(z1)))


def table_boxes(x0, y0, x1, y1, height, top=0.04, leg=0.05) -> tuple[Box, ...]:
    """A table over [x0, x1] x [y0, y1]: a top ending at ``height`` and four legs."""
    boxes = [_box(x0, y0, height - top, x1, y1, height)]
    for lx in (x0, x1 - leg):
        for ly in (y0, y1 - leg):
            boxes.append(_box(lx, ly, 0.0, lx + leg, ly + leg, height - top))
    return tuple(boxes)


def _pybullet_table(
    name: str,
    x: float,
    y: float,
    top: tuple[float, float, float, float],
    legs: tuple[float, float, float, float],
    urdf: str,
) -> Furniture:
    """A pybullet_data table at (x, y): a top of half-size ``top[:2]`` from z ``top[2]`` to
    ``top[3]``; four legs of half-width ``legs[2]`` up to ``legs[3]``, at (+-legs[0], +-legs[1])."""
    hx, hy, z0, z1 = top
    lx, ly, leg, leg_top = legs
    boxes = [_box(x - hx, y - hy, z0, x + hx, y + hy, z1)]
    for dx in (-lx, lx):
        for dy in (-ly, ly):
            boxes.append(_box(x + dx - leg, y + dy - leg, 0.0, x + dx + leg, y + dy + leg, leg_top))
    return Furniture(name, tuple(boxes), (1, 1, 1, 1), Asset(urdf, (x, y, 0.0)))


def pybullet_table(name: str, x: float, y: float) -> Furniture:
    """pybullet_data table/table.urdf at (x, y): a 1.5 x 1.0 m top (z 0.575-0.625), 0.1 m legs."""
    return _pybullet_table(
        name, x, y, (0.75, 0.5, 0.575, 0.625), (0.65, 0.4, 0.05, 0.58), "table/table.urdf"
    )


def pybullet_square_table(name: str, x: float, y: float) -> Furniture:
    """pybullet_data table_square: a 0.6 x 0.6 m top (z 0.56-0.64) on 0.05 m legs."""
    urdf = "table_square/table_square.urdf"
    return _pybullet_table(name, x, y, (0.3, 0.3, 0.56, 0.64), (0.25, 0.25, 0.025, 0.56), urdf)


def couch_boxes(
    x0,
    y0,
    x1,
    y1,
    back_side: str,
    clearance=0.22,
    seat=0.45,
    back=0.9,
    arm=0.65,
    back_depth=0.2,
    arm_width=0.15,
    leg=0.06,
) -> tuple[Box, ...]:
    """A couch on four short legs (``clearance`` m of space under it), backrest on ``back_side``
    ('+x', '-x', '+y', '-y') and arms on the two ends."""
    boxes = [_box(x0, y0, clearance, x1, y1, seat)]
    for lx in (x0, x1 - leg):
        for ly in (y0, y1 - leg):
            boxes.append(_box(lx, ly, 0.0, lx + leg, ly + leg, clearance))
    if back_side == "+y":
        boxes.append(_box(x0, y1 - back_depth, seat, x1, y1, back))
        boxes += [
            _box(x0, y0, seat, x0 + arm_width, y1, arm),
            _box(x1 - arm_width, y0, seat, x1, y1, arm),
        ]
    elif back_side == "-y":
        boxes.append(_box(x0, y0, seat, x1, y0 + back_depth, back))
        boxes += [
            _box(x0, y0, seat, x0 + arm_width, y1, arm),
            _box(x1 - arm_width, y0, seat, x1, y1, arm),
        ]
    elif back_side == "+x":
        boxes.append(_box(x1 - back_depth, y0, seat, x1, y1, back))
        boxes += [
            _box(x0, y0, seat, x1, y0 + arm_width, arm),
            _box(x0, y1 - arm_width, seat, x1, y1, arm),
        ]
    elif back_side == "-x":
        boxes.append(_box(x0, y0, seat, x0 + back_depth, y1, back))
        boxes += [
            _box(x0, y0, seat, x1, y0 + arm_width, arm),
            _box(x0, y1 - arm_width, seat, x1, y1, arm),
        ]
    else:
        raise ValueError(f"back_side: expected '+x', '-x', '+y' or '-y', got {back_side!r}")
    return tuple(boxes)


def tall_chair_boxes(x, y, seat_height=0.75, seat=0.45, back_top=1.25, leg=0.04) -> tuple[Box, ...]:
    """A bar-height chair centred at (x, y) with its backrest on the +x side."""
    h = seat / 2
    x0, x1, y0, y1 = x - h, x + h, y - h, y + h
    boxes = [_box(x0, y0, seat_height - 0.05, x1, y1, seat_height)]
    for lx in (x0, x1 - leg):
        for ly in (y0, y1 - leg):
            boxes.append(_box(lx, ly, 0.0, lx + leg, ly + leg, seat_height - 0.05))
    boxes.append(_box(x1 - 0.04, y0, seat_height, x1, y1, back_top))
    return tuple(boxes)


def wall_shelf_boxes(
    x0, y0, x1, y1, height, boards=4, thick=0.03, open_side="-x"
) -> tuple[Box, ...]:
    """An open shelf over [x0, x1] x [y0, y1] with ``boards`` boards (the first on the floor),
    two side panels and a back panel opposite ``open_side`` ('-x', '+x', '-y', '+y')."""
    boxes = []
    for i in range(boards):
        z = i * (height - thick) / (boards - 1)
        boxes.append(_box(x0, y0, z, x1, y1, z + thick))
    if open_side in ("-x", "+x"):
        boxes += [_box(x0, y0, 0, x1, y0 + thick, height), _box(x0, y1 - thick, 0, x1, y1, height)]
        boxes.append(
            _box(x1 - thick, y0, 0, x1, y1, height)
            if open_side == "-x"
            else _box(x0, y0, 0, x0 + thick, y1, height)
        )
    elif open_side in ("-y", "+y"):
        boxes += [_box(x0, y0, 0, x0 + thick, y1, height), _box(x1 - thick, y0, 0, x1, y1, height)]
        boxes.append(
            _box(x0, y1 - thick, 0, x1, y1, height)
            if open_side == "-y"
            else _box(x0, y0, 0, x1, y0 + thick, height)
        )
    else:
        raise ValueError(f"open_side: expected '-x', '+x', '-y' or '+y', got {open_side!r}")
    return tuple(boxes)


def shelf_board_tops(height, boards=4, thick=0.03) -> list[float]:
    return [i * (height - thick) / (boards - 1) + thick for i in range(boards)]


# --- the targets ----------------------------------------------------------------------------------

CAT = TargetModel(
    "cat", "teddy_vhacd.urdf", scale=2.0
)  # the small teddy, x2: about 0.17 x 0.20 x 0.14 m
MUG = TargetModel("mug", "objects/mug.urdf", scale=1.0)  # about 0.09 x 0.13 x 0.11 m
DUCK = TargetModel("duck", "duck_vhacd.urdf", scale=1.5)  # about 0.14 x 0.13 x 0.10 m

COUCH = (0.25, 0.3, 0.45, 1.0)
WOOD = (0.55, 0.35, 0.2, 1.0)
LIGHT_WOOD = (0.8, 0.65, 0.45, 1.0)
