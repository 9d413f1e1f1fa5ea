"""The QP of one step as the blocks put it together, and the interface of a block.

With n coordinates and the k slacks ε of the soft target inequalities, x = [q̈, ε] and

    min ½ xᵀHx + gᵀx   s.t.   A x = b   (the ``equality`` group),
                              C x ≤ u   (σ's ``inequality``, ``governor``, ``collision``
                                         rows in that order, then the slackened target
                                         rows D q̈ − ε ≤ e),
                              lb ≤ q̈ ≤ ub,  ε ≥ 0.

A block adds named row groups (``Rows`` on the q̈ columns) and cost terms; the cost is kept
as its parts, H = Σ 2 w_i M_iᵀM_i + diag(h) on q̈ and diag(2 w_s) on ε, g = Σ g_i, so a
plan whose cost does not depend on the state keeps H (read-only: DAQP then keeps its
factorisation, ``qp.daqp``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol

import numpy as np

from ..qp.problem import QP
from ..step_plan import StepPlan
from ..targets import Target

INEQUALITY_ORDER = ("inequality", "governor", "collision")
"""The order of the hard inequality groups in C (the C core stacks them alike)."""


class Rows(NamedTuple):
    """Rows ``rows q̈ (= or ≤) rhs`` on the q̈ columns: (m, n) and (m,)."""

    rows: np.ndarray
    rhs: np.ndarray


@dataclass(slots=True)
class Stack:
    """One step's QP being built: the state, the plan, and what the blocks added so far.

    (q, q̇, t) is the state at the start of the period, (q_m, q̇_m, t_m) its midpoint
    (``midpoint.Midpoint``), where the constraint rows are evaluated."""

    mode: int
    target: Target
    plan: StepPlan
    q: np.ndarray
    qd: np.ndarray
    t: float
    qm: np.ndarray
    qdm: np.ndarray
    tm: float
    groups: dict[str, Rows] = field(default_factory=dict)
    """Named row groups: ``equality`` and the inequality groups of ``INEQUALITY_ORDER``."""
    slack_rows: Rows | None = None
    """The target inequalities D q̈ − ε ≤ e (one slack each: ``plan.k`` rows)."""
    lb: np.ndarray | None = None
    ub: np.ndarray | None = None
    grad: np.ndarray | None = None
    diagonal: float = 0.0
    """Σ of the blocks' weights on ‖q̈‖² terms: H gets 2 × this on its q̈ diagonal."""
    least_squares: list[tuple[np.ndarray, float]] = field(default_factory=list)
    """(M, w): cost terms w‖M q̈ − m‖² (their gradients are in ``grad``)."""
    target_rows: int = 0
    min_distance: float = np.inf
    hot: Any = None
    """What ``HardRows`` leaves for the ``Governor`` (``hard_rows.Hot``, or None)."""
    eq_drift: np.ndarray | None = None
    """The velocity products −f̈₀, −ġ₀ of the ``equality`` rows (``EqualityGovernor``)."""

    @property
    def n(self) -> int:
        return len(self.q)

    def add(self, name: str, rows: Rows) -> None:
        """Add the row group ``name`` (``equality`` or one of ``INEQUALITY_ORDER``)."""
        self.groups[name] = rows

    def add_gradient(self, g: np.ndarray) -> None:
        self.grad = g if self.grad is None else self.grad + g

    def inequalities(self) -> Rows:
        """The hard inequality groups stacked in ``INEQUALITY_ORDER``."""
        return stacked(self.groups, INEQUALITY_ORDER, self.n)

    def hessian(self) -> np.ndarray:
        """H of the cost parts (``plan.hessian`` when the plan keeps it)."""
        h = self.plan.hessian
        if h is not None:
            return h
        n, k = self.n, self.plan.k
        h = np.zeros((n + k, n + k))
        for m_rows, w in self.least_squares:
            h[:n, :n] += 2 * w * (m_rows.T @ m_rows)
        h[np.arange(n), np.arange(n)] += 2 * self.diagonal
        if k:
            h[np.arange(n, n + k), np.arange(n, n + k)] = 2 * self.plan.slack_weight
        if self.plan.constant_cost:
            h.flags.writeable = False
            self.plan.hessian = h
        return h

    def qp(self) -> QP:
        """The QP of the step (``QP.trusted``: the blocks made consistent shapes)."""
        n, k = self.n, self.plan.k
        eq = self.groups["equality"]
        hard = self.inequalities()
        grad = self.grad if self.grad is not None else np.zeros(n)
        if k:
            assert self.slack_rows is not None
            mh, width = len(hard.rhs), n + k
            c_all = np.zeros((mh + k, width))
            c_all[:mh, :n] = hard.rows
            c_all[mh:, :n] = self.slack_rows.rows
            c_all[mh:, n:] = self.plan.neg_eye
            u_all = np.concatenate((hard.rhs, self.slack_rows.rhs))
            a_all = np.zeros((len(eq.rhs), width))
            a_all[:, :n] = eq.rows
            grad = np.concatenate((grad, np.zeros(k)))
            lbx = np.concatenate((self.lb, np.zeros(k)))
            ubx = np.concatenate((self.ub, np.full(k, np.inf)))
        else:
            c_all, u_all, a_all, lbx, ubx = hard.rows, hard.rhs, eq.rows, self.lb, self.ub
        return QP.trusted(self.hessian(), grad, a_all, eq.rhs, c_all,
                          _no_lower(len(u_all)), u_all, lbx, ubx)

    @property
    def hard_rows(self) -> int:
        """Rows held hard: equalities and the hard inequality groups."""
        return sum(len(r.rhs) for r in self.groups.values())


def stacked(groups: Mapping[str, Rows], names: tuple[str, ...], n: int) -> Rows:
    """The groups ``names`` (those present) stacked in that order, on n columns."""
    parts = [groups[k] for k in names if k in groups]
    if not parts:
        return Rows(np.zeros((0, n)), np.zeros(0))
    if len(parts) == 1:
        return parts[0]
    return Rows(np.concatenate([p.rows for p in parts]),
                np.concatenate([p.rhs for p in parts]))


class Block(Protocol):
    """One unit of the QP: reads the ``Stack`` (state, plan, what earlier blocks added)
    and adds its rows, bounds or cost terms."""

    def contribute(self, stack: Stack) -> None: ...


_MINUS_INF: dict[int, np.ndarray] = {}


def _no_lower(m: int) -> np.ndarray:
    """−inf (m,), read-only and shared: the lower bounds of the inequality rows."""
    v = _MINUS_INF.get(m)
    if v is None:
        v = _MINUS_INF[m] = np.full(m, -np.inf)
        v.flags.writeable = False
    return v
