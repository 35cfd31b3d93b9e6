"""Third-person pictures of a simulated scene (for docs and reports).

``python -m genmos.sim.snapshot lobby picture.png [--placement 0] [--seed 0]`` renders the
scene from high above a corner of the room, looking at its centre.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from genmos.geometry import Pose, look_at
from genmos.sim import render as rmath
from genmos.sim.world import SimWorld


def overview_pose(world: SimWorld) -> Pose:
    """The camera 2.8 m above the room's south-west corner, looking at its centre."""
    x0, y0, x1, y1 = world.scenario.area
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2, 0.3])
    eye = np.array([x0 + 0.1, y0 + 0.1, 2.8])
    return look_at(eye, centre)


def overview(world: SimWorld, width: int = 640, height: int = 480, fov: float = 60.0) -> np.ndarray:
    """RGB (H, W, 3) of the whole room seen from 2.8 m above its south-west corner."""
    return world.render(overview_pose(world), width, height, fov, 0.1, 20.0).rgb


def project(points: np.ndarray, pose: Pose, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (N, 2) of world points seen by a camera at ``pose`` with intrinsics ``k``, and
    which are in front of it."""
    cam = pose.inverse_transform(np.asarray(points, float).reshape(-1, 3))
    front = cam[:, 2] > 1e-6
    z = np.where(front, cam[:, 2], 1.0)
    uv = np.stack([k[0, 0] * cam[:, 0] / z + k[0, 2], k[1, 1] * cam[:, 1] / z + k[1, 2]], 1)
    return uv, front


def final_state(
    params: dict,
    path: np.ndarray,
    found: dict[str, np.ndarray],
    truth: dict[str, np.ndarray] | None,
    out: str | Path,
    size: tuple[int, int] = (1024, 768),
    fov: float = 60.0,
    targets: tuple[str, ...] = (),
) -> None:
    """A third-person picture of a simulated run's end: the room rendered from above a corner
    (the world rebuilt from the sim robot's ``params``: same scene, seed and placement), the
    camera path, the found and the true positions of the ``targets`` drawn over it."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from genmos.sim.params import SimRobotParams, parse

    p = parse(SimRobotParams, params, "robot 'sim'")
    with SimWorld(p.world, p.target_placement, p.seed, p.distractors, p.targets) as world:
        pose = overview_pose(world)
        w, h = size
        rgb = world.render(pose, w, h, fov, 0.1, 20.0).rgb
    k = rmath.intrinsics(w, h, fov)
    fig = plt.figure(figsize=(w / 100, h / 100), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(rgb)
    ax.set_axis_off()
    path = np.asarray(path, float).reshape(-1, 3)
    if len(path):
        uv, front = project(path, pose, k)
        ax.plot(uv[front, 0], uv[front, 1], "-o", c="darkorange", mec="black", ms=5, lw=2)
        ax.plot(*uv[0], "s", c="darkorange", mec="black", ms=11)
        ax.plot(*uv[-1], "o", c="yellow", mec="black", ms=11)
    for oid, pos in found.items():
        uv, _ = project(np.asarray(pos)[None], pose, k)
        ax.plot(*uv[0], "*", c="red", mec="black", ms=24)
        ax.annotate(f"{oid} found", uv[0], xytext=(10, -12), textcoords="offset points",
                    fontsize=11, bbox={"fc": "white", "ec": "red", "alpha": 0.9})  # fmt: skip
    for oid, pos in (truth or {}).items():
        if oid not in found and oid not in targets:
            continue
        uv, _ = project(np.asarray(pos)[None], pose, k)
        ax.plot(*uv[0], "X", c="white", mec="black", ms=13, mew=1.5)
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)
    handles = [
        Line2D([], [], c="darkorange", marker="o", mec="black", label="camera path"),
        Line2D([], [], ls="none", marker="s", mfc="darkorange", mec="black", ms=10, label="start"),
        Line2D([], [], ls="none", marker="o", mfc="yellow", mec="black", ms=10, label="end"),
        Line2D([], [], ls="none", marker="*", mfc="red", mec="black", ms=15, label="found at"),
        Line2D([], [], ls="none", marker="X", mfc="white", mec="black", ms=11, label="true position"),
    ]  # fmt: skip
    ax.legend(handles=handles, loc="lower right", fontsize=11, facecolor="white", framealpha=1)
    fig.savefig(out, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m genmos.sim.snapshot", description=__doc__)
    parser.add_argument("world", help="lobby, tables or kitchen")
    parser.add_argument("output", help="PNG file to write")
    parser.add_argument("--placement", default="0", help="target placement index, or 'random'")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--size", type=int, nargs=2, default=(640, 480), metavar=("W", "H"))
    args = parser.parse_args(argv)
    import matplotlib.image

    placement = args.placement if args.placement == "random" else int(args.placement)
    with SimWorld(args.world, target_placement=placement, seed=args.seed) as world:
        rgb = overview(world, *args.size)
        Path(args.output).parent.mkdir(parents=True, exist_ok=True)
        matplotlib.image.imsave(args.output, rgb)
        where = ", ".join(f"{t} {s}" for t, s in world.placement.items())
    print(f"{args.output}: {args.world} ({where})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
