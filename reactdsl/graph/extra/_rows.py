"""Turning ``lower ≤ x ≤ upper`` bounds into equality and inequality constraints."""

from __future__ import annotations

import casadi as ca

from ..constraint import Constraint


def bounded(name: str, kind: str, values: list[ca.SX], lower: list[float | None],
            upper: list[float | None]) -> list[Constraint]:
    """Rows ``x − v = 0`` where lower = upper, else ``lower − x ≤ 0`` and ``x − upper ≤ 0``."""
    eq, ineq = [], []
    for x, lo, hi in zip(values, lower, upper, strict=True):
        if lo is not None and hi is not None and lo == hi:
            eq.append(x - lo)
            continue
        if lo is not None:
            ineq.append(lo - x)
        if hi is not None:
            ineq.append(x - hi)
    out = []
    src = f"constraint:{kind}"
    if eq:
        out.append(Constraint(name if not ineq else f"{name}/eq", ca.vertcat(*eq), True,
                              source=src))
    if ineq:
        out.append(Constraint(name if not eq else f"{name}/ineq", ca.vertcat(*ineq), False,
                              source=src))
    return out
