"""FrustumCamera: a pinhole camera's viewing frustum, and the volume it sees from a pose.

``FrustumCamera(fov, aspect, near, far)``: ``fov`` is the *vertical* field of view in degrees
(as in gluPerspective), ``aspect`` is width / height, ``near``/``far`` bound the depth (m).
The camera looks along +z of its optical frame (see :mod:`genmos.geometry`).

:meth:`FrustumCamera.visible_volume` returns a :class:`VisibleVolume`: the voxels at a chosen
level whose centres are in the frustum and in line of sight (occluded voxels are left out, i.e.
UNKNOWN). One volume per camera frame is shared by the belief updates of all targets. With
``fractional=True`` each voxel is judged by the share of its sub-rays that are clear, kept in
:attr:`VisibleVolume.fraction`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from genmos.geometry import Pose
from genmos.local3d import morton
from genmos.local3d.grid import BoxGrid, VoxelGrid
from genmos.local3d.visibility import frustum_boxes, frustum_mask, frustum_share, lines_clear


@dataclass(frozen=True)
class FrustumCamera:
    """Viewing frustum: vertical ``fov`` (deg), ``aspect`` = width/height, ``near``/``far`` (m)."""

    fov: float = 60.0
    aspect: float = 1.0
    near: float = 0.2
    far: float = 2.0

    def __post_init__(self):
        if not 0 < self.fov < 180:
            raise ValueError(f"fov: expected degrees in (0, 180), got {self.fov}")
        if not self.aspect > 0:
            raise ValueError(f"aspect: expected width/height > 0, got {self.aspect}")
        if not 0 <= self.near < self.far:
            raise ValueError(
                f"near/far: expected 0 <= near < far (m), got near={self.near}, far={self.far}"
            )

    @property
    def tan_v(self) -> float:
        return float(np.tan(np.radians(self.fov) / 2))

    @property
    def tan_h(self) -> float:
        return self.aspect * self.tan_v

    def corners(self, pose: Pose) -> np.ndarray:
        """The 8 world corners of the frustum (near plane first)."""
        local = []
        for depth in (self.near, self.far):
            for sx in (-1, 1):
                for sy in (-1, 1):
                    local.append([sx * depth * self.tan_h, sy * depth * self.tan_v, depth])
        return pose.transform(np.array(local))

    def in_frustum(self, pose: Pose, points: np.ndarray) -> np.ndarray:
        """Whether world points (N, 3) lie inside the frustum."""
        p = pose.inverse_transform(np.asarray(points, dtype=np.float64).reshape(-1, 3))
        z = p[:, 2]
        return (
            (z >= self.near)
            & (z <= self.far)
            & (np.abs(p[:, 0]) <= z * self.tan_h)
            & (np.abs(p[:, 1]) <= z * self.tan_v)
        )

    def sees(
        self,
        pose: Pose,
        grid: VoxelGrid,
        occupancy,
        points: np.ndarray,
        level: int = 0,
        surface: bool = False,
    ) -> np.ndarray:
        """Whether each world point (N, 3) is seen: its voxel's centre in the frustum and in
        line of sight (the same test as :meth:`visible_volume`, for a few points only)."""
        coords, inside = grid.to_voxel(points, level)
        centers = grid.center(coords, level)
        ok = inside & self.in_frustum(pose, centers)
        if ok.any() and occupancy is not None:
            occ = occupancy if isinstance(occupancy, np.ndarray) else occupancy.dense(level)
            ok[ok] = lines_clear(
                np.ascontiguousarray(occ, dtype=np.bool_),
                grid.lo,
                grid.voxel_size(level),
                pose.position,
                np.ascontiguousarray(coords[ok]),
                surface,
            )
        return ok

    def visible_volume(
        self,
        pose: Pose,
        grid: BoxGrid,
        occupancy=None,
        level: int = 0,
        occlusion: bool = True,
        surface: bool = False,
        fractional: bool = False,
    ) -> VisibleVolume:
        """Voxels at ``level`` in the frustum and in line of sight from ``pose``.

        Args:
            pose: camera pose (optical frame) in the world.
            grid: where the voxels sit: an octree's :class:`VoxelGrid`, or any box of voxels
                (:class:`~genmos.local3d.grid.BoxGrid`: origin, resolution, shape).
            occupancy: an :class:`~genmos.local3d.occupancy.OccupancyOctree` (or a dense bool
                array at ``level`` from the grid's origin: the grid's shape, or taller, since
                what stands over the box occludes lines of sight into it too); ``None`` means
                nothing occludes.
            level: resolution level of the returned voxels (0 = ground).
            occlusion: set False to ignore occupancy (the reference's planning model did).
            surface: also see occupied voxels hidden only by occupied voxels touching them (a
                surface at a grazing angle; see :func:`genmos.local3d.visibility._clear`);
                the result's ``grazing`` then marks the voxels seen only that way.
            fractional: judge each voxel by the share of its sub-rays that are clear
                (:func:`~genmos.local3d.visibility.frustum_share`) instead of the one line to
                its centre: the result holds every voxel with a clear sub-ray, and its
                ``fraction`` gives each one's share (with ``occlusion`` only).
        """
        lo, vs, shape = level_box(grid, level)
        if occupancy is None:
            occ = np.zeros((1, 1, 1), dtype=np.bool_)
            occlusion = False
        elif isinstance(occupancy, np.ndarray):
            occ = np.ascontiguousarray(occupancy, dtype=np.bool_)
        else:
            occ = occupancy.dense(level)
        if occupancy is not None and not (
            occ.ndim == 3 and occ.shape[:2] == shape[:2] and occ.shape[2] >= shape[2]
        ):
            # a map of another grid would be indexed out of place and silently ignored
            raise ValueError(
                f"occupancy: expected a {_shape_text(shape)} grid at level {level} (the "
                f"grid's shape >> level; it may be taller), got shape {occ.shape}"
            )
        (blo,), (bhi,) = frustum_boxes(self.corners(pose)[None], lo, vs, np.asarray(shape))
        if np.any(bhi <= blo):
            return VisibleVolume(level, np.zeros((0, 3), dtype=np.int64), grid)
        if fractional and occlusion:
            return self._fractional_volume(pose, grid, occ, level, lo, vs, blo, bhi, surface)
        mask = frustum_mask(
            occ, lo, vs, *self._kernel_frustum(pose), blo, bhi, bool(occlusion), bool(surface)
        )
        coords = np.argwhere(mask)
        grazing = mask[tuple(coords.T)] == 2 if surface else None
        return VisibleVolume(level, coords + blo, grid, grazing)

    def _kernel_frustum(self, pose: Pose) -> tuple:
        """The frustum from ``pose`` as the visibility kernels take it: the camera's position,
        the world-to-camera rotation (C order), tan_h, tan_v, near, far."""
        rot_wc = np.ascontiguousarray(pose.rotation.T)
        return pose.position, rot_wc, self.tan_h, self.tan_v, self.near, self.far

    def _fractional_volume(
        self, pose, grid, occ, level, lo, vs, blo, bhi, surface
    ) -> VisibleVolume:
        share, graze = frustum_share(
            occ, lo, vs, *self._kernel_frustum(pose), blo, bhi, bool(surface)
        )
        coords = np.argwhere(share > 0)
        at = tuple(coords.T)
        grazing = graze[at] if surface else None
        return VisibleVolume(level, coords + blo, grid, grazing, share[at].astype(np.float64))


def level_box(grid: BoxGrid, level: int) -> tuple[np.ndarray, float, tuple[int, int, int]]:
    """The grid at ``level``: its minimum corner, voxel size (m) and voxel counts; raises
    ValueError naming ``level`` when the grid's sides do not halve that many times."""
    shape = tuple(int(v) for v in grid.shape)
    top = min((v & -v).bit_length() - 1 for v in shape)  # the coarsest level each side halves to
    if not 0 <= level <= top:
        raise ValueError(
            f"level: expected 0..{top} for a grid of {_shape_text(shape, cube='')}, got {level}"
        )
    lo = np.asarray(grid.origin, dtype=np.float64)
    return lo, float(grid.resolution) * (1 << level), tuple(v >> level for v in shape)


def _shape_text(shape: tuple[int, ...], cube: str = "^3") -> str:
    """``32^3`` for a cube (``cube``: its suffix), ``64 x 48 x 16`` for a box."""
    if len(set(shape)) == 1:
        return f"{shape[0]}{cube}"
    return " x ".join(str(v) for v in shape)


@dataclass(frozen=True)
class VisibleVolume:
    """The voxels (at ``level``) a camera saw in one frame, as (K, 3) integer coordinates."""

    level: int
    coords: np.ndarray
    grid: VoxelGrid
    # per voxel: seen only at a grazing angle, through the surface exemption (None: none are)
    grazing: np.ndarray | None = None
    # per voxel: the share of its sub-rays that are clear, in (0, 1] (None: one line to the
    # centre judged it, every voxel fully seen); see FrustumCamera.visible_volume(fractional=)
    fraction: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.coords)

    @property
    def codes(self) -> np.ndarray:
        """Sorted Morton codes of the voxels (cached), for fast membership tests."""
        cached = self.__dict__.get("_codes")
        if cached is None:
            cached = np.sort(morton.encode_xyz(self.coords))
            object.__setattr__(self, "_codes", cached)
        return cached

    def contains(self, coords: np.ndarray, level: int | None = None) -> np.ndarray:
        """Whether voxels (N, 3) (given at ``level``, default this volume's level) were seen.

        A finer voxel counts as seen when the voxel of this volume containing it was seen.
        """
        coords = np.asarray(coords, dtype=np.int64).reshape(-1, 3)
        level = self.level if level is None else level
        if level < self.level:
            coords = coords >> (self.level - level)
        elif level > self.level:
            raise ValueError("contains: coords must be at this volume's level or finer")
        q = morton.encode_xyz(coords)
        codes = self.codes
        if codes.size == 0:
            return np.zeros(len(q), dtype=bool)
        return codes[np.minimum(np.searchsorted(codes, q), codes.size - 1)] == q

    @property
    def fraction_by_code(self) -> np.ndarray | None:
        """:attr:`fraction` in the order of :attr:`codes` (None when there is none)."""
        if self.fraction is None:
            return None
        order = np.argsort(morton.encode_xyz(self.coords), kind="stable")
        return self.fraction[order]

    def centers(self) -> np.ndarray:
        return self.grid.center(self.coords, self.level)

    @property
    def grazing_codes(self) -> np.ndarray:
        """Sorted Morton codes of the voxels seen only at a grazing angle."""
        if self.grazing is None or not self.grazing.any():
            return np.zeros(0, dtype=np.int64)
        return np.sort(morton.encode_xyz(self.coords[self.grazing]))
