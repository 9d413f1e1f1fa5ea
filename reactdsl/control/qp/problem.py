"""The dense QP of the low-level controllers and the result of solving it.

A :class:`QP` is

    minimize    ½ xᵀ H x + gᵀ x
    subject to  A x = b                      (me equality rows)
                l ≤ C x ≤ u                  (mi inequality rows, one- or two-sided)
                lb ≤ x ≤ ub                  (box bounds on single variables)

with ``H`` (n×n) symmetric positive semidefinite. For the controllers (docs/architecture.md),
``x = [q̈, ε]``: accelerations followed by the slacks of the soft target rows, ``H`` diagonal
(1e-3 on accelerations, 1.0 on slacks), single-joint acceleration limits as box bounds and
``ε ≥ 0`` as the slacks' lower bound.

Missing parts mean "no such constraint": ``A``/``C`` default to 0×n matrices, a bound of
``-inf``/``+inf`` switches that side off (``l = -inf`` is a one-sided ``C x ≤ u`` row). All
arrays are float64; the constructor only converts and checks shapes (cheap enough to build
one ``QP`` per controller step).

A :class:`Solution` carries the primal ``x`` (all NaN unless ``status == "solved"``, so that
a failed solve can never pass for an answer), the status, the solver's iteration count, the
time the solver itself reports, and which backend answered.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

Status = Literal["solved", "infeasible", "failed"]
"""``solved``: optimal to the backend's tolerances; ``infeasible``: the backend certified
primal infeasibility; ``failed``: anything else (iteration limit, numerics, unbounded, non-finite
output)."""

FloatArray = NDArray[np.float64]


def _vector(v: ArrayLike | None, size: int, fill: float, name: str) -> FloatArray:
    if v is None:
        return np.full(size, fill)
    out = np.asarray(v, dtype=np.float64).reshape(-1)
    if out.shape[0] != size:
        raise ValueError(f"{name} has length {out.shape[0]}, expected {size}")
    return out


def _matrix(M: ArrayLike | None, n: int, name: str) -> FloatArray:
    if M is None:
        return np.zeros((0, n))
    out = np.asarray(M, dtype=np.float64)
    if out.ndim == 1 and out.size == 0:
        return np.zeros((0, n))
    if out.ndim != 2 or out.shape[1] != n:
        raise ValueError(f"{name} has shape {out.shape}, expected (rows, {n})")
    return out


@dataclass
class QP:
    """``min ½xᵀHx + gᵀx  s.t.  Ax = b,  l ≤ Cx ≤ u,  lb ≤ x ≤ ub`` (dense, float64).

    Shapes: ``H`` n×n, ``g`` n, ``A`` me×n, ``b`` me, ``C`` mi×n, ``l``/``u`` mi,
    ``lb``/``ub`` n; ``me`` and ``mi`` may be 0. Omitted bounds are ±inf.
    """

    H: FloatArray
    g: FloatArray
    A: FloatArray = None  # type: ignore[assignment]
    b: FloatArray = None  # type: ignore[assignment]
    C: FloatArray = None  # type: ignore[assignment]
    l: FloatArray = None  # type: ignore[assignment]  # noqa: E741
    u: FloatArray = None  # type: ignore[assignment]
    lb: FloatArray = None  # type: ignore[assignment]
    ub: FloatArray = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        self.H = np.asarray(self.H, dtype=np.float64)
        n = self.H.shape[0]
        if self.H.shape != (n, n):
            raise ValueError(f"H has shape {self.H.shape}, expected square")
        self.g = _vector(self.g, n, 0.0, "g")
        self.A = _matrix(self.A, n, "A")
        self.b = _vector(self.b, self.A.shape[0], 0.0, "b")
        self.C = _matrix(self.C, n, "C")
        mi = self.C.shape[0]
        self.l = _vector(self.l, mi, -np.inf, "l")
        self.u = _vector(self.u, mi, np.inf, "u")
        self.lb = _vector(self.lb, n, -np.inf, "lb")
        self.ub = _vector(self.ub, n, np.inf, "ub")

    @classmethod
    def trusted(cls, H: FloatArray, g: FloatArray, A: FloatArray, b: FloatArray,
                C: FloatArray, l: FloatArray, u: FloatArray,  # noqa: E741
                lb: FloatArray, ub: FloatArray) -> QP:
        """A QP from arrays that already have the right dtype (float64) and shapes, without
        the conversions and checks of the constructor (~15 µs per controller step). For
        callers that build every array themselves (the controller); the arrays are used as
        they are, not copied."""
        qp = cls.__new__(cls)
        qp.H, qp.g, qp.A, qp.b, qp.C, qp.l, qp.u, qp.lb, qp.ub = H, g, A, b, C, l, u, lb, ub
        return qp

    @property
    def n(self) -> int:
        """Number of variables."""
        return self.H.shape[0]

    @property
    def me(self) -> int:
        """Number of equality rows."""
        return self.A.shape[0]

    @property
    def mi(self) -> int:
        """Number of inequality rows."""
        return self.C.shape[0]

    @property
    def dims(self) -> tuple[int, int, int]:
        """``(n, me, mi)``: the backends set up again when this changes."""
        return self.H.shape[0], self.A.shape[0], self.C.shape[0]

    def objective(self, x: ArrayLike) -> float:
        """``½ xᵀHx + gᵀx``."""
        x = np.asarray(x, dtype=np.float64)
        return float(0.5 * x @ self.H @ x + self.g @ x)

    def primal_violation(self, x: ArrayLike) -> float:
        """Largest constraint violation at ``x`` (0 when feasible, inf if x is not finite)."""
        x = np.asarray(x, dtype=np.float64)
        if not np.all(np.isfinite(x)):
            return float("inf")
        parts = [np.zeros(1), np.abs(self.A @ x - self.b)]
        cx = self.C @ x
        parts += [self.l - cx, cx - self.u, self.lb - x, x - self.ub]
        return float(max(np.max(p, initial=0.0) for p in parts))


@dataclass
class Solution:
    """The answer of one backend to one :class:`QP`.

    ``x`` is the primal solution when ``status == "solved"`` and all NaN otherwise.
    ``solve_time_s`` is the time the solver reports for itself (not the Python overhead;
    NaN when the backend does not report one). ``backend`` names the solver that produced
    this answer; ``fallback`` is true when it came from the fallback after the primary
    backend (``primary_status``, ``primary_code``) failed.
    """

    x: FloatArray
    status: Status
    iterations: int
    solve_time_s: float
    backend: str
    code: int = 0
    """The backend's own exit code (PIQP status value, DAQP exitflag)."""
    fallback: bool = False
    primary_status: Status | None = None
    primary_code: int | None = None
    info: dict[str, object] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """``status == "solved"`` and ``x`` finite."""
        return self.status == "solved" and bool(np.isfinite(self.x).all())


def failed_solution(n: int, status: Status, backend: str, code: int, iterations: int = 0,
                    solve_time_s: float = float("nan")) -> Solution:
    """A :class:`Solution` with ``x`` all NaN (what every backend returns unless solved)."""
    return Solution(x=np.full(n, np.nan), status=status, iterations=iterations,
                    solve_time_s=solve_time_s, backend=backend, code=code)
