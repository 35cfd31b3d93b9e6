"""StayModel: what the global planner expects of a Stay (a local search), learned from the
local searches the hierarchy has run.

The global planner models a Stay as a cost in seconds and a chance of finding a target that lies
in the local box. Fixed constants say what a typical local search did in one world; here they are
the prior of a running mean over the searches that ended, each counted as what it really took:
its duration, and its detection chance under the belief, ``1 - r1 / r0``, where ``r`` is the
box's odds (box mass over the mass outside) at its start and end. With the mass outside unchanged,
``r1 / r0`` is exactly the likelihood of "not detected" given "in the box" that the search's frames
multiplied in, so ``1 - r1 / r0`` is the chance the search would have seen a target in its box.
A search that only revisits a box already searched sees less, and the planner learns it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


def detection_chance(mass0: float, mass1: float) -> float:
    """The chance that a local search detected a target in its box, from the box's share of the
    belief before (``mass0``) and after (``mass1``): ``1 - odds1 / odds0``, clipped to [0, 1]."""
    if not 0.0 < mass0 < 1.0:
        return 0.0
    if mass1 >= 1.0:
        return 0.0
    odds0, odds1 = mass0 / (1.0 - mass0), max(mass1, 0.0) / (1.0 - mass1)
    return min(max(1.0 - odds1 / odds0, 0.0), 1.0)


@dataclass
class StayModel:
    """Running means of a Stay's cost (s) and detection chance, the configured values counting
    as ``prior_weight`` searches.

    Args:
        cost: the prior cost of a local search (s).
        success: the prior chance that a local search finds a target in its box.
        prior_weight: how many searches the prior counts as (0: the observations alone; inf:
            the prior alone, nothing is learned).
    """

    cost: float
    success: float
    prior_weight: float = 1.0
    costs: list[float] = field(default_factory=list)
    chances: list[float] = field(default_factory=list)

    def observe(self, seconds: float, mass0: float, mass1: float) -> None:
        """A local search ended after ``seconds``; its box held ``mass0`` then ``mass1``."""
        self.costs.append(max(float(seconds), 0.0))
        self.chances.append(detection_chance(mass0, mass1))

    def _mean(self, prior: float, values: list[float]) -> float:
        w = self.prior_weight
        if math.isinf(w) or w + len(values) <= 0:
            return prior
        return (w * prior + sum(values)) / (w + len(values))

    @property
    def stay_cost(self) -> float:
        return self._mean(self.cost, self.costs)

    @property
    def local_success(self) -> float:
        # the planner needs a chance in (0, 1]: a search that saw nothing still might
        return min(max(self._mean(self.success, self.chances), 1e-3), 1.0)
