"""Precision and recall of the shipped lobby model on held-out renders, through the plugin.

Runs :class:`genmos_yolo.detector.YoloDetector` (onnxruntime) on ``heldout.npz`` from
``render_lobby.py`` (worlds never used for training). A detection is a true positive when it
matches, one to one and best score first, an unmatched labelled box of its class with IoU >= 0.5.

    python plugins/yolo/scripts/eval_lobby.py --data /tmp/genmos-yolo-data
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from genmos_yolo.detector import YoloDetector


def iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of one xyxy box ``a`` with each of ``b`` (M, 4)."""
    x1, y1 = np.maximum(a[0], b[:, 0]), np.maximum(a[1], b[:, 1])
    x2, y2 = np.minimum(a[2], b[:, 2]), np.minimum(a[3], b[:, 3])
    inter = np.clip(x2 - x1, 0, None) * np.clip(y2 - y1, 0, None)
    area = lambda r: (r[..., 2] - r[..., 0]) * (r[..., 3] - r[..., 1])  # noqa: E731
    return inter / (area(a) + area(b) - inter + 1e-9)


def evaluate(
    detector: YoloDetector,
    images: np.ndarray,
    labels: list[np.ndarray],
    classes: list[str],
    iou_min: float = 0.5,
) -> dict:
    tp = np.zeros(len(classes), int)
    fp = np.zeros(len(classes), int)
    n_gt = np.zeros(len(classes), int)
    for img, gt in zip(images, labels):
        for c in gt[:, 0].astype(int):
            n_gt[c] += 1
        used = np.zeros(len(gt), bool)
        for det in detector.detect_2d(img):  # best score first
            cand = (gt[:, 0].astype(int) == det.cls) & ~used
            if cand.any():
                ious = np.where(cand, iou(det.xyxy, gt[:, 1:5]), 0.0)
                j = int(np.argmax(ious))
                if ious[j] >= iou_min:
                    used[j] = True
                    tp[det.cls] += 1
                    continue
            fp[det.cls] += 1
    per_class = {
        name: {
            "precision": float(tp[i] / max(1, tp[i] + fp[i])),
            "recall": float(tp[i] / max(1, n_gt[i])),
            "labelled": int(n_gt[i]),
        }
        for i, name in enumerate(classes)
    }
    return {
        "precision": float(tp.sum() / max(1, tp.sum() + fp.sum())),
        "recall": float(tp.sum() / max(1, n_gt.sum())),
        "images": int(len(images)),
        "labelled_boxes": int(n_gt.sum()),
        "iou": iou_min,
        "score_threshold": detector.params.score_threshold,
        "per_class": per_class,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=Path("/tmp/genmos-yolo-data"))
    ap.add_argument("--model", default=None)
    ap.add_argument("--score", type=float, default=0.4)
    ap.add_argument("--write", action="store_true", help="record the result in the model's .json")
    args = ap.parse_args()
    d = np.load(args.data / "heldout.npz")
    labels = np.split(d["boxes"], np.cumsum(d["counts"])[:-1])
    detector = YoloDetector({"model": args.model, "score_threshold": args.score})
    result = evaluate(detector, d["images"], labels, list(detector.classes))
    print(json.dumps(result, indent=2))
    if args.write:
        meta_path = detector.model_path.with_suffix(".json")
        meta = json.loads(meta_path.read_text())
        meta["heldout"] = result
        meta_path.write_text(json.dumps(meta, indent=2) + "\n")


if __name__ == "__main__":
    main()
