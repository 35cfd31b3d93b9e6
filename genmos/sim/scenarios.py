"""The simulated scenes as plain data: lobby, tables and kitchen.

A :class:`Scenario` lists the room (walls around an axis-aligned area), the furniture (each piece
a set of axis-aligned boxes, drawn either as box primitives or as a pybullet_data model whose
box model is given here), the targets (pybullet_data models), the named spots where a target can
be put (on, under, behind furniture), fixed target placements (index 0 is the paper's setting),
the surfaces distractors are scattered on, and where the robot starts.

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


def pybullet_table(name: str, x: float, y: float) -> Furniture:
    """pybullet_data table/table.urdf at (x, y): a 1.5 x 1.0 m top (z 0.575-0.625), 0.1 m legs."""
    boxes = [_box(x - 0.75, y - 0.5, 0.575, x + 0.75, y + 0.5, 0.625)]
    for dx in (-0.65, 0.65):
        for dy in (-0.4, 0.4):
            boxes.append(
                _box(x + dx - 0.05, y + dy - 0.05, 0.0, x + dx + 0.05, y + dy + 0.05, 0.58)
            )
    return Furniture(name, tuple(boxes), (1, 1, 1, 1), Asset("table/table.urdf", (x, y, 0.0)))


def pybullet_square_table(name: str, x: float, y: float) -> Furniture:
    """pybullet_data table_square: a 0.6 x 0.6 m top (z 0.56-0.64) on 0.05 m legs."""
    boxes = [_box(x - 0.3, y - 0.3, 0.56, x + 0.3, y + 0.3, 0.64)]
    for dx in (-0.25, 0.25):
        for dy in (-0.25, 0.25):
            boxes.append(
                _box(x + dx - 0.025, y + dy - 0.025, 0.0, x + dx + 0.025, y + dy + 0.025, 0.56)
            )
    return Furniture(
        name, tuple(boxes), (1, 1, 1, 1), Asset("table_square/table_square.urdf", (x, y, 0.0))
    )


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


def lobby() -> Scenario:
    """The 5 m x 5 m lobby of the paper's hierarchical demonstration (cat on a tall chair)."""
    shelf_tops = shelf_board_tops(1.4)
    furniture = (
        Furniture("couch", couch_boxes(0.4, 3.6, 2.4, 4.4, back_side="+y"), COUCH),
        pybullet_table("table", 1.3, 1.4),
        pybullet_square_table("small table", 3.9, 0.9),
        Furniture("tall chair", tall_chair_boxes(3.9, 2.7), WOOD),
        Furniture("shelf", wall_shelf_boxes(4.55, 3.6, 4.95, 4.8, 1.4, open_side="-x"), LIGHT_WOOD),
    )
    spots = (
        Spot("on the tall chair", (3.87, 2.7, 0.75)),
        Spot("under the couch", (1.6, 3.9, 0.0)),
        Spot("behind the couch", (1.0, 4.7, 0.0)),
        Spot("on the table", (1.0, 1.6, 0.625)),
        Spot("under the table", (1.6, 1.3, 0.0)),
        Spot("on the small table", (3.9, 0.9, 0.64)),
        Spot("on the shelf", (4.75, 4.2, shelf_tops[1])),
        Spot("beside the shelf", (4.7, 3.3, 0.0)),
    )
    placements = (
        {"cat": "on the tall chair", "mug": "on the table", "duck": "under the couch"},
        {"cat": "under the couch", "mug": "on the shelf", "duck": "on the small table"},
        {"cat": "behind the couch", "mug": "on the small table", "duck": "under the table"},
        {"cat": "on the shelf", "mug": "on the table", "duck": "beside the shelf"},
    )
    surfaces = (  # away from the walkways: the base treats every object as an obstacle
        Surface((0.7, 1.0), (1.9, 1.8), 0.625),  # table top
        Surface((3.7, 0.7), (4.1, 1.1), 0.64),  # small table top
        Surface((4.65, 3.7), (4.85, 4.7), shelf_tops[2]),  # shelf, third board
        Surface((0.1, 2.2), (0.25, 3.4), 0.0),  # floor along the west wall
        Surface((4.5, 0.1), (4.9, 0.3), 0.0),  # floor in the south-east corner
    )
    return Scenario(
        name="lobby",
        description="5 m x 5 m lobby: couch, table, small table, tall chair, shelf",
        area=(0.0, 0.0, 5.0, 5.0),
        furniture=furniture,
        targets=(CAT, MUG, DUCK),
        spots=spots,
        placements=placements,
        surfaces=surfaces,
        robot_start=RobotStart(2.8, 0.45, height=1.0, yaw_deg=90.0, pitch_deg=20.0),
        search_region=_box(0.0, 0.0, 0.0, 5.0, 5.0, 1.5),
    )


