"""YoloDetector: a YOLO image detector whose 2D boxes become 3D world boxes through depth.

What it owns: loading the model (an ONNX file through onnxruntime; ultralytics ``.pt`` weights
when the ``ultralytics`` package is installed), letterboxing a frame to the model's input,
decoding the output (YOLOv8 layout ``(1, 4 + classes, N)`` or YOLOv5 layout
``(1, N, 5 + classes)``), per-class non-maximum suppression, and lifting each 2D box to 3D
with :func:`genmos_yolo.lift.lift_box`.

Without a ``model`` parameter it loads the small lobby model shipped in
``genmos_yolo/models`` (trained on pybullet lobby renders), so ``detector: {plugin: yolo}``
works in the lobby mission without downloading anything.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, ValidationError

from genmos.plugins.interfaces import CameraFrame, Detector
from genmos.types import Detection
from genmos_yolo.lift import LiftParams, has_depth, lift_box, ray_boxes

MODELS = Path(__file__).resolve().parent / "models"
DEFAULT_MODEL = MODELS / "lobby_yolo.onnx"


class YoloParams(BaseModel):
    """``detector: {plugin: yolo, params: {...}}``."""

    model_config = ConfigDict(extra="forbid")
    model: str | None = Field(
        None,
        description="path to an .onnx (or ultralytics .pt) model; default: the shipped lobby model",
    )
    classes: list[str] | None = Field(
        None, description="class names in model order; default: the model's .json beside it"
    )
    labels: dict[str, str] = Field(
        default_factory=dict, description="model class -> genmos object_id (default: same name)"
    )
    objects: list[str] | None = Field(
        None, description="report only these object_ids (default: all)"
    )
    score_threshold: float = Field(0.4, gt=0, lt=1)
    nms_iou: float = Field(0.5, gt=0, le=1)
    max_detections: int = Field(20, ge=1)
    label_only: bool = Field(False, description="report labels without 3D boxes")
    lift: LiftParams = Field(default_factory=LiftParams)
    object_sizes: dict[str, tuple[PositiveFloat, PositiveFloat, PositiveFloat]] = Field(
        default_factory=dict,
        description="object_id -> its size (m): a 2D hit of it with no depth in its box (beyond "
        "the depth camera's range) becomes a beyond-depth detection along the box's rays at the "
        "distances this size allows (genmos_yolo.lift.ray_boxes); without a size it is dropped",
    )
    threads: int = Field(1, ge=1, le=8, description="onnxruntime intra-op threads")


def parse_params(raw: dict | None) -> YoloParams:
    try:
        return YoloParams.model_validate(raw or {})
    except ValidationError as exc:
        lines = [
            f"detector.params.{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in exc.errors()
        ]
        raise ValueError("detector 'yolo' params are invalid:\n  " + "\n  ".join(lines)) from None


@dataclass(frozen=True)
class Box2D:
    """A detection in image pixels: x1, y1, x2, y2, score and class index."""

    xyxy: np.ndarray
    score: float
    cls: int


def letterbox(
    rgb: np.ndarray, size: tuple[int, int]
) -> tuple[np.ndarray, float, tuple[float, float]]:
    """Resize keeping the aspect ratio and pad to ``size`` (w, h); returns the image (float32,
    HWC, 0..255), the scale and the (x, y) padding, to map boxes back."""
    h, w = rgb.shape[:2]
    tw, th = size
    if (w, h) == (tw, th):
        return rgb.astype(np.float32), 1.0, (0.0, 0.0)
    from PIL import Image

    s = min(tw / w, th / h)
    nw, nh = max(1, round(w * s)), max(1, round(h * s))
    resized = np.asarray(
        Image.fromarray(np.ascontiguousarray(rgb)).resize((nw, nh), Image.BILINEAR), np.float32
    )
    out = np.full((th, tw, 3), 114.0, np.float32)
    px, py = (tw - nw) // 2, (th - nh) // 2
    out[py : py + nh, px : px + nw] = resized
    return out, s, (float(px), float(py))


def nms(boxes: np.ndarray, scores: np.ndarray, iou: float) -> np.ndarray:
    """Indices kept by greedy non-maximum suppression, best first."""
    order = np.argsort(-scores)
    keep = []
    while order.size:
        i = order[0]
        keep.append(i)
        rest = order[1:]
        xx1 = np.maximum(boxes[i, 0], boxes[rest, 0])
        yy1 = np.maximum(boxes[i, 1], boxes[rest, 1])
        xx2 = np.minimum(boxes[i, 2], boxes[rest, 2])
        yy2 = np.minimum(boxes[i, 3], boxes[rest, 3])
        inter = np.clip(xx2 - xx1, 0, None) * np.clip(yy2 - yy1, 0, None)
        area = lambda b: (b[..., 2] - b[..., 0]) * (b[..., 3] - b[..., 1])  # noqa: E731
        ious = inter / (area(boxes[i]) + area(boxes[rest]) - inter + 1e-9)
        order = rest[ious <= iou]
    return np.array(keep, dtype=np.int64)


def decode(
    output: np.ndarray, num_classes: int, score_threshold: float, nms_iou: float, max_det: int
) -> list[Box2D]:
    """Boxes in model-input pixels from a YOLOv8 ``(1, 4+nc, N)`` or YOLOv5 ``(1, N, 5+nc)`` output."""
    out = np.asarray(output, np.float32)
    if out.ndim == 3:
        out = out[0]
    if out.shape[0] == 4 + num_classes and out.shape[1] != 4 + num_classes:
        pred = out.T  # YOLOv8: rows are cells
        boxes, scores = pred[:, :4], pred[:, 4:]
    elif out.shape[1] == 5 + num_classes:
        boxes, scores = out[:, :4], out[:, 5:] * out[:, 4:5]  # YOLOv5: objectness x class
    elif out.shape[1] == 4 + num_classes:
        boxes, scores = out[:, :4], out[:, 4:]
    else:
        raise ValueError(
            f"detector 'yolo': model output {output.shape} does not fit {num_classes} classes (YOLOv8 or YOLOv5 layout)"
        )
    cls = np.argmax(scores, axis=1)
    best = scores[np.arange(len(cls)), cls]
    keep = best >= score_threshold
    boxes, best, cls = boxes[keep], best[keep], cls[keep]
    xyxy = np.concatenate(
        [boxes[:, :2] - boxes[:, 2:] / 2, boxes[:, :2] + boxes[:, 2:] / 2], axis=1
    )
    result: list[Box2D] = []
    for c in np.unique(cls):
        idx = np.nonzero(cls == c)[0]
        for k in nms(xyxy[idx], best[idx], nms_iou):
            result.append(Box2D(xyxy[idx[k]], float(best[idx[k]]), int(c)))
    result.sort(key=lambda b: -b.score)
    return result[:max_det]


class YoloDetector(Detector):
    """``YoloDetector(params)``; see :class:`YoloParams`. Call :meth:`setup` before detecting
    (the runner does); :meth:`detect` calls it on first use otherwise."""

    def __init__(self, params: dict[str, Any] | YoloParams | None = None):
        self.params = params if isinstance(params, YoloParams) else parse_params(params)
        path = Path(self.params.model).expanduser() if self.params.model else DEFAULT_MODEL
        if not path.is_file():
            raise ValueError(
                f"detector 'yolo': params.model {str(path)!r} does not exist; give the path of an .onnx or .pt file"
            )
        self.model_path = path
        self.classes = self.params.classes or self._classes_from_json(path)
        self._session = None
        self._ultra = None
        self._input_size: tuple[int, int] | None = None

    @staticmethod
    def _classes_from_json(path: Path) -> list[str]:
        meta = path.with_suffix(".json")
        if meta.is_file():
            return list(json.loads(meta.read_text())["classes"])
        if path.suffix == ".pt":
            return []  # ultralytics weights carry their names
        raise ValueError(
            f"detector 'yolo': no class names for {path.name}; set params.classes or put {meta.name} beside it"
        )

    def setup(self) -> None:
        if self._session is not None or self._ultra is not None:
            return
        if self.model_path.suffix == ".pt":
            try:
                from ultralytics import YOLO  # optional
            except ImportError:
                raise ValueError(
                    "detector 'yolo': .pt weights need the ultralytics package; install it or export the model to ONNX"
                ) from None
            self._ultra = YOLO(str(self.model_path))
            if not self.classes:
                self.classes = [self._ultra.names[i] for i in sorted(self._ultra.names)]
            return
        import onnxruntime as ort

        opts = ort.SessionOptions()
        opts.intra_op_num_threads = self.params.threads
        opts.inter_op_num_threads = 1
        self._session = ort.InferenceSession(
            str(self.model_path), opts, providers=["CPUExecutionProvider"]
        )
        shape = self._session.get_inputs()[0].shape  # (1, 3, H, W)
        if not all(isinstance(v, int) for v in shape[2:]):
            raise ValueError(
                f"detector 'yolo': the model's input {shape} must have a fixed H and W"
            )
        self._input_size = (int(shape[3]), int(shape[2]))

    def detect_2d(self, rgb: np.ndarray) -> list[Box2D]:
        """2D detections in ``rgb``'s pixels."""
        self.setup()
        p = self.params
        if self._ultra is not None:
            res = self._ultra.predict(
                rgb[..., ::-1], conf=p.score_threshold, iou=p.nms_iou, verbose=False
            )[0]
            b = res.boxes
            return [
                Box2D(np.asarray(x, np.float32), float(s), int(c))
                for x, s, c in zip(b.xyxy.cpu().numpy(), b.conf.cpu().numpy(), b.cls.cpu().numpy())
            ]
        img, scale, (px, py) = letterbox(rgb, self._input_size)
        out = self._session.run(
            None, {self._session.get_inputs()[0].name: img.transpose(2, 0, 1)[None]}
        )[0]
        boxes = decode(out, len(self.classes), p.score_threshold, p.nms_iou, p.max_detections)
        h, w = rgb.shape[:2]
        result = []
        for b in boxes:
            xyxy = (b.xyxy - np.array([px, py, px, py], np.float32)) / scale
            xyxy = np.clip(xyxy, 0, [w, h, w, h])
            result.append(Box2D(xyxy, b.score, b.cls))
        return result

    def detect(self, frame: CameraFrame) -> list[Detection]:
        if frame.rgb is None:
            raise ValueError("detector 'yolo': the frame has no RGB image")
        p = self.params
        detections = []
        for b in self.detect_2d(frame.rgb):
            name = self.classes[b.cls] if b.cls < len(self.classes) else str(b.cls)
            oid = p.labels.get(name, name)
            if p.objects is not None and oid not in p.objects:
                continue
            if p.label_only:
                detections.append(Detection(oid, None, b.score))
                continue
            if frame.depth is None:
                raise ValueError(
                    "detector 'yolo': 3D boxes need the frame's depth image (or set label_only: true)"
                )
            box = lift_box(frame.depth, frame.intrinsics, frame.pose, b.xyxy, p.lift)
            if box is not None:
                detections.append(Detection(oid, box, b.score))
            elif oid in p.object_sizes and not has_depth(frame.depth, b.xyxy, p.lift):
                # seen beyond the depth range: where its size says it can be along the rays
                for piece in ray_boxes(
                    frame.intrinsics, frame.pose, b.xyxy, p.object_sizes[oid], p.lift.shrink
                ):
                    detections.append(Detection(oid, piece, b.score, beyond_depth=True))
            # else: depth in the box but no object layer, or no size: a 2D hit says nothing
        return detections
