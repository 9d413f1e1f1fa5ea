"""σ's own rows: the equalities and inequalities of the current mode, held hard.

With Kp = 1/τ², Kd = 2/τ and the mode function's (f, J, ḟ, f̈₀, g, G, ġ₀) at the midpoint:

    position rows:  J q̈ (= or ≤) −Kp f − Kd ḟ − f̈₀        (f̈ = J q̈ + f̈₀)
    velocity rows:  G q̈ (= or ≤) −g/τ − ġ₀                 (ġ = G q̈ + ġ₀)

The position-level inequalities f ≤ 0 are held by the braking barrier (``barrier``, on
e = −f, design deceleration β × the row's capacity over the constrained motion):
``J q̈ ≤ −r(−f, −ḟ) − f̈₀``: the damped row near and beyond the boundary, a bound on the
approach speed farther inside (a pointing cone approached fast overshot by 0.06 rad with
the damped row). A position inequality that the equality rows fix (``NullSpace.capacity``:
no q̈ they allow moves it; a region row of an object resting on a belt) is left free (+∞):
its f̈ is theirs to decide, so held hard it can only make the QP infeasible. That happened
on delta: a box set down 0.49 mm outside its belt region (within the switch tolerance)
failed every main QP of the mode for the rest of the episode. The equality rows set the null
space (``capacity.NullSpace``) that the later blocks' capacities are taken over. Rows whose
f̈₀ outgrows what the barrier leaves for it are handed to the ``Governor`` (``stack.hot``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..barrier import BRAKING_FRACTION, braking_barrier
from ..capacity import NullSpace
from ..step_plan import StepPlans
from .stack import Rows, Stack

GOVERNOR_HORIZON = 0.5
"""T (s): an inequality row gets governor rows while e < f̈₀ T² (``governor.Governor``)."""


class Hot(NamedTuple):
    """Inequality rows whose velocity-product term f̈₀ exceeds what the barrier leaves."""

    idx: np.ndarray
    """Their indices in σ's stacked rows."""
    rows: np.ndarray
    drift: np.ndarray
    """f̈₀ of those rows."""
    allowed: np.ndarray
    """(1 − β) c: the share of the capacity left for f̈₀."""


class HardRows:
    """Evaluates the compiled mode functions and contributes σ's rows."""

    def __init__(self, fns: list, plans: StepPlans, tau: float, null_space: NullSpace):
        self.fns = fns
        self.plans = plans
        self.tau = tau
        self.kp, self.kd = 1.0 / tau**2, 2.0 / tau
        self.null_space = null_space
        self._t = np.zeros(1)

    def evaluate(self, mode: int, q: np.ndarray, qd: np.ndarray, t: float):
        """``(f, J, ḟ, f̈₀, g, G, ġ₀)`` of a mode at the state (views: copy to keep)."""
        fn = self.fns[mode]
        inputs = fn.inputs
        try:
            # the compiled function's own fastest path (``CompiledFunction``: write the input
            # buffers, ``eval``, read the outputs); ``call_views`` also reshapes odd inputs
            inputs[0][...] = q
            inputs[1][...] = qd
            inputs[2][...] = t
        except ValueError:
            self._t[0] = t
            return fn.call_views(q, qd, self._t)
        fn.eval()
        return fn.outputs

    def all_rows(self, mode: int, q: np.ndarray, qd: np.ndarray, t: float) -> Rows:
        """All rows of a mode, damped, no barrier: ``[J; G]`` and
        ``[−Kp f − Kd ḟ − f̈₀; −g/τ − ġ₀]`` (fresh arrays, position rows first)."""
        f, jac, fd, fdd0, g, big_g, gd0 = self.evaluate(mode, q, qd, t)
        b = -self.kp * f.ravel() - self.kd * fd.ravel() - fdd0.ravel()
        bv = -g.ravel() / self.tau - gd0.ravel()
        return Rows(np.concatenate((jac, big_g)), np.concatenate((b, bv)))

    def contribute(self, stack: Stack) -> None:
        mode = stack.mode
        f, jac, fd, fdd0, g, big_g, gd0 = self.evaluate(mode, stack.qm, stack.qdm, stack.tm)
        rows = np.concatenate((jac, big_g))
        rhs = np.concatenate((-self.kp * f.ravel() - self.kd * fd.ravel() - fdd0.ravel(),
                              -g.ravel() / self.tau - gd0.ravel()))
        self.null_space.update(rows, key=mode, select=self.plans.eq_rows[mode])
        ineq = self.plans.pos_ineq[mode]
        if len(ineq):
            fixed = np.zeros(len(ineq), dtype=bool)
            cap = self.null_space.capacity(rows[ineq], fixed)
            a = np.maximum(BRAKING_FRACTION * cap, 1e-3)
            e, drift = -f.ravel()[ineq], fdd0.ravel()[ineq]
            r = braking_barrier(e, -fd.ravel()[ineq], a, self.tau)
            rhs[ineq] = np.where(fixed, np.inf, -r - drift)
            left = (1.0 - BRAKING_FRACTION) * cap           # what the design leaves for f̈₀
            hot = (drift > left) & (e < drift * GOVERNOR_HORIZON**2) & ~fixed
            if hot.any():
                idx = ineq[hot]
                stack.hot = Hot(idx, rows[idx], drift[hot], left[hot])
        plan = stack.plan
        stack.add("equality", Rows(rows[plan.eq], rhs[plan.eq]))
        # their velocity products, −f̈₀ and −ġ₀ (``EqualityGovernor``)
        stack.eq_drift = -np.concatenate((fdd0.ravel(), gd0.ravel()))[plan.eq]
        stack.add("inequality", Rows(rows[plan.ineq], rhs[plan.ineq]))
