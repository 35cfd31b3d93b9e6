"""A global planner for hierarchy tests that returns scripted choices, and a choice that moves
to the graph node farthest from the current view."""

from __future__ import annotations

import numpy as np

from genmos.planning.pomdp import Move


class ScriptedPlanner:
    """Returns the given global choices in turn (callables get the planning context)."""

    def __init__(self, choices):
        self.choices = list(choices)

    def plan(self, ctx):
        choice = self.choices.pop(0)
        return choice(ctx) if callable(choice) else choice


def far_node(ctx) -> Move:
    """A move to the graph node farthest from the current view's node."""
    here = ctx.graph.positions[ctx.views.node_of[ctx.current_view]]
    return Move(int(np.argmax(np.linalg.norm(ctx.graph.positions - here, axis=1))))
