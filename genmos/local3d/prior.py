"""Initial beliefs over an irregular search region (the paper's Algorithm 1, made exact).

The paper sets the default value of every ground voxel to 0 and then *samples* N voxels to turn
the in-region ones back to 1; the reference implementation left about 5% of the region at
probability 0 that way, so a target there was never found. Here the region is given as a mask
and the belief is built from it directly (:meth:`LinearOctree.from_dense` merges equal children
bottom up), so every in-region voxel has its value and every other voxel has 0, exactly.

Prior values (``PriorVal``) are given per node at some level; a node's value is spread over its
*in-region* ground voxels at ``value / |Ch^0(node)|`` each. With the paper's occupancy prior
(``100 * (2**k)**3`` at level k = 2 for occupied nodes) every in-region voxel of an occupied node
is worth 100 ordinary ones.

:func:`prior_belief` is how an agent gets a target's initial belief: it looks the target's prior
up by name in a plugin registry (the built-in priors are plugins too,
:mod:`genmos.plugins.builtin`) and turns the values it gives into a belief over the region.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from genmos.local3d.grid import VoxelGrid
from genmos.local3d.occupancy import OccupancyOctree
from genmos.local3d.octree import LinearOctree
from genmos.local3d.octree_belief import OctreeBelief
from genmos.plugins.interfaces import PriorContext

if TYPE_CHECKING:
    from genmos.local3d.config import TargetSpec


@dataclass(frozen=True)
class PriorValues:
    """Initial values ``PriorVal(g^l)`` for nodes (K, 3) at one level."""

    level: int
    coords: np.ndarray
    values: np.ndarray


def region_mask(
    grid: VoxelGrid,
    box: tuple[Sequence[float], Sequence[float]] | None = None,
    occupancy: OccupancyOctree | None = None,
    fill_below_obstacles: bool = False,
) -> np.ndarray:
    """The search region G* as a bool array [x, y, z] of ground voxels.

    Args:
        box: world (min, max) corners of the region; voxels whose centre is inside count.
            ``None`` is the whole grid.
        occupancy: needed for ``fill_below_obstacles``.
        fill_below_obstacles: the paper's ``occupancy_fill_height``: the space below every
            occupied voxel (down to the bottom of the grid) belongs to the region too, even
            outside ``box`` (under tables, shelves and couches is where things hide).
    """
    m = grid.size
    if box is None:
        mask = np.ones((m, m, m), dtype=bool)
    else:
        lo, hi = np.asarray(box[0], dtype=float), np.asarray(box[1], dtype=float)
        if lo.shape != (3,) or hi.shape != (3,) or np.any(hi <= lo):
            raise ValueError(f"region box: expected (min xyz, max xyz) with max > min, got {box!r}")
        axes = [grid.lo[i] + (np.arange(m) + 0.5) * grid.resolution for i in range(3)]
        inside = [(a >= lo[i]) & (a <= hi[i]) for i, a in enumerate(axes)]
        mask = inside[0][:, None, None] & inside[1][None, :, None] & inside[2][None, None, :]
    if fill_below_obstacles:
        if occupancy is None:
            raise ValueError("fill_below_obstacles needs the occupancy octree")
        occ = occupancy.dense(0)
        below = np.flip(np.logical_or.accumulate(np.flip(occ, axis=2), axis=2), axis=2)
        mask = mask | below
    return mask


def occupancy_prior(
    occupancy: OccupancyOctree, level: int = 2, weight: float = 100.0
) -> PriorValues:
    """The paper's occupancy prior: each occupied node at ``level`` gets ``weight * (2**level)**3``."""
    coords = occupancy.occupied_voxels(level)
    return PriorValues(level, coords, np.full(len(coords), weight * (1 << level) ** 3))


def support_mask(occ: np.ndarray, above: int = 1) -> np.ndarray:
    """Bool [x, y, z]: the top-surface voxels of ``occ`` (occupied, free just above) and the
    ``above`` voxels over each: where an object resting on a floor, a table top, a seat or a
    shelf board has its centre at this resolution."""
    occ = np.asarray(occ, dtype=bool)
    top = occ.copy()
    top[:, :, :-1] &= ~occ[:, :, 1:]
    return raised(top, above)


def raised(mask: np.ndarray, above: int) -> np.ndarray:
    """Bool [x, y, z]: ``mask`` and the ``above`` voxels over each of its voxels (z up; what
    rises past the top is dropped, nothing wraps around)."""
    mask = np.asarray(mask, dtype=bool)
    out = mask.copy()
    for dz in range(1, min(above, out.shape[2] - 1) + 1):
        out[:, :, dz:] |= mask[:, :, :-dz]
    return out


def support_prior(occupancy: OccupancyOctree, weight: float = 100.0, above: int = 1) -> PriorValues:
    """The support prior: objects rest on surfaces. Every voxel of :func:`support_mask` gets
    ``weight`` (ordinary voxels 1), so a search looks at floors, table tops and shelf boards
    before the air above them; unlike the occupancy prior at level 2, it does not raise the
    whole bottom 0.4 m of a room because the floor is occupied."""
    coords = np.argwhere(support_mask(occupancy.dense(0), above))
    return PriorValues(0, coords, np.full(len(coords), float(weight)))


