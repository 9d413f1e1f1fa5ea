"""The collision rows: d̈ ≥ r_k for every active pair, as ``−J_d q̈ ≤ drift + e − r_k``.

Per pair k (``collision.CollisionRows``: broad phase, distances d, witness Jacobians J_d,
ḋ and the velocity-product term ``drift`` = J̇_d q̇), d̈ = J_d q̈ + drift. r_k is the
velocity-aware braking barrier of ``barrier.BrakingBarrier`` with design deceleration
a_k = β c_k, c_k the row's capacity (over the constrained motion in a mode with equality
rows); a request above what the step's box can give the row alone is lowered to it. e is the
drift observer's correction (``drift_observer``): the d̈ the last step predicted against the
one that happened. After the solve, ``predicted`` hands the observer this step's prediction
J_d q̈ + drift.
"""

from __future__ import annotations

import numpy as np

from ..barrier import BrakingBarrier
from ..capacity import NullSpace
from ..collision import CollisionRows
from ..drift_observer import DriftObserver
from .stack import Rows, Stack


class CollisionBarrier:
    def __init__(self, collisions: CollisionRows | None, barrier: BrakingBarrier,
                 observer: DriftObserver, null_space: NullSpace, braking_act: float):
        self.collisions = collisions
        self.barrier = barrier
        self.observer = observer
        self.null_space = null_space
        self.braking_act = braking_act
        self._pending: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def contribute(self, stack: Stack) -> None:
        self._pending = None
        if self.collisions is None:
            return
        ns, t = self.null_space, stack.t
        d, jd, dd, drift = self.collisions.rows(stack.q, stack.qd, t, stack.mode,
                                                braking=self.braking_act)
        pairs = self.collisions.last_pairs
        if not len(d):
            return
        keep, a_k = self.barrier.select(d, jd, dd, ns.capacity(jd) if ns.coupled else None)
        if keep is not None:
            d, jd, dd, drift, pairs = d[keep], jd[keep], dd[keep], drift[keep], pairs[keep]
        if not len(d):
            return
        stack.min_distance = float(d.min())
        drift = drift + self.observer.correction(pairs, dd, t)
        rhs = self.barrier.rhs(d, jd, dd, drift, a_k, stack.lb, stack.ub, ns.coupled)
        stack.add("collision", Rows(-jd, rhs))
        self._pending = (pairs, jd, drift)

    def predicted(self, qdd: np.ndarray) -> None:
        """Tell the observer the d̈ = J_d q̈ + drift this step's q̈ predicts."""
        if self._pending is not None:
            pairs, jd, drift = self._pending
            self.observer.predicted(pairs, jd @ qdd + drift)
            self._pending = None
