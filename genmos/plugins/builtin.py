"""The built-in priors (uniform, occupancy, support, groundtruth, from-file, values) as an
ordinary plugin: their one implementation.

Registered through the ``genmos`` entry-point group like any third-party plugin, so they can be
listed, overridden by name only through a visible conflict, and looked up the same way (the
agents look every prior up in the registry, :func:`genmos.local3d.prior.prior_belief`).
Each factory checks its params at construction (``genmos validate`` calls it) and computes the
values only when :meth:`~genmos.plugins.interfaces.Prior.values` is called, where what depends on
the octree (its depth, the region) is checked.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from genmos.plugins.hookspecs import hookimpl
from genmos.plugins.interfaces import Prior, PriorContext
from genmos.sections import MAX_OCTREE_SIZE


def _check_keys(prior: str, params: Mapping[str, Any], allowed: tuple[str, ...]) -> None:
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        allowed_txt = ", ".join(allowed) if allowed else "none"
        raise ValueError(
            f"prior {prior!r}: unknown param(s) {', '.join(unknown)}; allowed: {allowed_txt}"
        )


def _number(
    prior: str, key: str, value: Any, *, low: float, low_ok: bool = False, high: float | None = None
) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"prior {prior!r}: {key} must be a number, got {value!r}") from None
    if (
        not np.isfinite(x)
        or x < low
        or (x == low and not low_ok)
        or (high is not None and x >= high)
    ):
        bound = f">= {low}" if low_ok else f"> {low}"
        if high is not None:
            bound += f" and < {high}"
        raise ValueError(f"prior {prior!r}: {key} must be {bound}, got {value!r}")
    return x


MAX_LEVEL = MAX_OCTREE_SIZE.bit_length() - 1  # the depth of the largest octree


def _check_level(prior: str, level: Any, depth: int = MAX_LEVEL, size: int | None = None) -> int:
    """``level`` as an octree level 0..``depth`` (the one check of a prior's level)."""
    if (
        isinstance(level, bool)
        or not isinstance(level, int | np.integer)
        or not 0 <= level <= depth
    ):
        octree = f" for an octree of {size}" if size is not None else ""
        raise ValueError(
            f"prior {prior!r}: level must be an integer in 0..{depth}{octree}, got {level!r}"
        )
    return int(level)


class UniformPrior(Prior):
    """Every in-region voxel equally likely."""

    def __init__(self, params: Mapping[str, Any] | None = None):
        _check_keys("uniform", params or {}, ())

    def values(self, context: PriorContext) -> np.ndarray:
        return np.ones(context.region_mask.shape, dtype=np.float64)


MAX_ABOVE = 64  # the most voxels over a surface a prior's ``above`` may count


def _check_above(prior: str, above: Any) -> int:
    """``above`` (voxels over a surface) as given, or a ValueError naming ``prior``."""
    if not isinstance(above, int) or isinstance(above, bool) or not 0 <= above <= MAX_ABOVE:
        raise ValueError(
            f"prior {prior!r}: above must be an integer in [0, {MAX_ABOVE}], got {above!r}"
        )
    return above


class OccupancyPrior(Prior):
    """The paper's occupancy prior: ground voxels inside an occupied node at ``level`` (default
    2, i.e. 4x4x4 voxels) are worth ``weight`` (default 100) ordinary ones. Objects rest on or
    near surfaces, so the voxels around the point cloud are the likely places.

    ``above`` (default 0, the paper's): the ground voxels up to that many over an occupied one
    count as occupied before the nodes are pooled. An object resting on a surface has its centre
    above it, and when the surface's top voxel is the last of its node (a table top at 0.75 m
    with 0.4 m nodes) the centre lies in the node over it, which the map leaves empty: that
    object's prior would be 1/``weight`` of its surface's."""

    def __init__(self, params: Mapping[str, Any] | None = None):
        params = dict(params or {})
        _check_keys("occupancy", params, ("level", "weight", "above"))
        self.level = _check_level("occupancy", params.get("level", 2))
        self.weight = _number("occupancy", "weight", params.get("weight", 100.0), low=0.0)
        self.above = _check_above("occupancy", params.get("above", 0))

    def values(self, context: PriorContext) -> np.ndarray:
        out = np.ones(context.region_mask.shape, dtype=np.float64)
        if context.occupancy is None:
            return out  # no map: nothing to prefer
        size = out.shape[0]
        level = _check_level("occupancy", self.level, int(size).bit_length() - 1, size)
        k = 1 << level
        if self.above == 0:
            occ = np.asarray(context.occupancy.dense(level), dtype=bool)
        else:
            from genmos.local3d.prior import raised

            s = size // k
            up = raised(context.occupancy.dense(0), self.above)
            occ = up.reshape(s, k, s, k, s, k).any(axis=(1, 3, 5))
        fine = occ.repeat(k, 0).repeat(k, 1).repeat(k, 2)
        out[fine] = self.weight
        return out


class SupportPrior(Prior):
    """Objects rest on surfaces: the top-surface voxels of the map (occupied, free above) and
    ``above`` (default 1) voxels over them are worth ``weight`` (default 100) ordinary ones
    (:func:`genmos.local3d.prior.support_mask`). ``area_power`` (default 1, in [0, 1]): a
    surface holds support mass in proportion to its area to this power
    (:func:`genmos.local3d.prior.surface_weights`); 1 spreads it evenly over all surface
    voxels, below 1 small surfaces get more per voxel than the floor."""

    def __init__(self, params: Mapping[str, Any] | None = None):
        params = dict(params or {})
        _check_keys("support", params, ("weight", "above", "area_power"))
        self.above = _check_above("support", params.get("above", 1))
        self.weight = _number("support", "weight", params.get("weight", 100.0), low=0.0)
        power = _number(
            "support", "area_power", params.get("area_power", 1.0), low=0.0, low_ok=True
        )
        if power > 1.0:
            raise ValueError(f"prior 'support': area_power must be in [0, 1], got {power!r}")
        self.area_power = power

    def values(self, context: PriorContext) -> np.ndarray:
        from genmos.local3d.prior import support_mask, surface_weights

        out = np.ones(context.region_mask.shape, dtype=np.float64)
        if context.occupancy is None:
            return out
        occ = context.occupancy.dense(0)
        if self.area_power == 1.0:
            out[support_mask(occ, self.above)] = self.weight
            return out
        w = surface_weights(occ, self.above, self.area_power, context.region_mask)
        support = w > 0
        out[support] = self.weight * w[support]
        return out


GROUNDTRUTH_MASS = 0.99  # the true voxel's probability, as in the reference harness


class GroundTruthPrior(Prior):
    """Probability 0.99 on the voxel holding ``position`` (world, m), the rest spread evenly
    over the region: the paper's upper-bound setting."""

    def __init__(self, params: Mapping[str, Any] | None = None):
        params = dict(params or {})
        _check_keys("groundtruth", params, ("position",))
        if "position" not in params:
            raise ValueError(
                "prior 'groundtruth': needs params.position: [x, y, z] (world, metres)"
            )
        pos = np.asarray(params["position"], dtype=object).reshape(-1)
        try:
            pos = pos.astype(np.float64)
        except (TypeError, ValueError):
            pos = np.array([np.nan])
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ValueError(
                f"prior 'groundtruth': position must be 3 numbers [x, y, z] in metres, got {params['position']!r}"
            )
        self.position = pos

    def values(self, context: PriorContext) -> np.ndarray:
        mask = np.asarray(context.region_mask, dtype=bool)
        coords, inside = context.grid.to_voxel(self.position[None, :])
        if not inside[0] or not mask[tuple(coords[0])]:
            raise ValueError(
                f"prior 'groundtruth' of {context.object_id!r}: position {self.position.tolist()} lies "
                "outside the search region; fix the position or enlarge the area"
            )
        out = mask.astype(np.float64)
        others = int(mask.sum()) - 1
        # the true voxel's share of the mass: v / (v + others) = GROUNDTRUTH_MASS.
        out[tuple(coords[0])] = GROUNDTRUTH_MASS / (1.0 - GROUNDTRUTH_MASS) * max(others, 1)
        return out


class FilePrior(Prior):
    """Values from a file: ``path`` to a ``.npy`` dense array shaped like the octree (indexed
    [x, y, z]), or a ``.npz`` with ``points`` (N, 3, world m) and ``values`` (N,) summed per voxel;
    voxels the file does not cover get ``default`` (default 1.0, so none is ruled out)."""

    def __init__(self, params: Mapping[str, Any] | None = None):
        params = dict(params or {})
        _check_keys("from-file", params, ("path", "default"))
        if "path" not in params or not isinstance(params["path"], str | Path):
            raise ValueError("prior 'from-file': needs params.path: a .npy or .npz file")
        self.path = Path(params["path"])
        if self.path.suffix.lower() not in (".npy", ".npz"):
            raise ValueError(
                f"prior 'from-file': path must end in .npy or .npz, got {str(self.path)!r}"
            )
        if not self.path.is_file():
            raise ValueError(f"prior 'from-file': file {str(self.path)!r} does not exist")
        self.default = _number(
            "from-file", "default", params.get("default", 1.0), low=0.0, low_ok=True
        )

    def values(self, context: PriorContext) -> np.ndarray:
        shape = context.region_mask.shape
        if self.path.suffix.lower() == ".npy":
            arr = np.load(self.path, allow_pickle=False)
            if arr.shape != shape:
                raise ValueError(
                    f"prior 'from-file' {str(self.path)!r}: array shape {arr.shape} does not match the "
                    f"octree {shape}; save one value per ground voxel, or use a .npz of points and values"
                )
            out = np.asarray(arr, dtype=np.float64)
        else:
            with np.load(self.path, allow_pickle=False) as data:
                if "points" not in data or "values" not in data:
                    raise ValueError(
                        f"prior 'from-file' {str(self.path)!r}: the .npz needs arrays 'points' and 'values'"
                    )
                points = np.asarray(data["points"], dtype=np.float64).reshape(-1, 3)
                vals = np.asarray(data["values"], dtype=np.float64).reshape(-1)
            if len(points) != len(vals):
                raise ValueError(
                    f"prior 'from-file' {str(self.path)!r}: {len(points)} points but {len(vals)} values"
                )
            coords, inside = context.grid.to_voxel(points)
            out = np.zeros(shape, dtype=np.float64)
            covered = np.zeros(shape, dtype=bool)
            idx = tuple(coords[inside].T)
            np.add.at(out, idx, vals[inside])
            covered[idx] = True
            out[~covered] = self.default
        if not np.all(np.isfinite(out) & (out >= 0)):
            raise ValueError(
                f"prior 'from-file' {str(self.path)!r}: values must be finite and >= 0"
            )
        return out


class ValuesPrior(Prior):
    """Values given as an array (Python callers only, e.g. a belief from another system):
    ``values``, one per ground voxel, shaped like the octree (indexed [x, y, z])."""

    def __init__(self, params: Mapping[str, Any] | None = None):
        _check_keys("values", params or {}, ("values",))
        self.array = (params or {}).get("values")
        if self.array is None:
            raise ValueError(
                "prior 'values': needs params.values: a dense array shaped like the octree"
            )

    def values(self, context: PriorContext) -> np.ndarray:
        try:
            out = np.asarray(self.array, dtype=np.float64)
        except (TypeError, ValueError):
            out = np.full(1, np.nan)
        return out


@hookimpl
def genmos_priors():
    return {
        "uniform": UniformPrior,
        "occupancy": OccupancyPrior,
        "support": SupportPrior,
        "groundtruth": GroundTruthPrior,
        "from-file": FilePrior,
        "values": ValuesPrior,
    }
