"""The base of every configuration section, the value types sections share and their bounds.

A section (the view graph, the planner, the 2D graph...) is declared once, as a pydantic model
in the module of the code that uses it (``genmos.local3d.config``, ``genmos.global2d.config``):
its defaults, bounds and one-line docs (``description``) live there, the agents use it as their
config, and the mission schema (``genmos.mission.schema``), the server's CreateAgent /
CreatePlanner and the docs table (a test checks docs/missions.md) are built from or checked
against it. :func:`fields_of` lends a field's whole definition to another section (the
mission's ``search`` section takes the local search's octree fields from
:class:`~genmos.local3d.config.LocalSearchConfig`).

The bounds are where the build would otherwise refuse or mishandle a value that validation
let through (an octree of 4096 voxels a side, a resolution of 1e-6 m, a camera that sees 1e9 m).
Every bound error names the field and the bound.
"""

from __future__ import annotations

import copy
import math
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict
from pydantic.fields import FieldInfo

MAX_OCTREE_SIZE = 1024  # voxels a side (1024^3 voxels: the largest octree the arrays address)
MIN_VOXEL_M, MAX_VOXEL_M = 1e-3, 10.0  # sane voxel / cell sides (m)
MAX_CAMERA_FAR_M = 100.0
MAX_NUM_SIMS = 100_000  # POUCT simulations per step
MAX_DEPTH = 200  # POUCT search depth
MAX_PLANNING_TIME_S = 600.0


class FieldProblem(ValueError):
    """A model-level check that blames one key below the model (``subpath``), for exact paths."""

    def __init__(self, subpath: tuple, message: str):
        self.subpath = tuple(subpath)
        super().__init__(message)


class Section(BaseModel):
    """A config section: frozen, unknown keys refused, defaults validated, no inf / nan."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False
    )


def fields_of(source: Any, *names: str, **descriptions: str) -> dict[str, Any]:
    """The definitions (annotation and Field: default, bounds, description) of ``names`` in a
    section or pydantic dataclass, for ``pydantic.create_model`` of another section;
    ``descriptions`` replaces the one-line doc of some (e.g. to say "local mode" there)."""
    table = getattr(source, "__pydantic_fields__", None) or source.model_fields
    out = {}
    for name in names:
        info: FieldInfo = copy.copy(table[name])
        if name in descriptions:
            info.description = descriptions[name]
        out[name] = (info.annotation, info)
    return out


# --- value types with the messages users see ---------------------------------------------------


def finite_numbers(value: Any, n: int) -> list[float] | None:
    """``value`` as ``n`` finite floats, or None if it is not that."""
    if isinstance(value, str | bytes) or not hasattr(value, "__len__") or len(value) != n:
        return None
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            return None
        out.append(float(v))
    return out


def _vec3(value: Any) -> tuple[float, float, float]:
    nums = finite_numbers(value, 3)
    if nums is None:
        raise ValueError(f"expected 3 numbers [x, y, z] in metres, got {value!r}")
    return tuple(nums)


def _size3(value: Any) -> tuple[float, float, float]:
    nums = finite_numbers(value, 3)
    if nums is None or min(nums) <= 0:
        raise ValueError(f"expected 3 positive numbers in metres, got {value!r}")
    return tuple(nums)


def _range2(value: Any) -> tuple[float, float]:
    nums = finite_numbers(value, 2)
    if nums is None or nums[0] > nums[1]:
        raise ValueError(f"expected [low, high] with low <= high, got {value!r}")
    return tuple(nums)


def _int_range2(value: Any) -> tuple[int, int]:
    nums = finite_numbers(value, 2)
    if nums is None or any(x != int(x) or x < 1 for x in nums) or nums[0] > nums[1]:
        raise ValueError(f"expected [min, max] whole numbers >= 1 with min <= max, got {value!r}")
    return int(nums[0]), int(nums[1])


def check_less(low: str, low_value: float, high: str, high_value: float) -> None:
    """Raise ``ValueError("near (2.0) must be < far (1.0)")`` unless ``low_value < high_value``:
    the one wording of two fields that must be in order (near and far, lowest and highest)."""
    if not low_value < high_value:
        raise ValueError(f"{low} ({low_value}) must be < {high} ({high_value})")


def check_pow2(n: int) -> int:
    """An octree side: a power of 2, from 2 to :data:`MAX_OCTREE_SIZE`."""
    if n < 2 or n & (n - 1):
        raise ValueError(f"expected a power of 2 (8, 16, 32, 64, ...), got {n}")
    if n > MAX_OCTREE_SIZE:
        raise ValueError(
            f"expected a power of 2 at most {MAX_OCTREE_SIZE} (an octree of "
            f"{MAX_OCTREE_SIZE}^3 voxels; cover a larger area with a coarser resolution or "
            f"mode: hierarchical), got {n}"
        )
    return n


def _voxel_side(x: float) -> float:
    if not MIN_VOXEL_M <= x <= MAX_VOXEL_M:
        raise ValueError(
            f"expected a side from {MIN_VOXEL_M} to {MAX_VOXEL_M} m (a voxel or cell), got {x!r}"
        )
    return x


Vec3 = Annotated[tuple[float, float, float], BeforeValidator(_vec3)]
Size3 = Annotated[tuple[float, float, float], BeforeValidator(_size3)]
Range2 = Annotated[tuple[float, float], BeforeValidator(_range2)]
IntRange2 = Annotated[tuple[int, int], BeforeValidator(_int_range2)]
OctreeSize = Annotated[int, AfterValidator(check_pow2)]
# with Field(gt=0): a negative side says "> 0"; 1e-6 or 1e3 say the sane range
VoxelSide = Annotated[float, AfterValidator(_voxel_side)]
