"""Choosing a QP backend: ``make_solver("piqp" | "daqp" | "auto")`` and the fallback pair.

``auto`` is DAQP (hot-started, fast) when the ``daqp`` package imports, wrapped in a
:class:`FallbackSolver` whose fallback is PIQP (the reference); without ``daqp`` it is plain
PIQP. The fallback re-solves the *same* QP with PIQP whenever DAQP reports anything but
"solved" or returns a non-finite ``x``; the returned :class:`Solution` then names PIQP as
``backend``, sets ``fallback=True`` and keeps DAQP's status/exit code in
``primary_status``/``primary_code``. The fallback PIQP polishes its answer (exact active-set
solve, see ``piqp_backend``) so that both paths give the same ``x``. An infeasible QP
therefore costs two solves; it is reported as infeasible when either backend certifies it
and neither solves it.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Literal

import numpy as np

from .interface import QPSolver
from .piqp_backend import PiqpSolver
from .problem import QP, Solution

SolverName = Literal["piqp", "daqp", "auto"]


def daqp_available() -> bool:
    """True when the ``daqp`` package imports."""
    try:
        import daqp  # noqa: F401
    except ImportError:
        return False
    return True


class FallbackSolver:
    """Solve with ``primary``; on anything but a finite "solved" answer, re-solve with ``fallback``.

    Counters: ``n_solves`` (calls), ``n_fallbacks`` (calls answered by the fallback).
    """

    def __init__(self, primary: QPSolver, fallback: QPSolver) -> None:
        self.primary = primary
        self.fallback = fallback
        self.name = f"{primary.name}+{fallback.name}"
        self.n_solves = 0
        self.n_fallbacks = 0

    def reset(self) -> None:
        """Reset both backends (counters are kept)."""
        self.primary.reset()
        self.fallback.reset()

    def solve(self, qp: QP) -> Solution:
        """The primary's solution if it is solved and finite, else the fallback's (marked)."""
        self.n_solves += 1
        first = self.primary.solve(qp)
        if first.status == "solved" and np.isfinite(first.x).all():
            return first
        self.n_fallbacks += 1
        second = self.fallback.solve(qp)
        info = dict(second.info)
        info["primary_info"] = first.info
        status = second.status
        if first.status == "infeasible" and second.status == "failed":
            status = "infeasible"  # DAQP's infeasibility certificate stands
        return replace(second, status=status, fallback=True, primary_status=first.status,
                       primary_code=first.code, info=info)


def make_solver(name: SolverName = "auto", **options: object) -> QPSolver:
    """A fresh solver: ``"piqp"``, ``"daqp"`` or ``"auto"`` (DAQP with PIQP fallback).

    ``options`` go to the backend's constructor (for ``auto``: to the DAQP primary).
    """
    if name == "piqp":
        return PiqpSolver(**options)  # type: ignore[arg-type]
    if name == "daqp":
        from .daqp_backend import DaqpSolver

        return DaqpSolver(**options)  # type: ignore[arg-type]
    if name == "auto":
        if not daqp_available():
            return PiqpSolver()
        from .daqp_backend import DaqpSolver

        return FallbackSolver(DaqpSolver(**options), PiqpSolver(polish=True))  # type: ignore[arg-type]
    raise ValueError(f"unknown QP solver {name!r}; expected 'piqp', 'daqp' or 'auto'")
