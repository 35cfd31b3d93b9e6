"""The contract types at the bottom of the package: what the facade, the plugins and both search
levels exchange.

:class:`Detection` is what a detector plugin returns and what an
:class:`~genmos.agent.Observation` carries; :class:`UpdateReport` is what
``SearchAgent.update`` returns, :class:`BeliefGrid` what ``SearchAgent.belief_grid`` does. They depend on :mod:`genmos.geometry` only, so any floor may
import them (the plugin interfaces, the facade, the gRPC conversions, the server).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from genmos.geometry import Box3D


@dataclass(frozen=True)
class Detection:
    """A detector's claim that ``object_id`` is seen, inside ``box`` (None: label only).

    ``beyond_depth``: the object was seen in the image where the depth camera returns nothing
    (beyond its range), and ``box`` is a stretch of the image box's rays at the distances the
    object's known size allows. It is evidence of where the target is, for the belief, but no
    position to declare it found at (a Find needs a box from depth)."""

    object_id: str
    box: Box3D | None = None
    score: float = 1.0
    beyond_depth: bool = False


@dataclass(frozen=True)
class BeliefGrid:
    """The levels ``SearchAgent.object_belief`` takes: 0 (finest) .. ``depth``, and the side (m)
    of a level-0 voxel (a level-``l`` voxel is ``resolution * 2**l``)."""

    depth: int
    resolution: float


@dataclass
class UpdateReport:
    """What one frame did: visible voxel count, labelled voxels per target, ignored detections."""

    visible: int = 0
    labelled: dict[str, int] = field(default_factory=dict)
    ignored: list[tuple[Detection, str]] = field(default_factory=list)
