"""The multi-object-search POMDP (3D-MOS, and its 2D global form) on pomdp-py: actions, state,
observation and the joint belief; shaped for fast planning.

- State: the robot's view (an index into the level's views), the set of
  found targets (a bit mask) and each target's voxel (a flat index at the planning level).
  Targets are static; the robot state is observable.
- Actions: ``Move(j)`` to a neighbouring view-graph node or to the robot's own node (a turn in
  place), followed by the implicit Look that faces the nearest unfound target of the state;
  ``Find``. Without the turn in place, looking another way at the same node would take a trip
  to a neighbour and back, and the robot was seen shuttling between two nodes to do just that.
- Observation: a bit mask of the targets detected from the new view; a target is detected when
  its voxel is in the view's occlusion-aware visible volume (with an optional miss rate).
- Reward: Find +1000 if it finds a new target (one in view, within ``find_angle_deg`` of the
  view axis), -1000 otherwise; Move costs
  1 (the look) plus its travel and turn time in seconds.

The level it runs on (3D views of a local octree, 2D views of a floor plan) is reached only
through the tables of :mod:`genmos.planning.tables`; the model and the rollout are in
:mod:`genmos.planning.model`. Per-simulation Python cost is what limits POUCT, so they work on
precomputed tables (plain lists and bytes) rather than on geometry.
"""

from __future__ import annotations

import numpy as np
import pomdp_py

FIND_REWARD = 1000.0
LOOK_COST = 1.0


class Move(pomdp_py.Action):
    """Move the camera to view-graph node ``node`` (then look at an unfound target)."""

    def __init__(self, node: int):
        self.node = node
        self.name = f"move-{node}"
        self._hash = hash(("move", node))

    def __hash__(self):
        return self._hash

    def __eq__(self, other):
        return isinstance(other, Move) and other.node == self.node

    def __repr__(self):
        return f"Move({self.node})"


class _Sole(pomdp_py.Action):
    """An action without arguments: every instance of its class is the same action, with the
    class's fixed hash."""

    _hash: int

    def __hash__(self):
        return self._hash

    def __eq__(self, other):
        return isinstance(other, type(self))

    def __repr__(self):
        return f"{type(self).__name__}()"


class Find(_Sole):
    """Declare found every target in the current view."""

    name = "find"
    _hash = 7919


FIND = Find()


class Stay(_Sole):
    """Stay here and search locally (the 2D global model's hand-over to a 3D local search)."""

    name = "stay"
    _hash = 7927


STAY = Stay()


class MosState(pomdp_py.State):
    """(view, found bit mask, target voxels, seen bit mask). Hashable, compared by value.

    ``seen`` holds the targets detected on arriving at this view: with fractional rows
    (detection is a draw) Find counts those, not every target the view could have shown.
    """

    __slots__ = ("view", "found", "targets", "seen")

    def __init__(self, view: int, found: int, targets: tuple[int, ...], seen: int = 0):
        self.view, self.found, self.targets, self.seen = view, found, targets, seen

    def __hash__(self):
        return hash((self.view, self.found, self.targets, self.seen))

    def __eq__(self, other):
        return (
            isinstance(other, MosState)
            and self.view == other.view
            and self.found == other.found
            and self.targets == other.targets
            and self.seen == other.seen
        )

    def __repr__(self):
        return (
            f"MosState(view={self.view}, found={self.found:b}, targets={self.targets}, "
            f"seen={self.seen:b})"
        )


class MosObservation(pomdp_py.Observation):
    """Bit mask of the targets detected in one view."""

    __slots__ = ("bits",)

    def __init__(self, bits: int):
        self.bits = bits

    def __hash__(self):
        return self.bits

    def __eq__(self, other):
        return isinstance(other, MosObservation) and other.bits == self.bits

    def __repr__(self):
        return f"MosObservation({self.bits:b})"


_OBS = [MosObservation(b) for b in range(64)]


def observation(bits: int) -> MosObservation:
    return _OBS[bits] if bits < 64 else MosObservation(bits)


class JointBelief(pomdp_py.GenerativeDistribution):
    """The agent's belief for POUCT: robot state known, targets drawn from their octree beliefs.

    Samples are drawn in one batch per planning call (exact, independent) and handed out in turn.
    """

    def __init__(self, view: int, found: int, target_samples: np.ndarray, seen: int = 0):
        self.view, self.found, self.seen = view, found, seen
        self._targets = [tuple(row) for row in np.asarray(target_samples).tolist()]
        self._i = 0

    def random(self):
        targets = self._targets[self._i % len(self._targets)]
        self._i += 1
        return MosState(self.view, self.found, targets, self.seen)

    def mpe(self):
        return self.random()