def surface_weights(
    occ: np.ndarray, above: int = 1, area_power: float = 1.0, region: np.ndarray | None = None
) -> np.ndarray:
    """Float [x, y, z]: each voxel of :func:`support_mask`'s share of the support mass, when a
    surface (a 26-connected patch of top voxels inside ``region``) of ``n`` top voxels holds
    mass in proportion to ``n ** area_power``, spread evenly over its voxels; 0 elsewhere.

    Scaled so that the voxels of the support mask sum to their count, as with equal weights:
    ``area_power`` 1 gives 1 on every support voxel (the support prior as it is); below 1 a
    surface's share grows more slowly than its area, so a small table top is not drowned by the
    floor (0: every surface equally likely, whatever its size). The voxels ``above`` a top voxel
    take its surface's weight (the largest, where two surfaces' columns meet)."""
    from scipy import ndimage

    occ = np.asarray(occ, dtype=bool)
    top = occ.copy()
    top[:, :, :-1] &= ~occ[:, :, 1:]
    if region is not None:
        top &= np.asarray(region, dtype=bool)
    labels, n = ndimage.label(top, structure=np.ones((3, 3, 3), dtype=bool))
    size = np.bincount(labels.ravel(), minlength=n + 1).astype(np.float64)
    per_voxel = np.zeros(n + 1)
    per_voxel[1:] = size[1:] ** (area_power - 1.0)  # a surface's n ** p over its n voxels
    w = per_voxel[labels]
    out = w.copy()
    for dz in range(1, above + 1):
        out[:, :, dz:] = np.maximum(out[:, :, dz:], w[:, :, :-dz])
    support = out > 0
    if support.any():
        out *= support.sum() / out.sum()
    return out


def region_belief(mask: np.ndarray, priors: Sequence[PriorValues] = ()) -> OctreeBelief:
    """An OctreeBelief that is 1 per in-region voxel, 0 outside, with prior values applied.

    Raises ValueError if the region is empty.
    """
    mask = np.asarray(mask, dtype=bool)
    m = mask.shape[0]
    if not mask.any():
        raise ValueError("the search region is empty: no voxel of the octree lies inside it")
    density = mask.astype(np.float64)
    depth = m.bit_length() - 1
    for prior in priors:
        if not 0 <= prior.level <= depth:
            raise ValueError(
                f"prior level: expected 0..{depth} for an octree of {m}, got {prior.level}"
            )
        side, k = m >> prior.level, 1 << prior.level
        coords = np.asarray(prior.coords, dtype=np.int64).reshape(-1, 3)
        values = np.broadcast_to(np.asarray(prior.values, dtype=np.float64), (len(coords),))
        if not np.all(np.isfinite(values) & (values >= 0)):
            raise ValueError("prior values must be finite and >= 0")
        if len(coords) and (coords.min() < 0 or coords.max() >= side):
            raise ValueError(
                f"prior coords out of range for level {prior.level}: each must be in [0, {side})"
            )
        node = np.full((side, side, side), np.nan)
        node[tuple(coords.T)] = values / k**3
        fine = node.repeat(k, 0).repeat(k, 1).repeat(k, 2)
        given = ~np.isnan(fine) & mask
        density[given] = fine[given]
    if not density.any():
        raise ValueError("the prior gives every in-region voxel the value 0")
    with np.errstate(divide="ignore"):
        return OctreeBelief(m, tree=LinearOctree.from_dense(np.log(density)))


def prior_belief(
    target: TargetSpec,
    mask: np.ndarray,
    grid: VoxelGrid,
    occupancy: OccupancyOctree | None,
    registry: Any = None,
) -> OctreeBelief:
    """The initial belief of one target: the values of its prior (``target.prior``, looked up
    with ``target.prior_params`` in ``registry``, default: the installed plugins) inside the
    region ``mask``. Raises ValueError naming the target and what is wrong."""
    where = f"targets[{target.object_id}].prior"
    values = prior_values(target, mask, grid, occupancy, registry)
    return belief_from_values(values, mask, where)


def prior_values(
    target: TargetSpec, mask: np.ndarray, grid, occupancy, registry: Any = None
) -> np.ndarray:
    """The values (one per voxel of ``mask``, any shape) that ``target.prior`` gives, looked up
    in ``registry`` (default: the installed plugins); ``grid`` and ``occupancy`` are what the
    prior may look at. Raises ValueError naming the target and what is wrong."""
    from genmos.plugins.manager import PluginError, default_registry

    where = f"targets[{target.object_id}].prior"
    registry = registry if registry is not None else default_registry()
    context = PriorContext(target.object_id, grid, mask, occupancy, dict(target.prior_params))
    try:
        values = registry.prior(target.prior, target.prior_params).values(context)
    except (PluginError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None
    return np.asarray(values, dtype=np.float64)


def prior_density(values: np.ndarray, mask: np.ndarray, where: str = "prior") -> np.ndarray:
    """``values`` (one per voxel) inside ``mask``, 0 outside, checked: finite, >= 0, shaped like
    the mask, some mass in the region."""
    mask = np.asarray(mask, dtype=bool)
    if values.shape != mask.shape or not np.all(np.isfinite(values)) or np.any(values < 0):
        raise ValueError(f"{where}: values must be finite, >= 0, shaped {mask.shape}")
    density = np.where(mask, values, 0.0)
    if not density.any():
        raise ValueError(f"{where}: gives no mass to the search region")
    return density


def belief_from_values(values: np.ndarray, mask: np.ndarray, where: str = "prior") -> OctreeBelief:
    """A belief proportional to ``values`` (one per ground voxel) inside ``mask``, 0 outside."""
    density = prior_density(values, mask, where)
    with np.errstate(divide="ignore"):
        return OctreeBelief(mask.shape[0], tree=LinearOctree.from_dense(np.log(density)))
