"""PIQP (proximal interior point, dense KKT) backend: the reference solver.

PIQP solves

    minimize ½ xᵀPx + cᵀx   s.t.  A x = b,  h_l ≤ G x ≤ h_u,  x_l ≤ x ≤ x_u

which is the :class:`~reactdsl.control.qp.problem.QP` one to one (``P = H``, ``c = g``,
``G = C``, ``h_l = l``, ``h_u = u``, ``x_l = lb``, ``x_u = ub``); ±inf bounds are passed
as they are (PIQP treats them as absent). Its proximal regularisation copes with a
semidefinite ``H`` and with rank-deficient but consistent equality rows.

The ``piqp.DenseSolver`` is set up once per problem size ``(n, me, mi)``; later solves
call ``update(...)`` and ``solve()``. An interior point method has no useful warm start,
so every solve costs about the same number of iterations (8–12 on the controller QPs).
Accuracy. An interior point method stops at a small duality gap, and on these QPs a gap of
``δ`` in the objective leaves ``x`` wrong by up to ``√(2δ/h)`` along directions of curvature
``h`` (1e-3 on accelerations): with PIQP's default gap tolerance (1e-8) the slacks of weakly
active soft rows came out ~1e-4 off the exact optimum on random controller QPs. The defaults
here are therefore tighter (``eps_abs = eps_rel = 1e-10``, duality gap 1e-12 absolute and
relative: ~2–3 more iterations), which brings ``x`` to within ~5e-6. ``polish=True`` adds
an active-set polishing step (as in OSQP): the rows whose multiplier exceeds their slack are
taken as active, the equality-constrained KKT system

    [H  Mᵀ] [x]   [−g]
    [M  0 ] [λ] = [ r ]      (M: equality rows and active rows/bounds, r: their bounds)

is solved (quasi-definite regularisation ``±1e-10`` plus iterative refinement, so duplicated
or dependent rows are fine; rows whose multiplier comes out with the wrong sign are dropped
and the system solved again), and the polished ``x`` is kept only if it is feasible (1e-9)
and its multipliers have the right signs: a KKT point, so ``x`` is exact to rounding.
Otherwise the unpolished ``x`` stays (``Solution.info["polished"]`` says which). It costs a dense
solve in numpy (tens of µs), so it is meant for reference comparisons, not the hot loop.

Status mapping: ``PIQP_SOLVED`` → solved, ``PIQP_PRIMAL_INFEASIBLE`` → infeasible,
everything else (max iterations, numerics, dual infeasible = unbounded, invalid settings)
→ failed.
"""

from __future__ import annotations

import numpy as np
import piqp

from .problem import QP, Solution, failed_solution

_STATUS = {
    piqp.PIQP_SOLVED: "solved",
    piqp.PIQP_PRIMAL_INFEASIBLE: "infeasible",
}


class PiqpSolver:
    """PIQP dense, workspace kept while ``(n, me, mi)`` stays the same.

    Parameters are PIQP settings: ``eps_abs``/``eps_rel`` (termination tolerances on the
    residuals), ``eps_duality_gap`` (absolute and relative), ``max_iter``,
    ``compute_timings`` (fills ``Solution.solve_time_s`` with PIQP's own update + solve time;
    off: NaN); ``polish`` runs the active-set polishing step of the module docstring.
    """

    name = "piqp"

    def __init__(self, eps_abs: float = 1e-10, eps_rel: float = 1e-10,
                 eps_duality_gap: float = 1e-12, max_iter: int = 250,
                 compute_timings: bool = True, polish: bool = False) -> None:
        self.eps_abs = eps_abs
        self.eps_rel = eps_rel
        self.eps_duality_gap = eps_duality_gap
        self.polish = polish
        self.max_iter = max_iter
        self.compute_timings = compute_timings
        self._solver: piqp.DenseSolver | None = None
        self._dims: tuple[int, int, int] | None = None
        self._H: np.ndarray | None = None

    def reset(self) -> None:
        """Drop the PIQP workspace; the next solve sets up again."""
        self._solver = None
        self._dims = None
        self._H = None

    def _setup(self, qp: QP) -> None:
        s = piqp.DenseSolver()
        st = s.settings
        st.eps_abs = self.eps_abs
        st.eps_rel = self.eps_rel
        st.eps_duality_gap_abs = self.eps_duality_gap
        st.eps_duality_gap_rel = self.eps_duality_gap
        st.max_iter = self.max_iter
        st.compute_timings = self.compute_timings
        st.verbose = False
        H = np.asfortranarray(qp.H)
        eq = qp.me > 0
        ineq = qp.mi > 0
        s.setup(H, qp.g,
                np.asfortranarray(qp.A) if eq else None, qp.b if eq else None,
                np.asfortranarray(qp.C) if ineq else None,
                qp.l if ineq else None, qp.u if ineq else None,
                qp.lb, qp.ub)
        self._solver = s
        self._dims = qp.dims
        self._H = qp.H.copy()

    def _update(self, qp: QP) -> None:
        s = self._solver
        assert s is not None
        # Passing P makes PIQP refactor its cost part; skip it when unchanged (the usual case).
        H = None
        if self._H is None or not np.array_equal(self._H, qp.H):
            H = np.asfortranarray(qp.H)
            self._H = qp.H.copy()
        eq = qp.me > 0
        ineq = qp.mi > 0
        s.update(P=H, c=qp.g,
                 A=np.asfortranarray(qp.A) if eq else None, b=qp.b if eq else None,
                 G=np.asfortranarray(qp.C) if ineq else None,
                 h_l=qp.l if ineq else None, h_u=qp.u if ineq else None,
                 x_l=qp.lb, x_u=qp.ub)

    def solve(self, qp: QP) -> Solution:
        """Solve ``qp`` (set up on the first call or a size change, else update)."""
        try:
            if self._solver is None or self._dims != qp.dims:
                self._setup(qp)
            else:
                self._update(qp)
            assert self._solver is not None
            status = self._solver.solve()
        except (ValueError, RuntimeError) as exc:  # bad data rejected by PIQP
            self.reset()
            sol = failed_solution(qp.n, "failed", self.name, -1)
            sol.info["error"] = str(exc)
            return sol
        res = self._solver.result
        info = res.info
        t = float(info.update_time + info.solve_time) if self.compute_timings else float("nan")
        code = int(status.value)
        st = _STATUS.get(status, "failed")
        x = np.array(res.x, dtype=np.float64)
        if st == "solved" and not np.all(np.isfinite(x)):
            st = "failed"
        if st != "solved":
            return failed_solution(qp.n, st, self.name, code, int(info.iter), t)  # type: ignore[arg-type]
        sol = Solution(x=x, status="solved", iterations=int(info.iter), solve_time_s=t,
                       backend=self.name, code=code)
        if self.polish:
            xp = polish(qp, x, res)
            sol.info["polished"] = xp is not None
            if xp is not None:
                sol.x = xp
        return sol


