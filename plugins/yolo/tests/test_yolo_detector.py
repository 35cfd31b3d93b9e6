"""genmos-yolo: decoding, NMS, letterboxing, 2D->3D lifting, and the shipped lobby model."""

from __future__ import annotations

import importlib.metadata

import numpy as np
import pytest
from genmos_yolo.detector import DEFAULT_MODEL, Box2D, YoloDetector, decode, letterbox, nms
from genmos_yolo.lift import LiftParams, foreground_mask, lift_box, ray_boxes

from genmos.geometry import Pose, look_at
from genmos.plugins.interfaces import CameraFrame

K = np.array([[200.0, 0, 160], [0, 200.0, 120], [0, 0, 1]])


def scene_depth(obj_depth=1.0, bg_depth=3.0, box=(140, 100, 180, 140), stray=0):
    """Depth image: a wall at ``bg_depth`` and an object square at ``obj_depth`` inside ``box``
    (pixels, x1 y1 x2 y2); ``stray`` near pixels (a table edge) at 0.5 m."""
    depth = np.full((240, 320), bg_depth, np.float32)
    x1, y1, x2, y2 = box
    depth[y1:y2, x1:x2] = obj_depth
    depth[y1 - 15 : y1, x1 : x1 + stray] = 0.5
    return depth


def test_foreground_is_the_nearest_big_layer():
    d = np.concatenate(
        [np.full(30, 0.5), np.full(400, 1.0) + np.linspace(0, 0.05, 400), np.full(600, 3.0)]
    )
    mask = foreground_mask(d, gap=0.06, min_fraction=0.2)
    assert mask.sum() == 400 and np.all(d[mask] >= 1.0) and np.all(d[mask] <= 1.06)


def test_lift_ignores_background_inside_the_2d_box():
    cam = Pose([0, 0, 0])  # optical frame = world
    depth = scene_depth(stray=40)
    # The 2D box is loose: it spans 20 px of wall on every side and the stray edge above.
    box = lift_box(depth, K, cam, (120, 80, 200, 160), LiftParams(shrink=0.1, pad=0.0, trim=0.0))
    assert box is not None
    # Object square: u 140..179 -> x (u-160)/200 at z=1: [-0.1, 0.095]; same for y.
    np.testing.assert_allclose(box.min, [-0.1, -0.1, 1.0], atol=1e-3)
    np.testing.assert_allclose(box.max, [0.095, 0.095, 1.0], atol=1e-3)


def test_lift_in_world_coordinates_and_without_depth():
    cam = look_at([0, 0, 1.0], [1.0, 0, 1.0])  # looking along +x
    depth = scene_depth()
    box = lift_box(depth, K, cam, (140, 100, 180, 140), LiftParams(pad=0.0, trim=0.0))
    assert box.center[0] == pytest.approx(1.0, abs=2e-3)  # 1 m ahead
    assert abs(box.center[1]) < 0.05 and abs(box.center[2] - 1.0) < 0.05
    empty = np.zeros_like(depth)
    assert lift_box(empty, K, cam, (140, 100, 180, 140)) is None
    assert lift_box(depth, K, cam, (400, 300, 420, 310)) is None  # outside the image


def test_decode_yolov8_and_yolov5_layouts_with_nms():
    # Two overlapping boxes of class 1 and one of class 0; YOLOv8 layout (1, 4 + nc, N).
    cells = np.array(
        [
            [50, 50, 20, 20, 0.1, 0.9],
            [52, 51, 20, 20, 0.1, 0.8],
            [150, 100, 30, 10, 0.7, 0.2],
            [10, 10, 5, 5, 0.05, 0.1],
        ],
        np.float32,
    )
    out = decode(cells.T[None], 2, 0.4, 0.5, 10)
    assert [(b.cls, round(b.score, 2)) for b in out] == [(1, 0.9), (0, 0.7)]
    np.testing.assert_allclose(out[0].xyxy, [40, 40, 60, 60])
    v5 = np.concatenate([cells[:, :4], np.ones((4, 1), np.float32), cells[:, 4:]], 1)[None]
    assert [b.cls for b in decode(v5, 2, 0.4, 0.5, 10)] == [1, 0]
    with pytest.raises(ValueError, match="does not fit 3 classes"):
        decode(cells.T[None], 3, 0.4, 0.5, 10)


def test_nms_keeps_separate_boxes():
    boxes = np.array([[0, 0, 10, 10], [1, 1, 11, 11], [20, 20, 30, 30]], float)
    assert nms(boxes, np.array([0.9, 0.8, 0.7]), 0.5).tolist() == [0, 2]


def test_letterbox_maps_back():
    img = np.zeros((100, 200, 3), np.uint8)
    out, s, (px, py) = letterbox(img, (320, 240))
    assert out.shape == (240, 320, 3) and s == pytest.approx(1.6) and (px, py) == (0.0, 40.0)


def test_bad_params_name_the_field(tmp_path):
    with pytest.raises(ValueError, match=r"params\.score_threshold"):
        YoloDetector({"score_threshold": 2})
    with pytest.raises(ValueError, match="does not exist"):
        YoloDetector({"model": str(tmp_path / "none.onnx")})
    with pytest.raises(ValueError, match=r"params\.lift\.shrink"):
        YoloDetector({"lift": {"shrink": 0.7}})


