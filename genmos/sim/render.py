"""Pinhole-camera maths shared by the simulated robot and detector (no pybullet needed).

Owns the conversions between genmos' optical camera frame (+z forward, +x right, +y down) and
pybullet's OpenGL matrices, the OpenGL non-linear depth buffer to metres, the intrinsics K of a
rendered image, and the vectorised back-projection of a depth image to world points.

Pixel convention (OpenCV): pixel (u, v) is column u, row v counted from the top-left. pybullet's
TinyRenderer samples each pixel at its corner, not its centre, and flips the rows, so the
principal point of its images is ``cx = W / 2``, ``cy = H / 2 - 1`` (measured: with these, a
box's back-projected cloud lies on the box to 1e-7 m; with the textbook ``(W - 1) / 2`` it is
off by up to 5 mm at 1.5 m).
"""

from __future__ import annotations

import numpy as np

from genmos.geometry import Pose

# Optical frame (x right, y down, z forward) -> OpenGL eye frame (x right, y up, looks along -z).
_OPTICAL_TO_GL = np.diag([1.0, -1.0, -1.0])


def view_matrix(pose: Pose) -> list[float]:
    """pybullet view matrix (column-major, 16 floats) of a camera at ``pose`` (optical frame)."""
    r_gl = pose.rotation @ _OPTICAL_TO_GL  # GL eye frame -> world
    view = np.eye(4)
    view[:3, :3] = r_gl.T
    view[:3, 3] = -r_gl.T @ pose.position
    return view.T.reshape(-1).tolist()  # column-major, as OpenGL and pybullet want


def projection_matrix(fov_deg: float, aspect: float, near: float, far: float) -> list[float]:
    """gluPerspective projection (column-major): ``fov_deg`` is the *vertical* field of view."""
    f = 1.0 / np.tan(np.radians(fov_deg) / 2)
    proj = np.zeros((4, 4))
    proj[0, 0] = f / aspect
    proj[1, 1] = f
    proj[2, 2] = (far + near) / (near - far)
    proj[2, 3] = 2 * far * near / (near - far)
    proj[3, 2] = -1.0
    return proj.T.reshape(-1).tolist()


def intrinsics(width: int, height: int, fov_deg: float) -> np.ndarray:
    """K (3x3) of a TinyRenderer image ``width`` x ``height`` rendered with vertical ``fov_deg``
    and aspect width/height (square pixels; principal point as in the module docstring)."""
    fy = height / (2 * np.tan(np.radians(fov_deg) / 2))
    return np.array([[fy, 0.0, width / 2], [0.0, fy, height / 2 - 1], [0.0, 0.0, 1.0]])


def linearize_depth(buffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """OpenGL depth buffer values d in [0, 1] -> z-depth along the optical axis (m).

    ``z = far * near / (far - (far - near) * d)``; d = 1 (nothing drawn) maps to ``far``.
    """
    d = np.asarray(buffer, dtype=np.float64)
    return far * near / (far - (far - near) * d)


def backproject(
    depth: np.ndarray, k: np.ndarray, pose: Pose, mask: np.ndarray | None = None
) -> np.ndarray:
    """World points (N, 3) of the pixels with depth > 0 (and ``mask`` true, if given).

    ``depth`` is z-depth in metres (0 or nan = no return); ``pose`` is the camera's optical pose.
    """
    depth = np.asarray(depth, dtype=np.float64)
    valid = np.isfinite(depth) & (depth > 0)
    if mask is not None:
        valid &= mask
    v, u = np.nonzero(valid)
    z = depth[v, u]
    x = (u - k[0, 2]) * z / k[0, 0]
    y = (v - k[1, 2]) * z / k[1, 1]
    return pose.transform(np.stack([x, y, z], axis=1))


def voxel_downsample(points: np.ndarray, voxel: float) -> np.ndarray:
    """One point (the mean) per occupied ``voxel``-sized cube, ordered by voxel."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if voxel <= 0 or len(points) == 0:
        return points
    cells = np.floor(points / voxel).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]  # 1D keys: a fast sort
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    sums = np.stack(
        [np.bincount(inverse, weights=points[:, i], minlength=len(counts)) for i in range(3)],
        axis=1,
    )
    return sums / counts[:, None]
