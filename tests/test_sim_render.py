"""Rendering and depth-to-point-cloud accuracy of the pybullet world (genmos.sim.world, render)."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from genmos.geometry import Pose, look_at, yaw_pitch_pose
from genmos.sim import render as rmath
from genmos.sim.scenarios import Furniture, RobotStart, Scenario
from genmos.sim.world import SimWorld

BOX_LO, BOX_HI = np.array([2.0, 1.6, 0.0]), np.array([2.4, 2.0, 0.5])


def box_scenario() -> Scenario:
    """An empty 4 m x 4 m room with one 0.4 x 0.4 x 0.5 m box and no targets or distractors."""
    return Scenario(
        name="box",
        description="one box",
        area=(0.0, 0.0, 4.0, 4.0),
        furniture=(Furniture("box", ((tuple(BOX_LO), tuple(BOX_HI)),), (0.8, 0.2, 0.2, 1.0)),),
        targets=(),
        spots=(),
        placements=({},),
        surfaces=(),
        robot_start=RobotStart(0.5, 0.5),
        search_region=((0, 0, 0), (4, 4, 1.5)),
        distractors=0,
    )


@pytest.fixture(scope="module")
def world():
    w = SimWorld(box_scenario())
    yield w
    w.close()


def box_ids(world) -> list[int]:
    return [b for b, name in world.labels.items() if name == "box"]


def distance_to_box_surface(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    outside = np.linalg.norm(np.maximum(np.maximum(lo - points, points - hi), 0.0), axis=1)
    inside = np.min(np.minimum(points - lo, hi - points), axis=1)
    return np.where(outside > 0, outside, np.maximum(inside, 0.0))


@pytest.mark.parametrize(
    "eye",
    [(1.0, 1.0, 1.0), (3.3, 2.9, 0.8), (2.2, 0.6, 0.4), (1.4, 2.6, 1.2)],
    ids=["sw", "ne", "s-low", "nw-high"],
)
def test_box_cloud_lies_on_the_box_within_1cm(world, eye):
    pose = look_at(eye, (BOX_LO + BOX_HI) / 2)
    r = world.render(pose, 320, 240, 53.0, 0.2, 8.0)
    mask = np.isin(r.segmentation, box_ids(world))
    assert mask.sum() > 1000, "the box must fill a good part of the image"
    points = rmath.backproject(r.depth, r.intrinsics, pose, mask)
    err = distance_to_box_surface(points, BOX_LO, BOX_HI)
    assert err.max() < 0.01, "every point within 1 cm of the box"
    assert err.mean() < 1e-4, "and on it, up to rendering precision (half a pixel off fails this)"
    # and it covers every face turned to the camera, edge to edge
    for axis in range(3):
        for plane, beyond in (
            (BOX_LO[axis], eye[axis] < BOX_LO[axis]),
            (BOX_HI[axis], eye[axis] > BOX_HI[axis]),
        ):
            if not beyond:
                continue
            face = points[np.abs(points[:, axis] - plane) < 0.005]
            others = [a for a in range(3) if a != axis]
            span = face[:, others].max(axis=0) - face[:, others].min(axis=0)
            assert np.all(span > (BOX_HI - BOX_LO)[others] - 0.02), (
                f"face {axis}={plane} not covered"
            )


def test_depth_is_metres_along_the_optical_axis(world):
    # looking straight at the box's west face (x = 2.0) from x = 1.0: z-depth 1.0 everywhere on it
    pose = yaw_pitch_pose((1.0, 1.8, 0.25), 0.0, 0.0)
    r = world.render(pose, 320, 240, 53.0, 0.2, 8.0)
    mask = np.isin(r.segmentation, box_ids(world))
    assert mask.sum() > 500
    assert np.allclose(r.depth[mask], 1.0, atol=2e-3)
    # nothing drawn: depth equals the far plane
    sky = r.segmentation == -1
    if sky.any():
        assert np.allclose(r.depth[sky], 8.0, rtol=1e-4)


def test_image_is_upright_and_not_mirrored(world):
    # looking north at the box from the south-west and below its top: the box is right of centre
    pose = yaw_pitch_pose((1.7, 0.5, 0.25), np.pi / 2, 0.0)
    r = world.render(pose, 320, 240, 53.0, 0.2, 8.0)
    rows, cols = np.nonzero(np.isin(r.segmentation, box_ids(world)))
    assert cols.mean() > 160, "the box (east of the camera) must be in the right half"
    floor = np.isin(r.segmentation, [b for b, n in world.labels.items() if n == "floor"])
    frows, _ = np.nonzero(floor)
    assert frows.mean() > 120, "the floor must be in the bottom half"


def test_projection_of_a_corner_matches_the_intrinsics(world):
    pose = look_at((1.0, 1.0, 1.0), (BOX_LO + BOX_HI) / 2)
    r = world.render(pose, 320, 240, 53.0, 0.2, 8.0)
    corner = BOX_LO + [0.0, 0.0, BOX_HI[2]]  # the top corner nearest the camera: in sight
    p = pose.inverse_transform(corner[None])[0]
    u, v = (r.intrinsics @ (p / p[2]))[:2]
    assert 0 <= u < 320 and 0 <= v < 240
    # the pixels around the projected corner include box pixels
    patch = r.segmentation[int(v) - 3 : int(v) + 4, int(u) - 3 : int(u) + 4]
    assert np.isin(patch, box_ids(world)).any()


def test_view_and_projection_matrices_match_pybullet():
    eye, target = (1.0, 2.0, 3.0), (2.0, 4.0, 1.0)
    ours = np.array(rmath.view_matrix(look_at(eye, target))).reshape(4, 4)
    theirs = np.array(pb.computeViewMatrix(eye, target, (0, 0, 1))).reshape(4, 4)
    assert np.allclose(ours, theirs, atol=1e-6)
    ours = np.array(rmath.projection_matrix(53.0, 4 / 3, 0.2, 8.0))
    theirs = np.array(pb.computeProjectionMatrixFOV(53.0, 4 / 3, 0.2, 8.0))
    assert np.allclose(ours, theirs, rtol=1e-6)


def test_linearize_depth_inverts_the_projection():
    near, far = 0.2, 8.0
    z = np.array([0.2, 0.5, 1.0, 3.0, 8.0])
    # OpenGL depth buffer value of eye depth z
    ndc = (far + near) / (far - near) - 2 * far * near / ((far - near) * z)
    d = (ndc + 1) / 2
    assert np.allclose(rmath.linearize_depth(d, near, far), z)


def test_intrinsics_square_pixels_and_centre():
    k = rmath.intrinsics(320, 240, 53.0)
    assert k[0, 0] == pytest.approx(k[1, 1])
    assert k[0, 2] == pytest.approx(160.0) and k[1, 2] == pytest.approx(119.0)  # TinyRenderer's
    assert k[1, 1] == pytest.approx(120 / np.tan(np.radians(26.5)))


def test_backproject_is_vectorised_and_respects_no_return():
    k = rmath.intrinsics(4, 3, 60.0)
    depth = np.array([[1.0, 0.0, 2.0, np.nan], [1.0, 1.0, 1.0, 1.0], [0.5, 0.5, 0.5, 0.5]])
    pts = rmath.backproject(depth, k, Pose([0, 0, 0]))
    assert pts.shape == (10, 3)
    assert np.allclose(np.sort(pts[:, 2]), np.sort(depth[np.isfinite(depth) & (depth > 0)]))


def test_voxel_downsample_keeps_one_mean_point_per_voxel():
    pts = np.array([[0.01, 0.01, 0.01], [0.03, 0.01, 0.01], [0.5, 0.5, 0.5], [-0.01, 0.0, 0.0]])
    out = rmath.voxel_downsample(pts, 0.1)
    assert len(out) == 3
    assert any(np.allclose(row, [0.02, 0.01, 0.01]) for row in out)


def test_world_lookup_errors_name_the_choices():
    with pytest.raises(ValueError, match="lobby"):
        SimWorld("no-such-world")
    with pytest.raises(ValueError, match="target_placement"):
        SimWorld("lobby", target_placement=99)