def tables() -> Scenario:
    """Two tables and a separating board (the paper's first Spot region, 9 m^2 x 1.5 m)."""
    furniture = (
        pybullet_table("white table", 1.3, 1.3),
        Furniture("wooden table", table_boxes(2.0, 2.35, 3.2, 3.05, 0.72), WOOD),
        Furniture("board", (_box(0.9, 2.1, 0.0, 2.1, 2.13, 1.0),), (0.9, 0.9, 0.85, 1.0)),
    )
    spots = (
        Spot("under the wooden table", (2.7, 2.7, 0.0)),
        Spot("on the white table", (1.0, 1.5, 0.625)),
        Spot("under the white table", (1.6, 1.15, 0.0)),
        Spot("on the wooden table", (3.0, 2.55, 0.72)),
        Spot("behind the board", (1.5, 2.35, 0.0)),
    )
    placements = (
        {
            "cat": "under the wooden table",
            "mug": "on the white table",
            "duck": "under the white table",
        },
        {"cat": "behind the board", "mug": "on the wooden table", "duck": "on the white table"},
    )
    surfaces = (
        Surface((0.7, 0.9), (1.9, 1.7), 0.625),
        Surface((2.1, 2.45), (3.1, 2.95), 0.72),
        Surface((0.1, 3.6), (0.4, 3.9), 0.0),  # floor in the north-west corner
    )
    return Scenario(
        name="tables",
        description="two tables and a separating board, search region 3 m x 3 m x 1.5 m",
        area=(0.0, 0.0, 4.0, 4.0),
        furniture=furniture,
        targets=(CAT, MUG, DUCK),
        spots=spots,
        placements=placements,
        surfaces=surfaces,
        robot_start=RobotStart(3.3, 0.6, height=1.0, yaw_deg=135.0, pitch_deg=25.0),
        search_region=_box(0.5, 0.5, 0.0, 3.5, 3.5, 1.5),
        distractors=4,
    )


def kitchen() -> Scenario:
    """A kitchen corner: countertop, shelf, couch (the paper's second Spot region, 7.5 m^2 x 2.2 m)."""
    shelf_tops = shelf_board_tops(1.8, boards=5)
    furniture = (
        Furniture("countertop", (_box(0.3, 2.4, 0.0, 2.3, 3.0, 0.9),), (0.85, 0.85, 0.8, 1.0)),
        Furniture(
            "shelf", wall_shelf_boxes(3.1, 1.2, 3.5, 2.4, 1.8, boards=5, open_side="-x"), LIGHT_WOOD
        ),
        Furniture("couch", couch_boxes(0.3, 0.0, 2.1, 0.85, back_side="-y"), COUCH),
    )
    spots = (
        Spot("under the couch", (1.2, 0.5, 0.0)),
        Spot("on the countertop corner", (2.15, 2.55, 0.9)),
        Spot("on the shelf", (3.3, 1.8, shelf_tops[2])),
        Spot("on the couch", (0.8, 0.55, 0.45)),
    )
    placements = (
        {"cat": "under the couch", "mug": "on the countertop corner", "duck": "on the shelf"},
        {"cat": "on the shelf", "mug": "on the couch", "duck": "on the countertop corner"},
    )
    surfaces = (
        Surface((0.4, 2.5), (1.9, 2.9), 0.9),
        Surface((3.1, 0.1), (3.4, 0.4), 0.0),  # floor in the south-east corner
    )
    return Scenario(
        name="kitchen",
        description="kitchen corner: countertop, shelf and couch, search region 3 m x 2.5 m x 2.2 m",
        area=(0.0, 0.0, 3.5, 3.0),
        furniture=furniture,
        targets=(CAT, MUG, DUCK),
        spots=spots,
        placements=placements,
        surfaces=surfaces,
        robot_start=RobotStart(2.5, 1.6, height=0.9, yaw_deg=180.0, pitch_deg=25.0),
        search_region=_box(0.45, 0.25, 0.0, 3.45, 2.75, 2.2),
        distractors=4,
    )


SCENARIOS = {"lobby": lobby, "tables": tables, "kitchen": kitchen}


def get_scenario(name: str) -> Scenario:
    try:
        return SCENARIOS[name]()
    except KeyError:
        raise ValueError(
            f"world: unknown scenario {name!r}; choose one of {sorted(SCENARIOS)}"
        ) from None
