"""The genmos-yolo plugin: registers the ``yolo`` detector with genmos (pluggy hooks)."""

from __future__ import annotations

from collections.abc import Callable

from genmos.plugins import hookimpl
from genmos.plugins.interfaces import Detector


def _make_yolo(params: dict) -> Detector:
    from genmos_yolo.detector import YoloDetector

    return YoloDetector(params)


@hookimpl
def genmos_detectors() -> dict[str, Callable[[dict], Detector]]:
    return {"yolo": _make_yolo}
