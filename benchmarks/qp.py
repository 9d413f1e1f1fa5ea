"""QP backends on a PR2-like controller QP, as JSON (docs/results.md).

The QP: 23 variables (21 accelerations + 2 slacks), ``H = diag(1e-3…, 1, 1)``, 6 equality
rows, 20 inequality rows (one- and two-sided, some soft rows carrying ``−ε``), box bounds.
A run of ``N`` steps moves every vector and the constraint matrix slightly from step to step
(like consecutive controller steps). Per solve, median µs from Python (``QP`` object
already built; the time of ``solver.solve(qp)``):

* ``piqp``: PIQP dense, workspace kept (update + solve), default tolerances of the backend;
* ``piqp_polished``: the same plus the active-set polish;
* ``daqp_hot``: DAQP, ``update`` without ``sense`` (previous working set kept);
* ``daqp_cold``: DAQP, ``update`` with ``sense`` (empty working set, workspace reused);
* ``daqp_setup``: a fresh ``daqp.Model`` per solve;
* ``auto``: DAQP hot with the PIQP fallback (``make_solver("auto")``).

Also the solvers' own reported times, iterations, and max |x_piqp − x_daqp| over the run
(against polished and unpolished PIQP). Run: ``.venv/bin/python benchmarks/qp.py``
"""

from __future__ import annotations

import json
import platform
import statistics
import time

import numpy as np

from reactdsl.control.qp import QP, PiqpSolver, make_solver
from reactdsl.control.qp.daqp_backend import DAQP_VERSION, DaqpSolver

N = 2000


def pr2_like_sequence(n_steps: int, seed: int = 0) -> list[QP]:
    rng = np.random.default_rng(seed)
    na, ns, me, mi = 21, 2, 6, 20
    n = na + ns
    H = np.diag(np.r_[np.full(na, 1e-3), np.ones(ns)])
    A0 = np.c_[rng.normal(size=(me, na)), np.zeros((me, ns))]
    C0 = np.c_[rng.normal(size=(mi, na)), np.zeros((mi, ns))]
    C0[:4, na] = -1.0
    C0[4:8, na + 1] = -1.0
    dA, dC = rng.normal(size=A0.shape) * 1e-3, rng.normal(size=C0.shape) * 1e-3
    dA[:, na:] = 0.0
    dC[:, na:] = 0.0
    xf = np.r_[rng.uniform(-1, 1, na), np.zeros(ns)]
    g0 = np.r_[1e-3 * rng.normal(0, 5, na), np.zeros(ns)]
    kind = rng.integers(0, 3, mi)
    out = []
    for k in range(n_steps):
        s = np.sin(0.01 * k)
        A, C = A0 + s * dA * 10, C0 + s * dC * 10
        x_k = xf + 0.2 * np.sin(0.02 * k + np.arange(n)) * np.r_[np.ones(na), np.zeros(ns)]
        cx = C @ x_k
        u = np.where(kind != 1, cx + 0.3 + 0.2 * np.cos(0.03 * k + np.arange(mi)), np.inf)
        lo = np.where(kind != 0, cx - 0.5, -np.inf)
        out.append(QP(H=H, g=g0 * (1 + 0.5 * s), A=A, b=A @ x_k, C=C, l=lo, u=u,
                      lb=np.r_[np.full(na, -3.0), np.zeros(ns)],
                      ub=np.r_[np.full(na, 3.0), np.full(ns, np.inf)]))
    return out


def run(solver_factory, qps: list[QP], fresh_each: bool = False) -> dict[str, object]:
    solver = solver_factory()
    wall, inner, iters, xs, statuses = [], [], [], [], []
    for qp in qps:
        if fresh_each:
            solver = solver_factory()
        t0 = time.perf_counter()
        sol = solver.solve(qp)
        wall.append(time.perf_counter() - t0)
        inner.append(sol.solve_time_s)
        iters.append(sol.iterations)
        xs.append(sol.x)
        statuses.append(sol.status)
    return {
        "median_us": 1e6 * statistics.median(wall[10:]),
        "median_solver_us": 1e6 * statistics.median(inner[10:]),
        "mean_iterations": float(np.mean(iters[10:])),
        "n_not_solved": sum(s != "solved" for s in statuses),
        "_x": np.array(xs),
        "_solver": solver,
    }


def main() -> None:
    qps = pr2_like_sequence(N)
    results = {
        "piqp": run(PiqpSolver, qps),
        "piqp_polished": run(lambda: PiqpSolver(polish=True), qps),
        "daqp_hot": run(DaqpSolver, qps),
        "daqp_cold": run(lambda: DaqpSolver(hot_start=False), qps),
        "daqp_setup": run(DaqpSolver, qps, fresh_each=True),
        "auto": run(lambda: make_solver("auto"), qps),
    }
    x_ref, x_raw = results["piqp_polished"]["_x"], results["piqp"]["_x"]
    report: dict[str, object] = {
        "problem": {"n": qps[0].n, "me": qps[0].me, "mi": qps[0].mi, "box": True, "steps": N},
        "machine": platform.processor() or platform.machine(),
        "daqp_version": DAQP_VERSION,
    }
    for name, r in results.items():
        x = r.pop("_x")
        solver = r.pop("_solver")
        if name.startswith("daqp") or name == "auto":
            r["max_abs_dx_vs_piqp_polished"] = float(np.nanmax(np.abs(x - x_ref)))
            r["max_abs_dx_vs_piqp"] = float(np.nanmax(np.abs(x - x_raw)))
        if name == "auto":
            r["n_fallbacks"] = solver.n_fallbacks
        report[name] = r
    report["piqp_polish_rate"] = None
    pol = PiqpSolver(polish=True)
    report["piqp_polish_rate"] = float(np.mean([bool(pol.solve(q).info["polished"]) for q in qps]))
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