def polish(qp: QP, x: np.ndarray, res: piqp.Result, feas_tol: float = 1e-9,
           reg: float = 1e-10, refine: int = 5) -> np.ndarray | None:
    """Exact solution on the active set guessed from PIQP's primal/dual pair, or None.

    A bound or row counts as active when its multiplier exceeds its slack. Returns the
    polished ``x`` if it is feasible to ``feas_tol`` and all inequality multipliers have
    the right sign (``≥ −feas_tol`` after orientation), else None. Rows whose multiplier
    has the wrong sign (possible when the guessed active set is degenerate: duplicated or
    dependent rows, weakly active bounds) are dropped and the system solved again, at most
    four times.
    """
    n = qp.n
    eye = np.eye(n)
    cx = qp.C @ x
    rows = [qp.A]
    rhs = [qp.b]
    signs = [np.zeros(qp.me)]  # 0: free, +1: upper (λ ≥ 0), −1: lower (λ ≤ 0)
    z_u, z_l = np.asarray(res.z_u), np.asarray(res.z_l)
    z_bu, z_bl = np.asarray(res.z_bu), np.asarray(res.z_bl)
    for M, val, lo, up, zl, zu in ((qp.C, cx, qp.l, qp.u, z_l, z_u),
                                   (eye, x, qp.lb, qp.ub, z_bl, z_bu)):
        if M.shape[0] == 0:
            continue
        with np.errstate(invalid="ignore"):
            act_u = np.isfinite(up) & (zu > up - val)
            act_l = np.isfinite(lo) & (zl > val - lo) & ~act_u
        rows += [M[act_u], M[act_l]]
        rhs += [up[act_u], lo[act_l]]
        signs += [np.ones(int(act_u.sum())), -np.ones(int(act_l.sum()))]
    Mact = np.vstack(rows)
    r = np.concatenate(rhs)
    sg = np.concatenate(signs)
    b_top = -qp.g
    for _ in range(4):  # drop wrong-sign rows (degenerate/duplicated active sets) and retry
        m = Mact.shape[0]
        K = np.zeros((n + m, n + m))
        K[:n, :n] = qp.H
        K[:n, n:] = Mact.T
        K[n:, :n] = Mact
        Kreg = K.copy()
        Kreg[np.arange(n), np.arange(n)] += reg
        Kreg[np.arange(n, n + m), np.arange(n, n + m)] -= reg
        rhs_v = np.concatenate([b_top, r])
        try:
            sol = np.linalg.solve(Kreg, rhs_v)
            for _ in range(refine):
                sol += np.linalg.solve(Kreg, rhs_v - K @ sol)
        except np.linalg.LinAlgError:
            return None
        xp, lam = sol[:n], sol[n:]
        if not np.all(np.isfinite(xp)) or qp.primal_violation(xp) > feas_tol:
            return None
        wrong = lam * sg < -feas_tol
        if not np.any(wrong):
            return xp
        keep = ~wrong
        Mact, r, sg = Mact[keep], r[keep], sg[keep]
    return None
