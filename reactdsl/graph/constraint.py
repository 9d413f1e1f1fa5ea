"""A constraint of the graph: rows of CasADi expressions with their sense.

Position level: ``f(q, t) = 0`` (equality) or ``f(q, t) ≤ 0`` (inequality). Velocity level:
``g(q, q̇, t) = 0`` or ``≤ 0``, affine in q̇ (paper eq. 2, held with first-order dynamics).
``bounds`` marks rows that are plain bounds on one coordinate (joint limits): the controller
turns them into box bounds on q̈ instead of QP rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import casadi as ca

Level = Literal["position", "velocity"]


@dataclass(frozen=True)
class Constraint:
    """``rows`` expressions named ``name``; ``equality`` says = 0 (True) or ≤ 0 (False)."""

    name: str
    expr: ca.SX
    equality: bool
    level: Level = "position"
    source: str = ""
    """Where it comes from: 'placement', 'grasp', 'limits', 'loop', 'constraint:<kind>'."""
    bounds: tuple[tuple[int, float, int], ...] = ()
    """For limit rows: (coordinate index, bound, sign) with row = sign·(q_i − bound) ≤ 0."""

    @property
    def rows(self) -> int:
        return int(self.expr.numel())
