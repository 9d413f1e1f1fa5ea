"""The soft target of a controller: the rows of σ' (k_σ') or a configuration q' (k_q').

k_σ': the rows of σ' whose constraints σ lacks (``rows.ModeRows.target_rows``), at the
midpoint, damped as ``HardRows.all_rows`` makes them:

    equalities:    w_s ‖M q̈ − m‖²              (least squares: no slack, no row)
    inequalities:  D q̈ − ε ≤ e,  ε ≥ 0,  cost w_s ‖ε‖²   (one slack each)

k_q': w_s ‖q̈_r + Kp (q_r − q'_r) + Kd q̇_r‖² on the robot coordinates r (objects move only
through constraints); for an unbounded angle q_r − q'_r is taken modulo 2π, in [−π, π]
(``targets.config_error``). In ½xᵀHx + gᵀx form a least-squares term adds 2 w_s MᵀM to H and
−2 w_s Mᵀm to g.
"""

from __future__ import annotations

import numpy as np

from ..targets import ConfigTarget, config_error
from .hard_rows import HardRows
from .stack import Rows, Stack


class SoftTarget:
    def __init__(self, hard: HardRows, w_slack: float, robot: np.ndarray, wrap: np.ndarray):
        self.hard = hard
        self.w_slack = w_slack
        self.robot_float = robot.astype(float)
        self.wrap = np.asarray(wrap, dtype=bool)
        self.wrap_float = self.wrap.astype(float)
        self.robot_rows = np.eye(len(robot))[robot]
        self.kp, self.kd = hard.kp, hard.kd

    def contribute(self, stack: Stack) -> None:
        plan, w = stack.plan, self.w_slack
        if plan.config:
            target = stack.target
            assert isinstance(target, ConfigTarget)
            # M = the robot rows of the identity: Mᵀm is m on the robot coordinates, 0 else
            m_all = -self.kp * config_error(stack.qm, target.q, self.wrap) \
                - self.kd * stack.qdm
            stack.add_gradient(-(2 * w * (m_all * self.robot_float)))
            stack.least_squares.append((self.robot_rows, w))
            stack.target_rows = len(self.robot_rows)
        elif plan.target is not None:
            t_rows, t_rhs = self.hard.all_rows(plan.target, stack.qm, stack.qdm, stack.tm)
            stack.slack_rows = Rows(t_rows[plan.t_ineq], t_rhs[plan.t_ineq])
            if len(plan.t_eq):
                m_rows, m_rhs = t_rows[plan.t_eq], t_rhs[plan.t_eq]
                stack.add_gradient(-(2 * w * (m_rows.T @ m_rhs)))
                stack.least_squares.append((m_rows, w))
            stack.target_rows = len(plan.t_eq) + plan.k
