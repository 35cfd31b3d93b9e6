"""Train the small lobby detector shipped with genmos-yolo and export it to ONNX.

The network is a small YOLO-style, anchor-free, single-scale detector (stride 8, about 0.17 M
parameters): a strided conv backbone, one upsampling merge, and a head that predicts, per grid
cell, the distances to the box sides and one logit per class. Cells near a box's centre are its
positives (centre sampling); the losses are focal loss on the classes and GIoU on the boxes.
The exported graph decodes its own output in the YOLOv8 layout, ``(1, 4 + classes, cells)``
with ``(cx, cy, w, h)`` in input pixels and class scores in [0, 1], so the plugin's decoder
reads it exactly like an ultralytics export.

Needs torch and onnx (training only; the plugin itself needs neither):

    pip install torch==2.13.0 onnx
    python plugins/yolo/scripts/render_lobby.py --out /tmp/genmos-yolo-data
    python plugins/yolo/scripts/train_lobby.py --data /tmp/genmos-yolo-data
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

STRIDE = 8
PACKAGE_MODELS = Path(__file__).resolve().parents[1] / "genmos_yolo" / "models"


def cbr(i: int, o: int, s: int = 1, k: int = 3) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(i, o, k, s, k // 2, bias=False), nn.BatchNorm2d(o), nn.SiLU(inplace=True)
    )


class TinyYolo(nn.Module):
    def __init__(self, num_classes: int, width: int, height: int):
        super().__init__()
        self.nc = num_classes
        self.s1 = nn.Sequential(cbr(3, 16, 2), cbr(16, 32, 2), cbr(32, 48, 2), cbr(48, 48))  # /8
        self.s2 = nn.Sequential(cbr(48, 96, 2), cbr(96, 96))  # /16: context for small objects
        self.merge = nn.Sequential(cbr(144, 48, k=1), cbr(48, 48))
        self.head = nn.Conv2d(48, 4 + num_classes, 1)
        gy, gx = torch.meshgrid(
            torch.arange(height // STRIDE), torch.arange(width // STRIDE), indexing="ij"
        )
        centres = torch.stack(
            [(gx.reshape(-1) + 0.5) * STRIDE, (gy.reshape(-1) + 0.5) * STRIDE], 1
        ).float()
        self.register_buffer("centres", centres)  # (N, 2) cell centres, input pixels
        with torch.no_grad():  # start with low class scores (focal-loss prior)
            self.head.bias[4:].fill_(-4.0)

    def raw(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """ltrb distances (B, N, 4) in pixels and class logits (B, N, nc)."""
        a = self.s1(x)
        b = F.interpolate(self.s2(a), size=a.shape[-2:], mode="nearest")
        out = self.head(self.merge(torch.cat([a, b], 1))).flatten(2).transpose(1, 2)
        ltrb = F.softplus(out[..., :4]) * STRIDE
        return ltrb, out[..., 4:]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Export graph: uint8-range RGB (B, 3, H, W) in, (B, 4 + nc, N) YOLOv8 layout out."""
        ltrb, logits = self.raw(x / 255.0)
        c = self.centres
        x1, y1 = c[:, 0] - ltrb[..., 0], c[:, 1] - ltrb[..., 1]
        x2, y2 = c[:, 0] + ltrb[..., 2], c[:, 1] + ltrb[..., 3]
        boxes = torch.stack([(x1 + x2) / 2, (y1 + y2) / 2, x2 - x1, y2 - y1], -1)
        return torch.cat([boxes, torch.sigmoid(logits)], -1).transpose(1, 2)


