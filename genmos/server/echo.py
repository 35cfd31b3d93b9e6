"""EchoAgent: a deterministic, almost computation-free SearchAgent for protocol work.

It implements the :class:`genmos.agent.SearchAgent` facade on a tiny voxel grid so that the
server, the client and robots in other languages can be tested (and the per-call gRPC overhead
measured) without the cost of a real search. It is *not* a search algorithm: it moves to seeded
random viewpoints, raises a target's belief where a detection box says, and declares found the
targets detected in the frame before a Find. ``genmos serve --agent echo`` serves it.

Config (YAML mapping)::

    targets: [cup, book]     # required, object ids
    seed: 0                  # viewpoints are drawn from this seed
    grid: 8                  # voxels per side at level 0
    region: [[0, 0, 0], [4, 4, 2]]   # world box [lo, hi] of the grid (m)
    region_every: 0          # every k-th plan() is a RegionRequest (0: never)
    plan_delay_s: 0.0        # "think" this long in plan() (to test that robots do not block
                             # each other): stops early, like a real plan, at the deadline or
                             # cancel of the genmos.interrupt token
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from genmos import interrupt
from genmos.agent import (
    Action,
    BeliefSummary,
    FindAction,
    FoundObject,
    MoveAction,
    Observation,
    RegionRequest,
    SearchAgent,
)
from genmos.geometry import Box3D, Pose, look_at
from genmos.local3d.config import PlannerConfig
from genmos.types import BeliefGrid, UpdateReport


def _think(seconds: float) -> None:
    """Wait ``seconds`` in 10 ms slices, checking the current token as a planner does."""
    token = interrupt.current()
    end = time.monotonic() + seconds
    while (now := time.monotonic()) < end:
        token.check()
        if token.expired():
            return
        time.sleep(min(0.01, end - now))
    token.check()


_KEYS = {"targets", "seed", "grid", "region", "region_every", "plan_delay_s"}


@dataclass(frozen=True)
class EchoConfig:
    targets: tuple[str, ...]
    seed: int = 0
    grid: int = 8
    region: tuple[tuple[float, float, float], tuple[float, float, float]] = ((0, 0, 0), (4, 4, 2))
    region_every: int = 0
    plan_delay_s: float = 0.0
    planner: PlannerConfig = PlannerConfig(kind="random")

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> EchoConfig:
        unknown = set(d) - _KEYS
        if unknown:
            raise ValueError(
                f"config: unknown keys {sorted(unknown)} (echo agent knows {sorted(_KEYS)})"
            )
        targets = d.get("targets")
        if (
            not isinstance(targets, list)
            or not targets
            or not all(isinstance(t, str) and t for t in targets)
        ):
            raise ValueError(
                "config.targets: expected a non-empty list of object ids, e.g. [cup, book]"
            )
        if len(set(targets)) != len(targets):
            raise ValueError(f"config.targets: duplicate object ids in {targets}")
        seed, grid, every = d.get("seed", 0), d.get("grid", 8), d.get("region_every", 0)
        for name, value, lo in (("seed", seed, 0), ("grid", grid, 1), ("region_every", every, 0)):
            if not isinstance(value, int) or isinstance(value, bool) or value < lo:
                raise ValueError(f"config.{name}: expected an integer >= {lo}, got {value!r}")
        if grid & (grid - 1) or grid > 64:
            raise ValueError(f"config.grid: expected a power of two <= 64, got {grid}")
        delay = d.get("plan_delay_s", 0.0)
        if not isinstance(delay, int | float) or not 0 <= delay <= 10:
            raise ValueError(f"config.plan_delay_s: expected seconds in [0, 10], got {delay!r}")
        region = d.get("region", [[0, 0, 0], [4, 4, 2]])
        try:
            lo, hi = (np.asarray(c, dtype=float).reshape(3) for c in region)
        except (TypeError, ValueError):
            raise ValueError(
                f"config.region: expected [[x, y, z], [x, y, z]] (m), got {region!r}"
            ) from None
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
            raise ValueError(f"config.region: expected finite lo < hi, got {region!r}")
        return cls(tuple(targets), seed, grid, (tuple(lo), tuple(hi)), every, float(delay))


class EchoAgent(SearchAgent):
    """See the module docstring. ``point_cloud`` and ``camera_pose`` are only recorded."""

    def __init__(self, config: EchoConfig, point_cloud: np.ndarray | None, camera_pose: Pose):
        self.config = config
        self.resolution = float(
            (np.asarray(config.region[1]) - config.region[0]).max() / config.grid
        )
        self._rng = np.random.default_rng(config.seed)
        self._lo = np.asarray(config.region[0], dtype=float)
        self._hi = np.asarray(config.region[1], dtype=float)
        n = config.grid
        self._values = {t: np.ones((n, n, n)) for t in config.targets}
        self._found: dict[str, FoundObject] = {}
        self._pending: Action | None = None
        self._seen: dict[str, np.ndarray] = {}  # detected in the last frame: target -> centre
        self._ids = itertools.count(1)
        self._steps = 0
        self.pose = camera_pose
        self.points = 0 if point_cloud is None else len(point_cloud)
        self.time_s = 0.0

    # -- facade ----------------------------------------------------------------------------
    def plan(self) -> Action:
        if self._pending is not None:
            raise RuntimeError(f"action {self._pending.action_id} was not reported")
        if self.config.plan_delay_s:
            _think(self.config.plan_delay_s)
        self._steps += 1
        action_id = f"{self.config.seed}-{next(self._ids)}"
        if self._seen and any(t not in self._found for t in self._seen):
            action: Action = FindAction(action_id)
        elif self.config.region_every and self._steps % self.config.region_every == 0:
            centre = (self._lo + self._hi) / 2
            action = RegionRequest(action_id, Box3D(centre, (self._hi - self._lo) / 2))
        else:
            eye = self._lo + self._rng.random(3) * (self._hi - self._lo)
            action = MoveAction(action_id, look_at(eye, eye + [1.0, 0.0, 0.0]))
        self._pending = action
        return action

    def update(self, observation: Observation) -> UpdateReport:
        if observation.action_id is not None:
            if self._pending is None or observation.action_id != self._pending.action_id:
                raise RuntimeError(
                    f"action_id {observation.action_id!r} does not match the pending action"
                )
        report = UpdateReport(visible=self.config.grid**3)
        seen: dict[str, np.ndarray] = {}
        for det in observation.detections:
            if det.object_id not in self._values:
                report.ignored.append(
                    (det, f"object_id {det.object_id!r} is not a target of this search")
                )
                continue
            centre = det.box.center if det.box is not None else observation.camera_pose.position
            seen[det.object_id] = centre
            idx = self._index(centre)
            self._values[det.object_id][idx] *= 1e3
            report.labelled[det.object_id] = 1
        for t in self._values:
            report.labelled.setdefault(t, 0)
        self.time_s += observation.elapsed_s
        if observation.point_cloud is not None:
            self.points += len(observation.point_cloud)
        if (
            isinstance(self._pending, FindAction)
            and observation.action_id == self._pending.action_id
        ):
            for t, centre in self._seen.items():
                if t not in self._found:
                    self._found[t] = FoundObject(t, tuple(map(float, centre)), self.time_s)
        self.pose = observation.camera_pose
        self._seen = seen
        if observation.action_id is not None and observation.action_finished:
            self._pending = None
        return report

    def found(self) -> dict[str, FoundObject]:
        return dict(self._found)

    def beliefs(self) -> dict[str, BeliefSummary]:
        out = {}
        for t in self._values:
            centres, probs = self.object_belief(t)
            k = int(np.argmax(probs))
            out[t] = BeliefSummary(
                t, tuple(map(float, centres[k])), float(probs[k]), t in self._found
            )
        return out

    def object_belief(self, object_id: str, level: int = 0) -> tuple[np.ndarray, np.ndarray]:
        if object_id not in self._values:
            raise KeyError(
                f"object_id {object_id!r} is not a target (targets: {list(self._values)})"
            )
        n = self.config.grid
        if not 0 <= level or 2**level > n:
            raise ValueError(f"level: expected 0..{int(np.log2(n))} for a grid of {n}, got {level}")
        s = 2**level
        v = self._values[object_id]
        m = n // s
        coarse = v.reshape(m, s, m, s, m, s).sum(axis=(1, 3, 5))
        probs = (coarse / coarse.sum()).reshape(-1)
        idx = np.stack(np.meshgrid(*[np.arange(m)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
        size = (self._hi - self._lo) / m
        return self._lo + (idx + 0.5) * size, probs

    @property
    def done(self) -> bool:
        return len(self._found) == len(self._values)

    # -- what the server needs beyond the loop -----------------------------------------------
    def belief_grid(self) -> BeliefGrid:
        return BeliefGrid(int(self.config.grid).bit_length() - 1, self.resolution)

    def set_planner(self, planner: PlannerConfig) -> None:
        self.config = EchoConfig(**{**self.config.__dict__, "planner": planner})

    def _index(self, p) -> tuple[int, int, int]:
        n = self.config.grid
        rel = (np.asarray(p) - self._lo) / (self._hi - self._lo)
        i = np.clip((rel * n).astype(int), 0, n - 1)
        return int(i[0]), int(i[1]), int(i[2])
