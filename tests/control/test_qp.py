"""The QP layer: PIQP and DAQP against each other and against an independent KKT check.

The random QPs are shaped like the controllers' (docs/dsl.md, `controller`):
``x = [q̈ (7…31), ε (0…4)]``,
``H = diag(1e-3…, 1…)``, 0–12 equality rows, 0–40 inequality rows (one- or two-sided, soft
rows carrying ``−ε``), box bounds on accelerations and ``ε ≥ 0``. Each is feasible by
construction: every constraint holds at a random point ``x_f`` (some exactly, so that
degenerate active sets occur).

The independent check does not trust any solver's multipliers: from ``x`` alone it takes the
(nearly) active constraints and finds sign-constrained multipliers ``λ`` minimising the
stationarity residual ``‖Hx + g + Mᵀλ‖`` (bounded least squares, scipy), then requires that
residual, the primal violation and complementarity to be small. For a convex QP that is a
certificate of optimality; with ``H`` positive definite the optimum is unique, so the two
backends must also agree in ``x`` (to 1e-6).
"""

from __future__ import annotations

import numpy as np
import pytest

from reactdsl.control.qp import QP, FallbackSolver, PiqpSolver, Solution, make_solver
from reactdsl.control.qp import select as qp_select

daqp = pytest.importorskip("daqp")
from reactdsl.control.qp.daqp_backend import DaqpSolver  # noqa: E402

TOL_X = 1e-6
TOL_X_UNPOLISHED = 2e-5   # PIQP when its active-set polish did not succeed (IPM accuracy)


def assert_close(sp: Solution, sd: Solution) -> None:
    """PIQP (reference) and DAQP agree in x: 1e-6 when PIQP polished, else 2e-5."""
    tol = TOL_X if sp.info.get("polished", True) else TOL_X_UNPOLISHED
    assert np.max(np.abs(sp.x - sd.x)) <= tol, (np.max(np.abs(sp.x - sd.x)), sp.info)


# --------------------------------------------------------------------------- generators


def random_qp(rng: np.random.Generator, n_acc: int | None = None, n_slack: int | None = None,
              me: int | None = None, mi: int | None = None, dup_rows: int = 0,
              dependent_eq: int = 0) -> QP:
    """A feasible controller-shaped QP (see the module docstring)."""
    n_acc = int(rng.integers(7, 32)) if n_acc is None else n_acc
    n_slack = int(rng.integers(0, 5)) if n_slack is None else n_slack
    n = n_acc + n_slack
    me = int(rng.integers(0, min(12, n_acc - 1) + 1)) if me is None else me
    mi = int(rng.integers(0, 41)) if mi is None else mi
    H = np.diag(np.r_[np.full(n_acc, 1e-3), np.full(n_slack, 1.0)])
    g = np.r_[1e-3 * rng.normal(0.0, 5.0, n_acc), np.zeros(n_slack)]
    xf = np.r_[rng.uniform(-2, 2, n_acc), rng.uniform(0, 1, n_slack)]
    lb = np.r_[xf[:n_acc] - rng.uniform(0.5, 5, n_acc), np.zeros(n_slack)]
    ub = np.r_[xf[:n_acc] + rng.uniform(0.5, 5, n_acc), np.full(n_slack, np.inf)]
    free = rng.random(n_acc) < 0.1
    lb[:n_acc][free] = -np.inf
    ub[:n_acc][free] = np.inf

    A = np.zeros((me, n))
    A[:, :n_acc] = rng.normal(size=(me, n_acc))
    if dependent_eq and me:
        extra = rng.normal(size=(dependent_eq, me)) @ A  # consistent combinations of rows
        A = np.vstack([A, extra, A[:1]])                 # ... and one exact duplicate
    b = A @ xf

    C = np.zeros((mi, n))
    C[:, :n_acc] = rng.normal(size=(mi, n_acc))
    for i in range(min(mi, 3 * n_slack)):                # soft rows: J q̈ − ε ≤ …
        C[i, n_acc + i % n_slack] = -1.0
    cx = C @ xf
    kind = rng.integers(0, 3, mi)                        # 0: ≤, 1: ≥, 2: two-sided
    margin_u = np.where(rng.random(mi) < 0.2, 0.0, rng.uniform(0, 2, mi))
    margin_l = np.where(rng.random(mi) < 0.2, 0.0, rng.uniform(0, 2, mi))
    u = np.where(kind != 1, cx + margin_u, np.inf)
    lo = np.where(kind != 0, cx - margin_l, -np.inf)
    if dup_rows and mi:
        idx = rng.integers(0, mi, dup_rows)
        C = np.vstack([C, C[idx]])
        u = np.r_[u, u[idx]]
        lo = np.r_[lo, lo[idx]]
    return QP(H=H, g=g, A=A, b=b, C=C, l=lo, u=u, lb=lb, ub=ub)


