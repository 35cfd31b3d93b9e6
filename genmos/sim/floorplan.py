"""The floor plan of a world, drawn from above: walls, doorways, furniture, spots, start.

Only what a :class:`~genmos.sim.scenarios.Scenario` holds is drawn (no pybullet, no rendering):
the outer walls around the floor, the inner walls (their doorways are the gaps), every piece of
furniture as the outline of its box model with its name, the spots where targets can be
(numbered, named in the legend), the distractor surfaces hatched, the search region dashed,
and the robot's start with its heading.

A large floor (a generated one: more than ``LARGE_SPOTS`` spots or a side over ``LARGE_SIDE``
m) is drawn bigger (up to ``LARGE_PIXELS`` along its longer side) with smaller labels: spots
at the same place share one marker labelled with their numbers, small pieces (chairs) go
unnamed (their spots name them), and the numbered list of spots is set in columns below.
"""

from __future__ import annotations

import math
from pathlib import Path

from genmos.sim.scenarios import Scenario

MIN_PIXELS = 900  # the longer side of the picture, at least
LARGE_SPOTS = 24
LARGE_SIDE = 12.0  # m
LARGE_PIXELS = 2200
SMALL_PIECE_M2 = 0.3  # unnamed on a large floor
COLUMN_IN = 2.7  # width of a column of the spot list (inches)


def _spot_label(ax, x: float, y: float, text: str, ha: str, va: str, color: str, size: float):
    """A spot's number on the plan: bold, above the spot markers."""
    ax.text(x, y, text, ha=ha, va=va, color=color, fontsize=size, fontweight="bold", zorder=7)


def _number_ranges(numbers: list[int]) -> str:
    """1, 2, 3, 5 -> '1-3,5'."""
    out, start = [], numbers[0]
    for a, b in zip(numbers, numbers[1:] + [None]):
        if b != a + 1:
            out.append(f"{start}-{a}" if a > start else str(a))
            start = b
    return ",".join(out)


