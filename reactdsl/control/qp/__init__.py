"""The QP layer of the low-level controllers (docs/architecture.md).

    minimize ½ xᵀHx + gᵀx   s.t.  A x = b,  l ≤ C x ≤ u,  lb ≤ x ≤ ub

* :class:`QP`, :class:`Solution` (``problem``): the dense problem and a backend's answer;
* :class:`PiqpSolver` (``piqp_backend``): PIQP dense, the reference;
* ``DaqpSolver`` (``daqp_backend``): DAQP with a kept, hot-started workspace (imported lazily,
  so this package works without ``daqp``);
* :func:`make_solver`, :class:`FallbackSolver` (``select``): ``"piqp" | "daqp" | "auto"``,
  auto = DAQP with PIQP re-solving any step DAQP does not solve.
"""

from __future__ import annotations

from typing import Any

from .interface import QPSolver
from .piqp_backend import PiqpSolver
from .problem import QP, Solution, Status
from .select import FallbackSolver, daqp_available, make_solver

__all__ = ["QP", "Solution", "Status", "QPSolver", "PiqpSolver", "DaqpSolver", "FallbackSolver",
           "make_solver", "daqp_available"]


def __getattr__(name: str) -> Any:
    if name == "DaqpSolver":
        from .daqp_backend import DaqpSolver

        return DaqpSolver
    raise AttributeError(name)