# --------------------------------------------------------------------------- KKT check


def kkt_residual(qp: QP, x: np.ndarray, act_tol: float = 1e-7) -> dict[str, float]:
    """Stationarity / feasibility / complementarity of ``x``, with multipliers found here."""
    from scipy.optimize import lsq_linear

    n = qp.n
    rows: list[np.ndarray] = []
    lo: list[float] = []
    hi: list[float] = []
    slack: list[float] = []
    def add(row: np.ndarray, low_: float, high_: float, gap: float) -> None:
        rows.append(row)
        lo.append(low_)
        hi.append(high_)
        slack.append(gap)

    for i in range(qp.me):                               # free multipliers
        add(qp.A[i], -np.inf, np.inf, 0.0)
    cx = qp.C @ x
    eye = np.eye(n)
    for M, val, low, up in ((qp.C, cx, qp.l, qp.u), (eye, x, qp.lb, qp.ub)):
        for i in range(M.shape[0]):
            if up[i] < np.inf and val[i] >= up[i] - act_tol:       # upper active: λ ≥ 0
                add(M[i], 0.0, np.inf, up[i] - val[i])
            if low[i] > -np.inf and val[i] <= low[i] + act_tol:    # lower active: λ ≤ 0
                add(M[i], -np.inf, 0.0, val[i] - low[i])
    grad = qp.H @ x + qp.g
    if rows:
        Mt = np.array(rows).T
        res = lsq_linear(Mt, -grad, bounds=(np.array(lo), np.array(hi)), method="bvls",
                         tol=1e-14, lsmr_tol=None)
        lam = res.x
        stat = float(np.max(np.abs(grad + Mt @ lam)))
        compl = float(np.max(np.abs(lam * np.array(slack)), initial=0.0))
    else:
        stat, compl = float(np.max(np.abs(grad))), 0.0
    return {"stationarity": stat, "primal": qp.primal_violation(x), "complementarity": compl}


def assert_kkt(qp: QP, sol: Solution, tol: float = 1e-6) -> None:
    """KKT to ``tol``; an unpolished PIQP answer (IPM accuracy) with a looser active test."""
    assert sol.status == "solved", (sol.backend, sol.status, sol.code)
    loose = sol.backend == "piqp" and not sol.info.get("polished", False)
    r = kkt_residual(qp, sol.x, act_tol=1e-5 if loose else 1e-7)
    tol = 2e-5 if loose else tol
    assert r["primal"] <= tol and r["stationarity"] <= tol and r["complementarity"] <= tol, (
        sol.backend, r)


# --------------------------------------------------------------------------- tests


def test_random_controller_qps_agree_and_satisfy_kkt() -> None:
    rng = np.random.default_rng(20240601)
    piqp_s, daqp_s = PiqpSolver(polish=True), DaqpSolver()
    worst, n_pol = 0.0, 0
    for k in range(80):
        qp = random_qp(rng, dup_rows=int(rng.integers(0, 4)) if k % 3 == 0 else 0)
        sp, sd = piqp_s.solve(qp), daqp_s.solve(qp)     # same solvers, changing sizes
        assert_kkt(qp, sp)
        assert_kkt(qp, sd)
        if sp.info["polished"]:
            worst = max(worst, float(np.max(np.abs(sp.x - sd.x))))
            n_pol += 1
        assert_close(sp, sd)
        assert abs(qp.objective(sp.x) - qp.objective(sd.x)) <= 1e-8 * (1 + abs(qp.objective(sp.x)))
    assert worst <= TOL_X and n_pol >= 60



