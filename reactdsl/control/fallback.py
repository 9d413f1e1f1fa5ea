"""When the main QP fails: braking QPs that keep as much of the mode as can be kept.

The tiers are tried in order; the first one solved gives q̈. Every tier minimises

    w_a ‖q̈‖² + w_0 ‖q̈ + q̇/τ‖² + W ‖s‖²        (slow down; s ≥ 0 the slacks of soft rows)

1. ``braked``: the equality rows A q̈ = b of σ hard (a held object stays held), the box
   [lb, ub] hard, the collision rows and σ's hard inequality rows soft (``S q̈ − s ≤ u``,
   weight W = ``BRAKE_SLACK_WEIGHT``).
2. ``relaxed``: the box hard, the equality rows as least squares of weight
   ``EQUALITY_WEIGHT`` < W. Barriers coupled through a grasp can be infeasible together
   with the equalities although each is feasible alone (measured on pr2: the valve's limit
   barrier and the right wrist's, with the valve held); then the grasp gives way by as
   little as the limits allow. The other order was tried and is worse: with the equalities
   hard and the limit barriers soft, a PR2 arm held its grasp by overshooting a joint limit
   by 0.55 rad, and the soft collision rows let it penetrate by 12 cm.
3. ``clipped``: q̈ = clip(−q̇/τ, lb, ub), only if no solver answered at all.

A failed main QP starts a braking spell: the next ``BRAKE_HOLD_S`` of steps brake too,
without trying the main QP (``Controller``; the C core alike). Without it the steps
alternated solved / braked, the target re-accelerated what the tier had just slowed, and
the motion stayed at the box's edge until no q̈ in the box held σ's equalities (measured
on the pr2 safety protocol, episode 31, door held: 18 alternating steps, then 40
``relaxed`` ones, the grasp off by 3.1e-3; with the spell no ``relaxed`` step and
4.5e-5).

The tiers are a choice of which blocks' row groups stay hard, become least squares or turn
soft (``TIERS``); the soft target is never part of them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .blocks.stack import Rows, stacked
from .qp.interface import QPSolver
from .qp.problem import QP

BRAKE_SLACK_WEIGHT = 1e4
"""W: weight of the soft rows' slacks; violation only where unavoidable."""
BRAKE_HOLD_S = 0.05
"""How long (s) the steps after a failed main QP brake without trying it (10 at 200 Hz)."""
EQUALITY_WEIGHT = 1e2
"""Weight of ‖A q̈ − b‖² in the relaxed tier: W/100, so a soft row given up costs a hundredth
of what the equality it makes room for is off (collisions first, the grasp kept closely)."""


@dataclass(frozen=True)
class Tier:
    """Which of the step's row groups (``blocks.Stack.groups``) a tier keeps how: the box
    is always hard, the soft target is always dropped."""

    status: str
    hard: tuple[str, ...]
    least_squares: tuple[str, ...]
    soft: tuple[str, ...]
    """In this order (the C core stacks them alike)."""


SOFT = ("collision", "inequality", "governor")
TIERS = (Tier("braked", hard=("equality",), least_squares=(), soft=SOFT),
         Tier("relaxed", hard=(), least_squares=("equality",), soft=SOFT))


class Braking(NamedTuple):
    qdd: np.ndarray
    status: str
    """'braked', 'relaxed' or 'clipped' (module docstring)."""
    backend: str


class Fallback:
    """The braking tiers of one controller (its weights, bounds and a solver)."""

    def __init__(self, nq: int, w_acc: float, w_zero: float, tau: float, accel: np.ndarray,
                 solver: QPSolver):
        self.n = nq
        self.w_acc, self.w_zero, self.tau = w_acc, w_zero, tau
        self.accel = np.asarray(accel, dtype=float)
        self.solver = solver

    def reset(self) -> None:
        self.solver.reset()

    def brake(self, qd: np.ndarray, lb: np.ndarray, ub: np.ndarray,
              groups: Mapping[str, Rows]) -> Braking:
        """q̈ from the first tier of ``TIERS`` that solves, over the named row groups
        (``equality``: rows A q̈ = b; the others rows S q̈ ≤ u); a group that is absent has
        no rows."""
        for tier in TIERS:
            sol = self._solve(qd, lb, ub, tier, groups)
            if sol is not None:
                return Braking(sol[0], tier.status, sol[1])
        return Braking(np.clip(-qd / self.tau, lb, ub), "clipped", "none")

    def _solve(self, qd, lo, hi, tier: Tier, groups: Mapping[str, Rows]
               ) -> tuple[np.ndarray, str] | None:
        soft_rows, soft_rhs = stacked(groups, tier.soft, self.n)
        n, k = self.n, len(soft_rows)
        h = np.zeros((n + k, n + k))
        h[np.arange(n), np.arange(n)] = 2 * (self.w_acc + self.w_zero)
        h[np.arange(n, n + k), np.arange(n, n + k)] = 2 * BRAKE_SLACK_WEIGHT
        grad = np.concatenate([2 * self.w_zero * qd / self.tau, np.zeros(k)])
        a_rows, a_rhs = stacked(groups, tier.hard, self.n)
        ls_rows, ls_rhs = stacked(groups, tier.least_squares, self.n)
        if len(ls_rows):
            h[:n, :n] += 2 * EQUALITY_WEIGHT * (ls_rows.T @ ls_rows)
            grad[:n] -= 2 * EQUALITY_WEIGHT * (ls_rows.T @ ls_rhs)
        qp = QP(h, grad, A=np.hstack([a_rows, np.zeros((len(a_rows), k))]), b=a_rhs,
                C=np.hstack([soft_rows, -np.eye(k)]), u=soft_rhs,
                lb=np.concatenate([lo, np.zeros(k)]), ub=np.concatenate([hi, np.full(k, np.inf)]))
        sol = self.solver.solve(qp)
        if not sol.ok:
            return None
        return sol.x[:n].copy(), sol.backend