def draw(scenario: Scenario, output: str | Path, dpi: int = 100) -> Path:
    """Write the floor plan of ``scenario`` as a PNG at ``output``; returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrow, Rectangle

    x0, y0, x1, y1 = scenario.area
    t = scenario.wall_thickness
    w, h = x1 - x0 + 2 * t, y1 - y0 + 2 * t
    large = len(scenario.spots) > LARGE_SPOTS or max(w, h) > LARGE_SIDE
    if large:
        scale = min(LARGE_PIXELS / max(w, h), 100.0) / dpi  # inches per metre
        columns = max(1, min(5, int(w * scale // COLUMN_IN) - 1))  # and the legend beside them
        rows = -(-len(scenario.spots) // columns)
        list_h = 0.16 * rows + 0.6
        fig_w, fig_h = w * scale + 1.2, h * scale + 1.4 + list_h
        fig = plt.figure(figsize=(fig_w, fig_h), dpi=dpi)
        ax = fig.add_axes(
            [0.8 / fig_w, (0.5 + list_h) / fig_h, w * scale / fig_w, h * scale / fig_h]
        )
    else:
        longest = max((len(sp.name) for sp in scenario.spots), default=10)
        legend_w = max(4.0, 0.1 * longest + 2.0)  # inches beside the plan for the legend
        plan_in = MIN_PIXELS / dpi
        scale = plan_in / max(w, h)
        fig_w, fig_h = w * scale + 1.0 + legend_w, max(h * scale + 1.4, MIN_PIXELS / dpi)
        fig = plt.figure(figsize=(fig_w, fig_h), dpi=dpi)
        axw = (w * scale) / fig_w
        ax = fig.add_axes([0.8 / fig_w, 0.7 / fig_h, axw, 1 - 1.3 / fig_h])
        panel = (1.0 + w * scale) / fig_w + 0.01  # left edge of the legend panel (figure fraction)
    ax.set_aspect("equal")
    ax.set_xlim(x0 - t - 0.1, x1 + t + 0.1)
    ax.set_ylim(y0 - t - 0.1, y1 + t + 0.1)
    ax.set_facecolor("#f4f1ea")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, color="#d8d4cc", linewidth=0.6)
    ax.set_title(
        f"{scenario.name}: {scenario.description}" if scenario.description else scenario.name
    )
    wall = "#3a3a3a"
    for lo, hi in (
        ((x0 - t, y0 - t), (x1 + t, y0)),
        ((x0 - t, y1), (x1 + t, y1 + t)),
        ((x0 - t, y0), (x0, y1)),
        ((x1, y0), (x1 + t, y1)),
        *(((a[0], a[1]), (b[0], b[1])) for a, b in scenario.walls),
    ):
        ax.add_patch(Rectangle(lo, hi[0] - lo[0], hi[1] - lo[1], color=wall, zorder=3))
    (rx0, ry0, _), (rx1, ry1, _) = scenario.search_region
    ax.add_patch(
        Rectangle(
            (rx0, ry0),
            rx1 - rx0,
            ry1 - ry0,
            fill=False,
            ls="--",
            lw=1.5,
            ec="#2a7ab8",
            zorder=2,
            label="search region",
        )
    )
    for k, s in enumerate(scenario.surfaces):
        ax.add_patch(
            Rectangle(
                s.lo,
                s.hi[0] - s.lo[0],
                s.hi[1] - s.lo[1],
                fill=False,
                hatch="///",
                ec="#9a8f6a",
                lw=0.8,
                zorder=2,
                label="distractor surface" if k == 0 else None,
            )
        )
    for piece in scenario.furniture:
        colour = piece.color[:3] if piece.asset is None else (0.75, 0.75, 0.75)
        xs, ys = [], []
        for lo, hi in piece.boxes:
            ax.add_patch(
                Rectangle(
                    lo[:2],
                    hi[0] - lo[0],
                    hi[1] - lo[1],
                    fc=(*colour, 0.35),
                    ec=(*[c * 0.6 for c in colour], 1.0),
                    lw=0.8,
                    zorder=2,
                )
            )
            xs += [lo[0], hi[0]]
            ys += [lo[1], hi[1]]
        if large and (max(xs) - min(xs)) * (max(ys) - min(ys)) < SMALL_PIECE_M2:
            continue
        ax.text(  # above the piece: the spots on it stay visible
            (min(xs) + max(xs)) / 2,
            max(ys) + 0.04,
            piece.name,
            ha="center",
            va="bottom",
            fontsize=6 if large else 10,
            zorder=5,
            bbox={
                "boxstyle": "round,pad=0.1" if large else "round,pad=0.2",
                "fc": "white",
                "ec": "none",
                "alpha": 0.6 if large else 0.85,
            },
        )
    if large:
        places: dict[tuple[int, int], list[int]] = {}
        for k, spot in enumerate(scenario.spots, 1):
            x, y, _ = spot.position
            places.setdefault((round(x / 0.05), round(y / 0.05)), []).append(k)
        for numbers in places.values():
            x, y, _ = scenario.spots[numbers[0] - 1].position
            ax.plot(x, y, "o", ms=6, mfc="#d1495b", mec="white", mew=0.8, zorder=6)
            _spot_label(
                ax, x + 0.09, y + 0.04, _number_ranges(numbers), "left", "bottom", "#8e1b2c", 6
            )
    for k, spot in enumerate(scenario.spots if not large else (), 1):
        x, y, z = spot.position
        ax.plot(x, y, "o", ms=13, mfc="#d1495b", mec="white", mew=1.5, zorder=6)
        _spot_label(ax, x, y, str(k), "center", "center", "white", 8)
    s = scenario.robot_start
    ax.plot(
        s.x, s.y, "s", ms=14, mfc="#2e8b57", mec="white", mew=1.5, zorder=6, label="robot start"
    )
    yaw = math.radians(s.yaw_deg)
    ax.add_patch(
        FancyArrow(
            s.x,
            s.y,
            0.5 * math.cos(yaw),
            0.5 * math.sin(yaw),
            width=0.04,
            head_width=0.15,
            color="#2e8b57",
            zorder=6,
        )
    )
    handles, labels = ax.get_legend_handles_labels()
    from matplotlib.lines import Line2D

    handles += [
        Line2D([], [], marker="o", ls="", mfc="#d1495b", mec="white", ms=11),
        Rectangle((0, 0), 1, 1, color=wall),
    ]
    labels += ["spot (numbered below)", "wall (gaps: doorways)"]
    pad = 3 if large else 2
    lines = [
        f"{k:>{pad}}  {sp.name}  (z {sp.position[2]:.2f} m)"
        for k, sp in enumerate(scenario.spots, 1)
    ]
    if large:
        fig.legend(
            handles,
            labels,
            loc="upper right",
            fontsize=9,
            framealpha=1.0,
            edgecolor="#888888",
            bbox_to_anchor=((0.8 + w * scale) / fig_w, (0.3 + list_h) / fig_h),
        )
        for c in range(columns):
            fig.text(
                (0.8 + c * COLUMN_IN) / fig_w,
                (0.3 + list_h) / fig_h,
                ("spots\n" if c == 0 else "\n") + "\n".join(lines[c * rows : (c + 1) * rows]),
                ha="left",
                va="top",
                fontsize=7,
                family="monospace",
            )
    else:
        spots = "\n".join(lines)
        fig.legend(
            handles,
            labels,
            loc="upper left",
            fontsize=11,
            framealpha=1.0,
            facecolor="white",
            edgecolor="#888888",
            bbox_to_anchor=(panel, 0.93),
        )
        fig.text(
            panel,
            0.66,
            "spots\n" + spots,
            ha="left",
            va="top",
            fontsize=11 if len(scenario.spots) <= 20 else 8,
            family="monospace",
            bbox={"boxstyle": "round,pad=0.5", "fc": "white", "ec": "#888888"},
        )
    output = Path(output)
    fig.savefig(output, dpi=dpi, facecolor="white")
    plt.close(fig)
    return output