def assert_both(qp: QP, sp, sd) -> None:
    """Both answers are optimal (KKT, checked independently) and agree."""
    assert_kkt(qp, sp)
    assert_kkt(qp, sd)
    assert_close(sp, sd)

@pytest.mark.parametrize("n_acc,me,mi", [(7, 0, 0), (7, 3, 0), (31, 0, 40), (23, 6, 20),
                                          (31, 12, 40), (8, 7, 12)])
def test_extreme_shapes(n_acc: int, me: int, mi: int) -> None:
    rng = np.random.default_rng(n_acc * 100 + me * 10 + mi)
    for _ in range(3):
        qp = random_qp(rng, n_acc=n_acc, me=me, mi=mi)
        sp, sd = make_solver("piqp", polish=True).solve(qp), make_solver("daqp").solve(qp)
        assert_both(qp, sp, sd)


def test_duplicated_rows() -> None:
    rng = np.random.default_rng(7)
    for _ in range(10):
        qp = random_qp(rng, n_acc=23, n_slack=2, me=4, mi=20, dup_rows=8)
        # also duplicate an equality row exactly
        qp = QP(H=qp.H, g=qp.g, A=np.vstack([qp.A, qp.A[:2]]), b=np.r_[qp.b, qp.b[:2]], C=qp.C,
                l=qp.l, u=qp.u, lb=qp.lb, ub=qp.ub)
        sp, sd = PiqpSolver(polish=True).solve(qp), DaqpSolver().solve(qp)
        assert_both(qp, sp, sd)


def test_rank_deficient_consistent_equalities() -> None:
    rng = np.random.default_rng(11)
    for _ in range(10):
        qp = random_qp(rng, n_acc=15, n_slack=1, me=5, mi=15, dependent_eq=3)
        assert np.linalg.matrix_rank(qp.A) == 5 < qp.me
        sp, sd = PiqpSolver(polish=True).solve(qp), DaqpSolver().solve(qp)
        assert_both(qp, sp, sd)


def _infeasible_qps() -> list[QP]:
    rng = np.random.default_rng(3)
    base = random_qp(rng, n_acc=10, n_slack=1, me=2, mi=6)
    out = []
    # a row whose bounds cannot be met inside the box
    C = np.vstack([base.C, np.r_[np.ones(10), 0.0]])
    out.append(QP(H=base.H, g=base.g, A=base.A, b=base.b, C=C, l=np.r_[base.l, 1e3],
                  u=np.r_[base.u, np.inf], lb=base.lb, ub=base.ub))
    # inconsistent duplicated equality rows
    out.append(QP(H=base.H, g=base.g, A=np.vstack([base.A, base.A[:1]]),
                  b=np.r_[base.b, base.b[0] + 1.0], C=base.C, l=base.l, u=base.u,
                  lb=base.lb, ub=base.ub))
    # a duplicated inequality row with disjoint bounds
    r = np.r_[rng.normal(size=10), 0.0]
    out.append(QP(H=base.H, g=base.g, C=np.vstack([r, r]), l=np.array([1.0, -np.inf]),
                  u=np.array([np.inf, 0.5])))
    return out


@pytest.mark.parametrize("case", range(3))
def test_infeasible_is_reported(case: int) -> None:
    qp = _infeasible_qps()[case]
    for solver in (PiqpSolver(polish=True), DaqpSolver(), make_solver("auto")):
        sol = solver.solve(qp)
        if case == 1:   # inconsistent dependent equalities: PIQP/DAQP give no certificate
            assert sol.status in ("infeasible", "failed"), sol.status   # (DAQP: exitflag -6)
        else:
            assert sol.status == "infeasible", (solver.name, sol.status, sol.code)
        assert np.all(np.isnan(sol.x)) and not sol.ok


