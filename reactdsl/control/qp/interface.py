"""The interface every QP backend implements (PIQP, DAQP, the fallback pair)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from .problem import QP, Solution


@runtime_checkable
class QPSolver(Protocol):
    """A stateful QP solver: ``solve(qp)`` may reuse work from the previous call.

    Backends keep their workspace between calls and set up again when ``qp.dims`` changes;
    ``reset()`` drops all kept state (the next solve starts cold).
    """

    name: str

    def solve(self, qp: QP) -> Solution:
        """Solve ``qp``; never raises for numerical trouble, reports it in the status."""
        ...

    def reset(self) -> None:
        """Forget the workspace and any warm-start information."""
        ...
