"""DAQP (dual active set) backend with a kept workspace and hot starts.

DAQP solves

    minimize ½ xᵀHx + fᵀx   s.t.  bl ≤ [x_{0..n-1}; A_d x] ≤ bu,   row types from ``sense``

where the first ``n`` entries of ``bl``/``bu`` are *simple bounds* on the variables (no
matrix row) and the rest belong to the rows of ``A_d``. The :class:`QP` is mapped as

    A_d = [C; A],   bl = [lb; l; b],   bu = [ub; u; b],   sense = [0 … 0 (n + mi); 5 … 5 (me)]

``sense = 5`` (active + immutable) makes a row an equality that never leaves the working
set; ±inf bounds switch a side off. Duplicated rows and rank-deficient but consistent
equality rows are handled by DAQP's own singular-working-set logic (tested).

Hot start. ``daqp.Model`` keeps its workspace between calls. When ``(n, me, mi)`` is
unchanged the backend calls ``Model.update(f=…, A=…, bupper=…, blower=…)`` *without*
``sense``: DAQP then keeps the working set of the previous solve and starts the dual active
set iterations from it, which on a controller step (the same rows, slightly moved) usually
means 0–2 iterations. ``H`` is passed (and refactored) only when it changed. After any
failure the next solve sets the model up afresh (empty working set), so a bad working set
cannot poison later steps. ``hot_start=False`` passes ``sense`` on every update instead
(cold start, workspace memory still reused).

Positive definiteness. DAQP's LDP transformation needs a Cholesky factor of ``H``. The
controller QPs have ``H = diag(1e-3…, 1…)``, which is positive definite, so nothing is
added to them. For a merely semidefinite ``H`` DAQP's automatic proximal-point mode
(``eps_prox < 0``, the default) takes over: it solves a sequence of regularised problems
``½xᵀ(H + εI)x − ε x_kᵀx …`` whose fixed point is the exact solution of the original QP, so
no regularisation bias is left in ``x`` (only more iterations). No regularisation is added
by this module.

``Solution.solve_time_s`` is DAQP's reported ``solve_time`` (the active set iterations);
the LDP update done in ``Model.update`` is not included (DAQP does not time it).
"""

from __future__ import annotations

import daqp
import numpy as np

from .problem import QP, Solution, failed_solution

DAQP_VERSION = "0.11.0"
"""The version this backend was written and tested against."""

EXIT_OPTIMAL = 1
EXIT_SOFT_OPTIMAL = 2
EXIT_INFEASIBLE = -1
_SENSE_EQUALITY = 5  # DAQP_ACTIVE | DAQP_IMMUTABLE

EXITFLAGS = {
    2: "soft optimal", 1: "optimal", -1: "infeasible", -2: "cycling", -3: "unbounded",
    -4: "iteration limit", -5: "nonconvex", -6: "overdetermined initial working set",
    -7: "time limit", -8: "unsupported",
}


