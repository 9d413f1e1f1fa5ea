"""What the QP of one (mode σ, kind of target) pair keeps from step to step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rows import ModeRows
from .targets import ConfigTarget, ModeTarget, Target


@dataclass
class StepPlan:
    """Row selections of σ and σ', and the cost's H once built when it is constant.

    Rows index the stacked rows ``[J; G]`` of σ (``eq``, ``ineq``) and of σ' (``t_eq``:
    least squares, ``t_ineq``: with slacks); ``target`` is σ' when it has rows σ lacks (else
    σ' is not evaluated), ``config`` marks k_q'. ``constant_cost``: H does not depend on
    the state (no target equalities, or k_q'); ``Stack.hessian`` then keeps it here,
    read-only. ``neg_eye`` is the −I of the k slack columns."""

    eq: np.ndarray
    ineq: np.ndarray
    target: int | None
    t_eq: np.ndarray
    t_ineq: np.ndarray
    k: int
    config: bool
    constant_cost: bool
    slack_weight: float
    neg_eye: np.ndarray
    hessian: np.ndarray | None = None


class StepPlans:
    """The ``StepPlan`` of every (σ, target kind) pair met so far."""

    def __init__(self, rows: ModeRows, slack_weight: float):
        self.rows = rows
        self.slack_weight = slack_weight
        self.eq_rows = [np.flatnonzero(np.concatenate((p.equality, v.equality)))
                        for p, v in zip(rows.position, rows.velocity, strict=True)]
        """Per mode: the indices of its equality rows in ``[J; G]``."""
        self.pos_ineq = [np.flatnonzero(~lay.equality) for lay in rows.position]
        """Per mode: the indices of its position-level inequality rows."""
        self._plans: dict[tuple[int, int], StepPlan] = {}

    def get(self, mode: int, target: Target) -> StepPlan:
        if isinstance(target, ConfigTarget):
            key: tuple[int, int] = (mode, -1)
        else:
            assert isinstance(target, ModeTarget)
            key = (mode, target.mode)
        plan = self._plans.get(key)
        if plan is None:
            plan = self._plans[key] = self._make(mode, key[1])
        return plan

    def _make(self, mode: int, target: int) -> StepPlan:
        """Selections of σ = ``mode`` and σ' = ``target`` (−1: a configuration target)."""
        rows = self.rows
        pos, vel = rows.position[mode].equality, rows.velocity[mode].equality
        eq = np.concatenate((pos, vel))
        none = np.zeros(0, dtype=int)
        t_mode, t_eq, t_in = None, none, none
        if target >= 0 and target != mode:
            prow, vrow = rows.target_rows(mode, target)
            tpos = rows.position[target].equality
            tvel = rows.velocity[target].equality
            shift = len(tpos)                      # velocity rows follow the position rows
            t_eq = np.concatenate((prow[tpos[prow]], shift + vrow[tvel[vrow]])).astype(int)
            t_in = np.concatenate((prow[~tpos[prow]], shift + vrow[~tvel[vrow]])).astype(int)
            if len(prow) + len(vrow):
                t_mode = target
        k = len(t_in)
        return StepPlan(eq=self.eq_rows[mode], ineq=np.flatnonzero(~eq), target=t_mode,
                        t_eq=t_eq, t_ineq=t_in, k=k, config=target < 0,
                        constant_cost=target < 0 or not len(t_eq),
                        slack_weight=self.slack_weight, neg_eye=-np.eye(k))