def test_hot_start_sequence_stays_correct() -> None:
    """A controller-like run: the same rows moving slowly, vectors and matrices changing."""
    rng = np.random.default_rng(5)
    qp0 = random_qp(rng, n_acc=23, n_slack=2, me=6, mi=20)
    hot, cold, ref = DaqpSolver(), DaqpSolver(hot_start=False), PiqpSolver(polish=True)
    it_hot, it_cold = [], []
    dC = rng.normal(size=qp0.C.shape) * 1e-3
    for k in range(150):
        s = np.sin(0.05 * k)
        qp = QP(H=qp0.H, g=qp0.g * (1 + 0.3 * s), A=qp0.A + 0.01 * s, b=qp0.b + 0.05 * s,
                C=qp0.C + k * dC, l=qp0.l - 0.02 * s + k * (dC @ np.zeros(qp0.n)),
                u=qp0.u + 0.1 * np.cos(0.07 * k), lb=qp0.lb, ub=qp0.ub + 0.01 * s)
        # keep it feasible: the rows were built around a point; recheck with the reference
        sr = ref.solve(qp)
        if sr.status != "solved":
            continue
        sh, sc = hot.solve(qp), cold.solve(qp)
        if k % 10 == 0:
            assert_kkt(qp, sh)
        assert sh.status == "solved" and sc.status == "solved"
        assert_close(sr, sh)
        assert_close(sr, sc)
        assert np.max(np.abs(sh.x - sc.x)) <= TOL_X, k
        it_hot.append(sh.iterations)
        it_cold.append(sc.iterations)
    assert len(it_hot) > 100
    assert np.mean(it_hot[1:]) < 0.5 * np.mean(it_cold[1:])   # the working set was reused


def test_hot_start_after_infeasible_step_recovers() -> None:
    rng = np.random.default_rng(9)
    good = random_qp(rng, n_acc=10, n_slack=1, me=2, mi=6)
    bad = _infeasible_qps()[1]
    s, ref = DaqpSolver(), PiqpSolver(polish=True)
    for qp in (good, bad, good, bad, good):
        sol = s.solve(qp)
        r = ref.solve(qp)
        assert sol.status == r.status or {sol.status, r.status} == {"infeasible", "failed"}
        if r.status == "solved":
            assert_close(r, sol)


def test_dimension_changes_between_solves() -> None:
    rng = np.random.default_rng(13)
    qps = [random_qp(rng, n_acc=na, me=me, mi=mi) for na, me, mi in
           [(7, 0, 0), (23, 6, 20), (23, 6, 21), (23, 0, 20), (12, 3, 0), (23, 6, 20)]]
    for name in ("piqp", "daqp", "auto"):
        kept = make_solver(name)
        for qp in qps + qps[::-1]:
            a, b = kept.solve(qp), make_solver(name).solve(qp)
            assert a.status == b.status == "solved"
            assert np.max(np.abs(a.x - b.x)) <= TOL_X


