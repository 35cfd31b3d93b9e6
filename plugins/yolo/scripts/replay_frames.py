"""Replay a sim mission's frames through the YOLO detector and the sim's segmentation: where
was the target in view, within the depth range or beyond it, and what did YOLO make of it.

Reads a run's ``steps.jsonl`` (``genmos run ... --report DIR``), rebuilds the sim world of the
mission (``robot.params``), renders every logged camera pose, and prints one line per frame that
shows the target: its distance, its pixels (all, and those with depth), YOLO's 2D scores, and
whether the plugin made 3D boxes of them (``lifted``) or beyond-depth rays (``beyond``). It
tells a detector that misses from a search that looks elsewhere.

    python plugins/yolo/scripts/replay_frames.py reports/lobby-yolo/steps.jsonl \\
        --mission plugins/yolo/missions/lobby_yolo.yaml --target cat
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import yaml
from genmos_yolo.detector import YoloDetector

from genmos.geometry import Pose
from genmos.sim.robot import SimRobotDriver


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("steps", type=Path, help="a run's steps.jsonl")
    ap.add_argument("--mission", type=Path, required=True, help="the mission it ran")
    ap.add_argument("--target", default="cat")
    args = ap.parse_args(argv)
    mission = yaml.safe_load(args.mission.read_text())
    driver = SimRobotDriver(mission["robot"]["params"])
    driver.connect()
    detector = YoloDetector(mission["detector"].get("params", {}))
    detector.setup()
    truth = np.array(driver.ground_truth()[args.target])
    try:
        for line in args.steps.read_text().splitlines():
            record = json.loads(line)
            cam = record.get("camera")
            if not cam:
                continue
            driver._pose = Pose(np.array(cam["position"]), np.array(cam["quaternion"]))
            frame = driver.capture()
            seg, labels = frame.extras["segmentation"], frame.extras["segment_labels"]
            mask = np.isin(seg, [b for b, name in labels.items() if name == args.target])
            scores = [
                round(b.score, 2)
                for b in detector.detect_2d(frame.rgb)
                if detector.classes[b.cls] == args.target
            ]
            dets = [d for d in detector.detect(frame) if d.object_id == args.target]
            if not (mask.any() or scores):
                continue
            print(
                f"step {record['step']:3d} ({record['level']}) "
                f"distance {np.linalg.norm(truth - frame.pose.position):.2f} m, "
                f"{int(mask.sum())} px ({int((mask & (frame.depth > 0)).sum())} with depth), "
                f"yolo 2D {scores}, lifted {sum(not d.beyond_depth for d in dets)}, "
                f"beyond {sum(d.beyond_depth for d in dets)} pieces"
            )
    finally:
        driver.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
