"""Render a labelled detection data set in the pybullet lobby (genmos.sim.SimWorld).

Each image is what the simulated robot's camera sees (320x240, vertical fov 53 deg, the sim
robot's defaults); labels are the 2D boxes of each target's visible pixels, from the
segmentation. Views are drawn around the targets (60%: 0.4-2.2 m away, camera 0.3-1.3 m high,
looking near the target), around distractors (20%) and anywhere in the room (20%), never
from inside furniture.

Train and held-out sets come from different worlds (target placements and distractor seeds),
so held-out scores measure new arrangements, not memorised ones. Seeded: same output each run.

    python plugins/yolo/scripts/render_lobby.py --out /tmp/genmos-yolo-data
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from genmos.geometry import look_at, yaw_pitch_pose
from genmos.sim.world import SimWorld

WIDTH, HEIGHT, FOV, NEAR, FAR = 320, 240, 53.0, 0.2, 10.0
MIN_PIXELS = 25  # a target with fewer visible pixels is not labelled (too small to ask for)


def _free(world: SimWorld, eye: np.ndarray, margin: float = 0.08) -> bool:
    x0, y0, x1, y1 = world.scenario.area
    if not (x0 + 0.15 <= eye[0] <= x1 - 0.15 and y0 + 0.15 <= eye[1] <= y1 - 0.15):
        return False
    lo, hi, _ = world.obstacle_arrays()
    inside = np.all((eye >= lo - margin) & (eye <= hi + margin), axis=1)
    return not bool(inside.any())


def sample_pose(world: SimWorld, rng: np.random.Generator):
    """A free camera pose: near a target (60%), near a distractor (20%: the hard negatives),
    or anywhere in the room (20%)."""
    lo, hi, names = world.obstacle_arrays()
    distractors = [(a + b) / 2 for a, b, n in zip(lo, hi, names) if n.startswith("distractor_")]
    for _ in range(200):
        u = rng.random()
        if u < 0.8 and (u < 0.6 or not distractors):
            name = world.targets[int(rng.integers(len(world.targets)))]
            c = world.target_centre(name)
        elif u < 0.8:
            c = distractors[int(rng.integers(len(distractors)))]
        else:
            c = None
        if c is not None:
            r, a = rng.uniform(0.4, 2.2), rng.uniform(-np.pi, np.pi)
            eye = np.array([c[0] + r * np.cos(a), c[1] + r * np.sin(a), rng.uniform(0.3, 1.3)])
            if not _free(world, eye):
                continue
            return look_at(eye, c + rng.normal(0, 0.12, 3))
        x0, y0, x1, y1 = world.scenario.area
        eye = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(0.3, 1.3)])
        if _free(world, eye):
            return yaw_pitch_pose(eye, rng.uniform(-np.pi, np.pi), np.radians(rng.uniform(0, 45)))
    raise RuntimeError("could not sample a free camera pose")


def render_world(world: SimWorld, n: int, rng: np.random.Generator, classes: list[str]):
    images, labels = [], []
    ids = {world.target_ids[name]: classes.index(name) for name in world.targets}
    for _ in range(n):
        r = world.render(sample_pose(world, rng), WIDTH, HEIGHT, FOV, NEAR, FAR)
        boxes = []
        for body, cls in ids.items():
            v, u = np.nonzero(r.segmentation == body)
            if len(u) >= MIN_PIXELS:
                boxes.append([cls, u.min(), v.min(), u.max() + 1, v.max() + 1])
        images.append(r.rgb)
        labels.append(np.array(boxes, np.float32).reshape(-1, 5))
    return images, labels


def build(worlds: list[tuple], per_world: int, seed: int, classes: list[str]):
    rng = np.random.default_rng(seed)
    images, labels = [], []
    for placement, wseed, distractors in worlds:
        with SimWorld(
            "lobby", target_placement=placement, seed=wseed, distractors=distractors
        ) as w:
            im, lb = render_world(w, per_world, rng, classes)
        images += im
        labels += lb
    return np.stack(images), labels


def save(path: Path, images: np.ndarray, labels: list[np.ndarray], classes: list[str]) -> None:
    counts = np.array([len(lb) for lb in labels])
    flat = np.concatenate(labels) if labels else np.zeros((0, 5), np.float32)
    np.savez(path, images=images, boxes=flat, counts=counts, classes=np.array(classes))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("/tmp/genmos-yolo-data"))
    ap.add_argument("--per-world", type=int, default=110)
    ap.add_argument("--heldout-per-world", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with SimWorld("lobby") as w:
        classes = sorted(w.targets)
    # (placement, world seed, distractors). World seed 0 (the missions' world) is in neither
    # set; held-out worlds use seeds never used for training. Many worlds with many distractors:
    # the random_urdfs shapes are what the detector must learn to reject.
    train_worlds = [(p, s, 12) for p, s in ((0, 1), (1, 2), (2, 3), (3, 4))]
    train_worlds += [("random", s, 8 + (s % 5) * 3) for s in range(11, 27)]
    held_worlds = [("random", s, d) for s, d in ((101, 12), (102, 8), (103, 15), (104, 10))]
    t0 = time.time()
    images, labels = build(train_worlds, args.per_world, args.seed, classes)
    save(args.out / "train.npz", images, labels, classes)
    held_images, held_labels = build(held_worlds, args.heldout_per_world, args.seed + 1, classes)
    save(args.out / "heldout.npz", held_images, held_labels, classes)
    n_obj = sum(len(lb) for lb in labels)
    print(
        f"classes {classes}; train {len(images)} images / {n_obj} boxes; held-out {len(held_images)} images / "
        f"{sum(len(lb) for lb in held_labels)} boxes; {time.time() - t0:.0f} s"
    )


if __name__ == "__main__":
    main()
