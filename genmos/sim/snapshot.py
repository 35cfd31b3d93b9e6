"""Third-person pictures of a simulated scene (for docs and reports).

``python -m genmos.sim.snapshot lobby picture.png [--placement 0] [--seed 0]`` renders the
scene from high above a corner of the room, looking at its centre.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from genmos.geometry import look_at
from genmos.sim.world import SimWorld


def overview(world: SimWorld, width: int = 640, height: int = 480, fov: float = 60.0) -> np.ndarray:
    """RGB (H, W, 3) of the whole room seen from 2.8 m above its south-west corner."""
    x0, y0, x1, y1 = world.scenario.area
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2, 0.3])
    eye = np.array([x0 + 0.1, y0 + 0.1, 2.8])
    return world.render(look_at(eye, centre), width, height, fov, 0.1, 20.0).rgb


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
