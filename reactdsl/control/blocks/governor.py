"""Rows that slow down the motion feeding an inequality row's velocity-product term.

For f ≤ 0 the term f̈₀ = q̇ᵀ M q̇ (M the Hessian of f) is the part of f̈ that no q̈ changes;
where it exceeds the share (1 − β) c of the row's capacity c that the barrier's design β c
leaves for it, the row crosses its boundary whatever the QP does (measured on pr2: the
camera cone 1.8e-3 inside, f̈₀ = 1.14 against a capacity of 0.83). Since
d f̈₀/dt = 2 J̇ q̈ + O(|q̇|³) with J̇ = q̇ᵀM, the rows

    2 J̇ q̈ ≤ −(f̈₀ − (1 − β) c)/τ

drive f̈₀ back under (1 − β) c at the rate of the controller's dynamics. J̇ by a forward
difference along the motion, ``(J(q + h q̇, t + h) − J(q, t)) / h``. They are made for the
rows ``HardRows`` marks (within the distance the drift covers in ``GOVERNOR_HORIZON``).
A request is never more than the box allows: the right-hand side is raised to at least
``low + CAPACITY_RESERVE |low|``, low = Σ min(g lb, g ub), as collision rows are clipped.
"""

from __future__ import annotations

import numpy as np

from ..barrier import CAPACITY_RESERVE
from .hard_rows import HardRows, Hot
from .stack import Rows, Stack

GOVERNOR_STEP = 1e-4
"""h (s) of the forward difference J̇ ≈ (J(q + h q̇, t + h) − J(q, t)) / h."""


class Governor:
    def __init__(self, hard: HardRows):
        self.hard = hard

    def rows(self, mode: int, q: np.ndarray, qd: np.ndarray, t: float, hot: Hot) -> Rows:
        """The governor rows of the ``hot`` rows of ``mode`` at (q, q̇, t), unclipped."""
        h = GOVERNOR_STEP
        jac2 = self.hard.evaluate(mode, q + h * qd, qd, t + h)[1][hot.idx]
        g = 2.0 * (jac2 - hot.rows) / h
        return Rows(g, -(hot.drift - hot.allowed) / self.hard.tau)

    def contribute(self, stack: Stack) -> None:
        hot = stack.hot
        if hot is None:
            return
        g_rows, g_rhs = self.rows(stack.mode, stack.qm, stack.qdm, stack.tm, hot)
        low = np.minimum(g_rows * stack.lb, g_rows * stack.ub).sum(axis=1)
        g_rhs = np.maximum(g_rhs, low + CAPACITY_RESERVE * np.abs(low))
        stack.add("governor", Rows(g_rows, g_rhs))
