"""Rows that slow down the motion whose velocity products σ's equality rows must cancel.

σ's equality rows ask ``A q̈ = b`` (a grasp, a closed chain, a resting object), and b holds
their velocity-product terms b₀ = −f̈₀ = −q̇ᵀMq̇ (−ġ₀ for velocity-level rows), which grow
with the speed squared. When the box ``|q̈| ≤ a`` holds no q̈ with ``A q̈ = b`` any more, no
QP tier can keep the equalities:
the relaxed tier lets the grasp give way (measured on the pr2 safety protocol, episode 45: a
random target swung the held door at 0.84 rad/s with seven arm joints near 1.4 rad/s; the
main and braked QPs failed for 57 steps and the grasp was off by 1.0e-2; only a box twice as
wide made them feasible again).

The share of the box the equalities need is read off the least-norm solution in scaled
coordinates y = q̈ / a (the scaling of ``capacity.NullSpace``): with A_s = A diag(a),

    y* = A_s⁺ b₀        (A_s⁺ from the SVD of A_s, singular values above ``RANK_TOL`` s_max)

(A_s⁺ is ``NullSpace.pinv``, from the SVD that gives the null-space projector, renewed with
it every ``capacity.REFRESH`` steps: it turns as slowly with q as P does.)

|y*_k| is the share of joint k's acceleration bound that cancelling the velocity products
takes, in this least-squares sense (the damping part of b, small while the rows hold, is
left out: at rest no motion can be slowed, and the rows would be empty). Where it exceeds
``SHARE``, the rows

    sign(y*_k) (A_s⁺)_k D q̈ ≤ −(|y*_k| − SHARE)/τ,    D = −2 J̇ (position rows), 0 (velocity)

(d y*/dt ≈ A_s⁺ db₀/dt with db₀/dt ≈ −d f̈₀/dt = −2 J̇ q̈ as in ``governor``, J̇ of the
position equality rows by a forward difference along the motion) drive it back under
``SHARE`` at the rate of the controller's dynamics: they decelerate the motion that feeds
the velocity products before the equalities run out of room. As the ``Governor``'s rows,
a request is never more than the box allows, and the rows join the ``governor`` group, soft
in the braking tiers.
"""

from __future__ import annotations

import numpy as np

from ..barrier import CAPACITY_RESERVE
from ..capacity import NullSpace
from .governor import GOVERNOR_STEP
from .hard_rows import HardRows
from .stack import Rows, Stack

SHARE = 0.5
"""Share of a coordinate's acceleration bound the equality rows may take (|y*_k|) before
governor rows slow the motion down; the barriers' design fraction β leaves the same."""


class EqualityGovernor:
    def __init__(self, hard: HardRows, null_space: NullSpace, share: float = SHARE):
        self.hard = hard
        self.null_space = null_space
        self.share = share

    def share_of_box(self, stack: Stack) -> np.ndarray | None:
        """y* = A_s⁺ b₀ of the step (None: σ has no equality rows)."""
        pinv = self.null_space.pinv
        if pinv is None or stack.eq_drift is None or not len(stack.eq_drift):
            return None
        return pinv @ stack.eq_drift

    def rows(self, stack: Stack) -> Rows | None:
        """The governor rows of the step's equality rows (None: none needed), unclipped."""
        y = self.share_of_box(stack)
        if y is None:
            return None
        eq, pinv = stack.groups["equality"], self.null_space.pinv
        hot = np.flatnonzero(np.abs(y) > self.share)
        if not len(hot):
            return None
        h = GOVERNOR_STEP
        jac2 = self.hard.evaluate(stack.mode, stack.qm + h * stack.qdm, stack.qdm,
                                  stack.tm + h)[1]
        # the group's rows are [J; G] of the plan's equality rows, position rows first
        pos = stack.plan.eq[stack.plan.eq < jac2.shape[0]]
        d_rhs = np.zeros_like(eq.rows)           # db/dt = −2 J̇ q̈ on the position rows
        d_rhs[:len(pos)] = -2.0 * (jac2[pos] - eq.rows[:len(pos)]) / h
        sign = np.sign(y[hot])
        rows = sign[:, None] * (pinv[hot] @ d_rhs)
        return Rows(rows, -(np.abs(y[hot]) - self.share) / self.hard.tau)

    def contribute(self, stack: Stack) -> None:
        g = self.rows(stack)
        if g is None:
            return
        low = np.minimum(g.rows * stack.lb, g.rows * stack.ub).sum(axis=1)
        rhs = np.maximum(g.rhs, low + CAPACITY_RESERVE * np.abs(low))
        old = stack.groups.get("governor")
        if old is not None:
            g = Rows(np.vstack((old.rows, g.rows)), np.concatenate((old.rhs, rhs)))
        else:
            g = Rows(g.rows, rhs)
        stack.add("governor", g)