class DaqpSolver:
    """DAQP with a kept ``daqp.Model`` workspace, hot-started from the previous working set.

    Parameters: ``hot_start`` (keep the working set between solves), ``primal_tol``,
    ``iter_limit`` and any further DAQP settings in ``settings`` (see ``Model.settings``).
    """

    name = "daqp"

    def __init__(self, hot_start: bool = True, primal_tol: float = 1e-8, iter_limit: int = 1000,
                 settings: dict[str, float] | None = None) -> None:
        self.hot_start = hot_start
        self._settings: dict[str, float] = {"primal_tol": primal_tol, "iter_limit": iter_limit}
        if settings:
            self._settings.update(settings)
        self._model: daqp.Model | None = None
        self._dims: tuple[int, int, int] | None = None
        self._H: np.ndarray | None = None
        self._H_ref: np.ndarray | None = None
        self._sense: np.ndarray | None = None
        # Stacked data, reused between solves of the same size (DAQP copies what it is given).
        self._Ad: np.ndarray | None = None
        self._bu: np.ndarray | None = None
        self._bl: np.ndarray | None = None

    def reset(self) -> None:
        """Drop the workspace; the next solve sets up from an empty working set."""
        self._model = None
        self._dims = None
        self._H = None
        self._H_ref = None

    def _stack(self, qp: QP) -> None:
        n, me, mi = qp.dims
        if self._dims != qp.dims or self._Ad is None:
            self._Ad = np.empty((mi + me, n))
            self._bu = np.empty(n + mi + me)
            self._bl = np.empty(n + mi + me)
            sense = np.zeros(n + mi + me, dtype=np.int32)
            sense[n + mi:] = _SENSE_EQUALITY
            self._sense = sense
        Ad, bu, bl = self._Ad, self._bu, self._bl
        assert Ad is not None and bu is not None and bl is not None
        Ad[:mi] = qp.C
        Ad[mi:] = qp.A
        bu[:n] = qp.ub
        bu[n:n + mi] = qp.u
        bu[n + mi:] = qp.b
        bl[:n] = qp.lb
        bl[n:n + mi] = qp.l
        bl[n + mi:] = qp.b

    def _keep_H(self, H: np.ndarray) -> np.ndarray:
        """Remember ``H`` (a copy: DAQP needs a writable buffer, and the caller may change
        its array); a read-only ``H`` is also remembered by identity, so that passing the
        same read-only array again needs no comparison."""
        self._H = H.copy()
        self._H_ref = None if H.flags.writeable else H
        return self._H

    def _same_H(self, H: np.ndarray) -> bool:
        return H is self._H_ref or (self._H is not None and np.array_equal(self._H, H))

    def _setup(self, qp: QP) -> int:
        self._stack(qp)
        m = daqp.Model()
        m.settings = self._settings
        exitflag, _ = m.setup(self._keep_H(qp.H), qp.g, self._Ad, self._bu, self._bl,
                              self._sense)
        self._model = m
        self._dims = qp.dims
        return int(exitflag)

    def _update(self, qp: QP) -> int:
        m = self._model
        assert m is not None
        self._stack(qp)
        H = None if self._same_H(qp.H) else self._keep_H(qp.H)
        sense = None if self.hot_start else self._sense
        return int(m.update(H=H, f=qp.g, A=self._Ad, bupper=self._bu, blower=self._bl,
                            sense=sense))

    def solve(self, qp: QP) -> Solution:
        """Solve ``qp``: hot-started update when the size is unchanged, else a fresh setup."""
        try:
            if self._model is None or self._dims != qp.dims:
                flag = self._setup(qp)
                setup_ok = flag >= 0
            else:
                flag = self._update(qp)
                setup_ok = flag >= 0
                if not setup_ok:  # e.g. H lost definiteness: retry from scratch once
                    flag = self._setup(qp)
                    setup_ok = flag >= 0
            if not setup_ok:
                self.reset()
                sol = failed_solution(qp.n, "failed", self.name, flag)
                sol.info["error"] = f"DAQP setup/update exitflag {flag}"
                return sol
            assert self._model is not None
            x, _fval, exitflag, info = self._model.solve()
        except (ValueError, TypeError, RuntimeError) as exc:
            self.reset()
            sol = failed_solution(qp.n, "failed", self.name, -100)
            sol.info["error"] = str(exc)
            return sol
        exitflag = int(exitflag)
        iters = int(info["iterations"])
        t = float(info["solve_time"])
        x = np.asarray(x, dtype=np.float64)   # a fresh array from DAQP: no copy needed
        if exitflag == EXIT_OPTIMAL and np.isfinite(x).all():
            return Solution(x=x, status="solved", iterations=iters, solve_time_s=t,
                            backend=self.name, code=exitflag)
        # Anything else: forget the working set so the next step starts clean.
        self.reset()
        status = "infeasible" if exitflag == EXIT_INFEASIBLE else "failed"
        sol = failed_solution(qp.n, status, self.name, exitflag, iters, t)  # type: ignore[arg-type]
        sol.info["exitflag"] = EXITFLAGS.get(exitflag, "unknown")
        return sol
