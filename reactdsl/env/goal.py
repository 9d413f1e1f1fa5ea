"""The goal set of a task: the tracked mode is a goal mode and every goal-region row holds.

Region rows are the compiled ``goal_region`` function: equality rows hold when |f| ≤ tol,
inequality rows when f ≤ tol, with tol the controller's position tolerance (m or rad).
"""

from __future__ import annotations

import numpy as np

from ..compiler import CompiledTask
from ..sim.state import State


class GoalSet:
    def __init__(self, compiled: CompiledTask):
        lib = compiled.constraints
        self.modes = frozenset(compiled.graph.goal)
        eq = [np.full(lib.constraints[n].rows, lib.constraints[n].equality)
              for n in lib.goal_region]
        self.equality = np.concatenate(eq) if eq else np.zeros(0, bool)
        self.fn = compiled.library["goal_region"] if len(self.equality) else None
        self.tol = compiled.task.controller.tolerance.position
        self._t = np.zeros(1)

    def reached(self, state: State) -> bool:
        if state.mode not in self.modes:
            return False
        if self.fn is None:
            return True
        self._t[0] = state.t
        f = np.asarray(self.fn.call_views(state.q, state.qd, self._t)[0]).ravel()
        return bool(np.all(np.abs(f[self.equality]) <= self.tol)
                    and np.all(f[~self.equality] <= self.tol))
