"""Today's three scenes as the Python code built them before they became world files
(genmos/sim/worlds/*.yaml): the reference the shipped world files must reproduce box by box."""

from __future__ import annotations

from genmos.sim.scenarios import (
    CAT,
    COUCH,
    DUCK,
    LIGHT_WOOD,
    MUG,
    WOOD,
    Furniture,
    RobotStart,
    Scenario,
    Spot,
    Surface,
    _box,
    couch_boxes,
    pybullet_square_table,
    pybullet_table,
    shelf_board_tops,
    table_boxes,
    tall_chair_boxes,
    wall_shelf_boxes,
)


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


REFERENCE = {"lobby": lobby, "tables": tables, "kitchen": kitchen}