def grid_centres(width: int, height: int) -> np.ndarray:
    gy, gx = np.meshgrid(np.arange(height // STRIDE), np.arange(width // STRIDE), indexing="ij")
    return np.stack([(gx.reshape(-1) + 0.5) * STRIDE, (gy.reshape(-1) + 0.5) * STRIDE], 1).astype(
        np.float32
    )


def random_crop(
    img: np.ndarray, boxes: np.ndarray, size: tuple[int, int], rng: np.random.Generator
):
    """A (w, h) crop, around a labelled object 70% of the time; boxes clipped to it, and
    dropped when less than half of them stays in (the network is fully convolutional, so
    training on crops costs a quarter and inference still runs on the full image)."""
    h, w = img.shape[:2]
    cw, ch = size
    if len(boxes) and rng.random() < 0.7:
        b = boxes[int(rng.integers(len(boxes)))]
        cx, cy = rng.uniform(b[1], b[3]), rng.uniform(b[2], b[4])
        x0 = int(np.clip(cx - rng.uniform(0.15, 0.85) * cw, 0, w - cw))
        y0 = int(np.clip(cy - rng.uniform(0.15, 0.85) * ch, 0, h - ch))
    else:
        x0, y0 = int(rng.integers(0, w - cw + 1)), int(rng.integers(0, h - ch + 1))
    out = boxes.copy()
    out[:, [1, 3]] = np.clip(out[:, [1, 3]] - x0, 0, cw)
    out[:, [2, 4]] = np.clip(out[:, [2, 4]] - y0, 0, ch)
    area = lambda r: (r[:, 3] - r[:, 1]) * (r[:, 4] - r[:, 2])  # noqa: E731
    keep = area(out) >= 0.5 * np.maximum(area(boxes), 1e-6)
    return img[y0 : y0 + ch, x0 : x0 + cw], out[keep]


def assign(boxes: np.ndarray, centres: np.ndarray, nc: int, radius: float = 2.5):
    """Per-cell targets for one image: class one-hot (N, nc), box xyxy (N, 4), positive (N,)."""
    n = len(centres)
    cls_t = np.zeros((n, nc), np.float32)
    box_t = np.zeros((n, 4), np.float32)
    pos = np.zeros(n, bool)
    if len(boxes) == 0:
        return cls_t, box_t, pos
    xyxy = boxes[:, 1:5]
    bc = (xyxy[:, :2] + xyxy[:, 2:]) / 2
    cx, cy = centres[:, None, 0], centres[:, None, 1]
    inside = (cx > xyxy[:, 0]) & (cx < xyxy[:, 2]) & (cy > xyxy[:, 1]) & (cy < xyxy[:, 3])
    near = (np.abs(cx - bc[:, 0]) < radius * STRIDE) & (np.abs(cy - bc[:, 1]) < radius * STRIDE)
    cand = inside & near
    # A box too small to contain a cell centre still gets the cell its centre falls in.
    own = np.argmin((cx - bc[:, 0]) ** 2 + (cy - bc[:, 1]) ** 2, axis=0)
    cand[own, np.arange(len(boxes))] = True
    area = np.prod(xyxy[:, 2:] - xyxy[:, :2], axis=1)
    cost = np.where(cand, area[None, :], np.inf)
    best = np.argmin(cost, axis=1)
    pos = np.isfinite(cost[np.arange(n), best])
    cls_t[pos, boxes[best[pos], 0].astype(int)] = 1.0
    box_t[pos] = xyxy[best[pos]]
    return cls_t, box_t, pos


def giou_loss(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    x1, y1 = torch.max(pred[:, 0], target[:, 0]), torch.max(pred[:, 1], target[:, 1])
    x2, y2 = torch.min(pred[:, 2], target[:, 2]), torch.min(pred[:, 3], target[:, 3])
    inter = (x2 - x1).clamp(0) * (y2 - y1).clamp(0)
    ap = (pred[:, 2] - pred[:, 0]) * (pred[:, 3] - pred[:, 1])
    at = (target[:, 2] - target[:, 0]) * (target[:, 3] - target[:, 1])
    union = ap + at - inter + 1e-6
    cw = torch.max(pred[:, 2], target[:, 2]) - torch.min(pred[:, 0], target[:, 0])
    ch = torch.max(pred[:, 3], target[:, 3]) - torch.min(pred[:, 1], target[:, 1])
    hull = cw * ch + 1e-6
    return (1 - inter / union + (hull - union) / hull).mean()


def load(path: Path):
    d = np.load(path)
    counts = d["counts"]
    splits = np.split(d["boxes"], np.cumsum(counts)[:-1]) if len(counts) else []
    return d["images"], splits, [str(c) for c in d["classes"]]


def augment(img: np.ndarray, boxes: np.ndarray, rng: np.random.Generator):
    """Horizontal flip and brightness/contrast jitter (the renderer's lighting is fixed)."""
    img = img.astype(np.float32)
    boxes = boxes.copy()
    if rng.random() < 0.5:
        img = img[:, ::-1]
        w = img.shape[1]
        boxes[:, [1, 3]] = w - boxes[:, [3, 1]]
    img = (img - 128) * rng.uniform(0.75, 1.25) + 128 + rng.uniform(-25, 25)
    return np.clip(img, 0, 255), boxes


def main() -> None:
    ap = argparse.ArgumentParser(description="train the lobby detector and export ONNX")
    ap.add_argument("--data", type=Path, default=Path("/tmp/genmos-yolo-data"))
    ap.add_argument("--out", type=Path, default=PACKAGE_MODELS)
    ap.add_argument("--epochs", type=int, default=16)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--lr", type=float, default=3e-3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    images, labels, classes = load(args.data / "train.npz")
    n, h, w, _ = images.shape
    model = TinyYolo(len(classes), w, h)
    crop = (w // 2, h // 2)
    centres = grid_centres(*crop)
    centres_t = torch.from_numpy(centres)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=5e-4)
    steps = args.epochs * (n // args.batch)
    sched = torch.optim.lr_scheduler.OneCycleLR(
        opt, max_lr=args.lr, total_steps=steps, pct_start=0.1
    )
    print(
        f"{n} images {w}x{h}, classes {classes}, {sum(p.numel() for p in model.parameters())} parameters"
    )
    t0 = time.time()
    for epoch in range(args.epochs):
        model.train()
        order = rng.permutation(n)
        total = 0.0
        for b in range(n // args.batch):
            idx = order[b * args.batch : (b + 1) * args.batch]
            batch, ct, bt, pt = [], [], [], []
            for i in idx:
                img, bx = random_crop(images[i], labels[i], crop, rng)
                img, bx = augment(img, bx, rng)
                c, bb, p = assign(bx, centres, len(classes))
                batch.append(img.transpose(2, 0, 1))
                ct.append(c)
                bt.append(bb)
                pt.append(p)
            x = torch.from_numpy(np.stack(batch)) / 255.0
            cls_t, box_t, pos = (torch.from_numpy(np.stack(a)) for a in (ct, bt, pt))
            ltrb, logits = model.raw(x)
            npos = max(1, int(pos.sum()))
            focal = torchvision_free_focal(logits, cls_t).sum() / npos
            c = centres_t.expand(len(idx), -1, -1)[pos]
            lp = ltrb[pos]
            pred = torch.stack(
                [c[:, 0] - lp[:, 0], c[:, 1] - lp[:, 1], c[:, 0] + lp[:, 2], c[:, 1] + lp[:, 3]], 1
            )
            loss = focal + 2.0 * giou_loss(pred, box_t[pos]) if pos.any() else focal
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            total += loss.item()
        print(
            f"epoch {epoch + 1}/{args.epochs} loss {total / max(1, n // args.batch):.3f} ({time.time() - t0:.0f} s)",
            flush=True,
        )
    model.train(False)  # inference mode (torch's Module.eval)
    args.out.mkdir(parents=True, exist_ok=True)
    onnx_path = args.out / "lobby_yolo.onnx"
    dummy = torch.zeros(1, 3, h, w)
    torch.onnx.export(
        model,
        (dummy,),
        str(onnx_path),
        dynamo=False,
        input_names=["images"],
        output_names=["output0"],
        opset_version=17,
    )
    meta = {
        "classes": classes,
        "input": [w, h],
        "layout": "yolov8",
        "input_scale": 255.0,
        "trained_on": "pybullet lobby renders (plugins/yolo/scripts/render_lobby.py)",
        "epochs": args.epochs,
        "seed": args.seed,
        "train_images": int(n),
        "train_seconds": round(time.time() - t0),
    }
    (args.out / "lobby_yolo.json").write_text(json.dumps(meta, indent=2) + "\n")
    print(f"wrote {onnx_path} ({onnx_path.stat().st_size / 1e6:.2f} MB)")


def torchvision_free_focal(
    logits: torch.Tensor, target: torch.Tensor, alpha: float = 0.25, gamma: float = 2.0
) -> torch.Tensor:
    """Sigmoid focal loss (Lin et al. 2017), element-wise."""
    p = torch.sigmoid(logits)
    ce = F.binary_cross_entropy_with_logits(logits, target, reduction="none")
    p_t = p * target + (1 - p) * (1 - target)
    a_t = alpha * target + (1 - alpha) * (1 - target)
    return a_t * ce * (1 - p_t) ** gamma


if __name__ == "__main__":
    main()
