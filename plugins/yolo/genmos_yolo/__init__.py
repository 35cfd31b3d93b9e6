"""genmos-yolo: a YOLO detector (ONNX via onnxruntime) whose 2D boxes become 3D boxes with depth.

Ships a small model trained on pybullet lobby renders (``genmos_yolo/models``); the scripts that
rendered its data and trained it are in ``plugins/yolo/scripts``.
"""

__version__ = "0.1.0"