@pytest.mark.skipif(not DEFAULT_MODEL.is_file(), reason="the lobby model is not built")
def test_registered_in_the_genmos_entry_point_group():
    eps = {ep.name: ep for ep in importlib.metadata.entry_points(group="genmos")}
    assert eps["yolo"].value == "genmos_yolo.plugin"
    assert isinstance(eps["yolo"].load().genmos_detectors()["yolo"]({}), YoloDetector)


@pytest.mark.skipif(not DEFAULT_MODEL.is_file(), reason="the lobby model is not built")
def test_shipped_model_finds_the_cat_in_a_lobby_render():
    from genmos.sim.world import SimWorld

    with SimWorld("lobby", target_placement=0, seed=7) as world:
        box = world.target_box("cat")
        eye = box.center + np.array([0.0, -0.9, 0.35])
        pose = look_at(eye, box.center)
        r = world.render(pose, 320, 240, 53.0, 0.2, 10.0)
    depth = np.where(r.depth <= 1.5, r.depth, 0.0).astype(np.float32)  # the sim camera's range
    det = YoloDetector({"objects": ["cat", "mug", "duck"]})
    found = [
        d for d in det.detect(CameraFrame(r.rgb, depth, r.intrinsics, pose)) if d.object_id == "cat"
    ]
    assert found, "the cat is in plain view 1 m away"
    cat = found[0].box
    assert np.linalg.norm(cat.center - box.center) < 0.12
    assert np.all(cat.min <= box.max + 0.05) and np.all(
        cat.max >= box.min - 0.05
    )  # overlaps the truth


def projected_box(cam: Pose, centre, size) -> tuple[float, float, float, float]:
    """The 2D box (pixels) of a box-shaped object's eight corners seen from ``cam``."""
    corners = np.array(centre) + (np.indices((2, 2, 2)).reshape(3, -1).T - 0.5) * size
    local = (corners - cam.position) @ cam.rotation  # optical frame: z ahead
    u = K[0, 0] * local[:, 0] / local[:, 2] + K[0, 2]
    v = K[1, 1] * local[:, 1] / local[:, 2] + K[1, 2]
    return u.min(), v.min(), u.max(), v.max()


@pytest.mark.parametrize("distance, yaw", [(1.8, 0.0), (2.6, 0.4), (4.0, -0.7)])
def test_ray_boxes_cover_the_object_along_its_rays(distance, yaw):
    size = np.array([0.2, 0.2, 0.15])
    cam = look_at([0.3, -0.2, 1.1], [0.3 + np.cos(yaw), -0.2 + np.sin(yaw), 0.9])
    centre = cam.position + distance * cam.rotation[:, 2] + cam.rotation[:, 0] * 0.1
    boxes = ray_boxes(K, cam, projected_box(cam, centre, size), size)
    assert boxes
    inside = [np.all(b.min <= centre) and np.all(centre <= b.max) for b in boxes]
    assert any(inside), "the object's centre lies in one of the pieces"
    # every piece is a stretch of the rays: its centre projects into the 2D box, ahead
    x1, y1, x2, y2 = projected_box(cam, centre, size)
    for b in boxes:
        local = (b.center - cam.position) @ cam.rotation
        u = K[0, 0] * local[0] / local[2] + K[0, 2]
        v = K[1, 1] * local[1] / local[2] + K[1, 2]
        assert local[2] > 0 and x1 - 1 <= u <= x2 + 1 and y1 - 1 <= v <= y2 + 1
    # pieces are at most about one object long along the ray, and they follow one another
    depths = sorted(float((b.center - cam.position) @ cam.rotation[:, 2]) for b in boxes)
    assert np.all(np.diff(depths) <= size.max() + 1e-9)
    assert ray_boxes(K, cam, (10, 10, 10, 10), size) == []  # an empty 2D box


def test_a_hit_without_depth_is_beyond_depth_evidence_only_with_a_size(monkeypatch):
    cam = look_at([0, 0, 1.0], [1.0, 0, 1.0])
    hit = Box2D(np.array([150.0, 110.0, 170.0, 126.0]), 0.7, 0)
    no_depth = np.zeros((240, 320), np.float32)  # everything beyond the depth range
    frame = CameraFrame(np.zeros((240, 320, 3), np.uint8), no_depth, K, cam)
    plain = YoloDetector({"classes": ["cat"]})
    sized = YoloDetector({"classes": ["cat"], "object_sizes": {"cat": [0.2, 0.2, 0.15]}})
    for det in (plain, sized):
        monkeypatch.setattr(det, "detect_2d", lambda rgb: [hit])
    assert plain.detect(frame) == []  # a 2D-only hit says nothing without the object's size
    far = sized.detect(frame)
    assert far and all(d.beyond_depth and d.object_id == "cat" and d.score == 0.7 for d in far)
    # 20 px wide at f = 200 px: a side of 0.15 m to a diagonal of 0.32 m is 1.5 m to 3.2 m
    lo = 200 * 0.15 / 20
    hi = 200 * float(np.linalg.norm([0.2, 0.2, 0.15])) / 20
    assert min(d.box.min[0] for d in far) == pytest.approx(lo, abs=1e-3)
    assert max(d.box.max[0] for d in far) == pytest.approx(hi, abs=1e-3)
    near = CameraFrame(frame.rgb, scene_depth(obj_depth=1.0, box=(150, 110, 170, 126)), K, cam)
    assert [d.beyond_depth for d in sized.detect(near)] == [False]  # depth there: lifted
    with pytest.raises(ValueError, match=r"object_sizes"):
        YoloDetector({"classes": ["cat"], "object_sizes": {"cat": [0.2, -1, 0.1]}})