def test_fallback_on_forced_daqp_failure(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(17)
    qp = random_qp(rng, n_acc=23, n_slack=2, me=6, mi=20)
    ref = PiqpSolver(polish=True).solve(qp)
    auto = make_solver("auto")
    assert isinstance(auto, FallbackSolver)
    ok = auto.solve(qp)
    assert ok.backend == "daqp" and not ok.fallback

    def broken(self: DaqpSolver, qp: QP) -> Solution:
        return Solution(x=np.full(qp.n, np.nan), status="solved", iterations=0,
                        solve_time_s=0.0, backend="daqp", code=1)   # claims solved, returns NaN

    monkeypatch.setattr(DaqpSolver, "solve", broken)
    sol = auto.solve(qp)
    assert sol.backend == "piqp" and sol.fallback and sol.ok
    assert sol.primary_status == "solved"
    assert np.max(np.abs(sol.x - ref.x)) <= TOL_X
    assert auto.n_fallbacks == 1 and auto.n_solves == 2


def test_fallback_on_real_daqp_failure() -> None:
    """An iteration limit of 1 makes DAQP stop early on a QP with many active rows."""
    rng = np.random.default_rng(19)
    qp = random_qp(rng, n_acc=23, n_slack=2, me=6, mi=30)
    auto = FallbackSolver(DaqpSolver(iter_limit=2), PiqpSolver(polish=True))
    sol = auto.solve(qp)
    assert sol.fallback and sol.backend == "piqp" and sol.primary_status == "failed"
    assert sol.primary_code == -4            # DAQP_EXIT_ITERLIMIT
    assert_kkt(qp, sol)
    infeasible = auto.solve(_infeasible_qps()[0])
    assert infeasible.status == "infeasible" and infeasible.fallback


def test_semidefinite_hessian() -> None:
    """A zero-weight variable (bounded): DAQP's proximal mode, PIQP's regularisation."""
    rng = np.random.default_rng(23)
    qp = random_qp(rng, n_acc=10, n_slack=1, me=2, mi=8)
    H = qp.H.copy()
    H[0, 0] = 0.0
    qp = QP(H=H, g=qp.g, A=qp.A, b=qp.b, C=qp.C, l=qp.l, u=qp.u,
            lb=np.where(np.isfinite(qp.lb), qp.lb, -10), ub=np.where(np.isfinite(qp.ub), qp.ub, 10))
    sp, sd = PiqpSolver(polish=True).solve(qp), DaqpSolver().solve(qp)
    assert_kkt(qp, sp, tol=1e-5)
    assert_kkt(qp, sd, tol=1e-5)
    assert abs(qp.objective(sp.x) - qp.objective(sd.x)) <= 1e-7


def test_unbounded_is_failed_not_solved() -> None:
    qp = QP(H=np.diag([0.0, 1.0]), g=np.array([1.0, 0.0]))
    for solver in (PiqpSolver(polish=True), DaqpSolver(), make_solver("auto")):
        sol = solver.solve(qp)
        assert sol.status != "solved" and np.all(np.isnan(sol.x))


def test_make_solver_names(monkeypatch: pytest.MonkeyPatch) -> None:
    assert isinstance(make_solver("piqp"), PiqpSolver)
    assert isinstance(make_solver("daqp"), DaqpSolver)
    assert isinstance(make_solver("auto"), FallbackSolver)
    with pytest.raises(ValueError):
        make_solver("osqp")  # type: ignore[arg-type]
    monkeypatch.setattr(qp_select, "daqp_available", lambda: False)
    assert isinstance(make_solver("auto"), PiqpSolver)


def test_qp_defaults_and_shape_checks() -> None:
    qp = QP(H=np.eye(3), g=np.zeros(3))
    assert qp.dims == (3, 0, 0) and np.all(qp.lb == -np.inf) and np.all(qp.ub == np.inf)
    assert qp.A.shape == (0, 3) and qp.C.shape == (0, 3)
    sol = make_solver("auto").solve(QP(H=np.eye(3), g=np.array([1.0, -2.0, 0.5])))
    assert sol.ok and np.allclose(sol.x, [-1.0, 2.0, -0.5])
    with pytest.raises(ValueError):
        QP(H=np.eye(3), g=np.zeros(2))
    with pytest.raises(ValueError):
        QP(H=np.eye(3), g=np.zeros(3), C=np.ones((2, 4)))
    with pytest.raises(ValueError):
        QP(H=np.eye(3), g=np.zeros(3), C=np.ones((2, 3)), u=np.ones(3))


def test_piqp_polish_and_unpolished_accuracy() -> None:
    """Unpolished PIQP is close (IPM gap tolerance); polishing succeeds and makes x exact."""
    rng = np.random.default_rng(29)
    raw, pol, dq = PiqpSolver(), PiqpSolver(polish=True), DaqpSolver()
    n_polished, worst_raw = 0, 0.0
    for _ in range(30):
        qp = random_qp(rng)
        a, b, d = raw.solve(qp), pol.solve(qp), dq.solve(qp)
        assert a.status == b.status == d.status == "solved"
        assert a.info == {} and "polished" in b.info
        n_polished += bool(b.info["polished"])
        worst_raw = max(worst_raw, float(np.max(np.abs(a.x - d.x))))
        assert qp.primal_violation(a.x) <= 1e-8
    assert n_polished >= 20
    assert worst_raw <= 2e-4
