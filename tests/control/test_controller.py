"""The QP controller: hard rows are met exactly, failures brake within bounds, DAQP agrees
with PIQP."""

from __future__ import annotations

import numpy as np

from reactdsl.control.blocks.governor import Governor
from reactdsl.control.blocks.hard_rows import Hot
from reactdsl.control.controller import Controller
from reactdsl.control.qp.piqp_backend import PiqpSolver
from reactdsl.control.qp.problem import failed_solution
from reactdsl.control.targets import ConfigTarget, ModeTarget
from reactdsl.graph.checks import nominal_start
from reactdsl.sim.simulator import Simulator
from reactdsl.sim.state import State


def _start(c):
    return nominal_start(c.symbols), np.zeros(c.world.nq)


def test_hard_equality_rows_follow_the_damped_dynamics(lever_compiled) -> None:
    c = lever_compiled
    ctl = Controller(c, collisions=False)
    q, qd = _start(c)
    qd = qd + 0.1
    grasp = next(m.index for m in c.graph.modes if m.held())
    res = ctl.step(c.graph.start, ModeTarget(grasp), q, qd, 0.0)
    assert res.status == "solved"
    # rows are evaluated half a period ahead (no previous q̈ on a first step)
    qm, qdm, tm = q + 0.5 * ctl.dt * qd, qd, 0.5 * ctl.dt
    f, jac, fd, fdd0, *_ = (np.asarray(x).copy() for x in ctl.evaluate(c.graph.start, qm, qdm, tm))
    eq = ctl.rows.position[c.graph.start].equality
    achieved = (jac @ res.qdd + fdd0.ravel())[eq]
    wanted = (-ctl.kp * f.ravel() - ctl.kd * fd.ravel())[eq]
    np.testing.assert_allclose(achieved, wanted, atol=1e-8)


def test_failed_qp_brakes_and_never_returns_nan(lever_compiled, monkeypatch) -> None:
    c = lever_compiled
    ctl = Controller(c)
    q, qd = _start(c)
    qd = qd + 0.5
    monkeypatch.setattr(ctl.solver, "solve",
                        lambda qp: failed_solution(qp.n, "infeasible", "test", -1))
    res = ctl.step(c.graph.start, ConfigTarget(q + 0.3), q, qd, 0.0)
    assert res.status == "braked"
    lb, ub = ctl.bounds.box(q, qd, ctl.tau)
    assert np.all(np.isfinite(res.qdd))
    assert np.all(res.qdd >= lb - 1e-9) and np.all(res.qdd <= ub + 1e-9)
    # braking slows the robot down
    assert np.dot(res.qdd[:6], qd[:6]) < 0
    monkeypatch.setattr(ctl.fallback.solver, "solve",
                        lambda qp: failed_solution(qp.n, "failed", "test", -1))
    res = ctl.step(c.graph.start, ConfigTarget(q + 0.3), q, qd, 0.0)
    assert res.status == "clipped"
    assert np.all(np.isfinite(res.qdd))
    assert np.all(res.qdd >= lb - 1e-9) and np.all(res.qdd <= ub + 1e-9)


def test_daqp_agrees_with_polished_piqp_along_a_run(lever_compiled) -> None:
    c = lever_compiled
    fast = Controller(c, solver="daqp")
    ref = Controller(c, solver="piqp")
    ref.solver = PiqpSolver(polish=True)
    q, qd = _start(c)
    sim = Simulator(c, Controller(c), State(q, qd, 0.0, c.graph.start))
    grasp = next(m.index for m in c.graph.modes if m.held())
    worst, compared = 0.0, 0
    for k in range(400):
        s = sim.state
        target = ModeTarget(grasp) if k < 300 else ConfigTarget(s.q + 0.2)
        a = fast.step(s.mode, target, s.q, s.qd, s.t)
        b = ref.step(s.mode, target, s.q, s.qd, s.t)
        if a.status == b.status == "solved":
            worst = max(worst, float(np.abs(a.qdd - b.qdd).max()))
            compared += 1
        sim.step(target)
    assert compared > 300
    assert worst < 1e-6


def test_governor_rows_are_the_growth_of_the_velocity_product_term(lever_compiled) -> None:
    # d f̈₀/dt = 2 J̇ q̈ + O(|q̇|³): the governor's row g must give the change of f̈₀ when q̇
    # moves along v, (f̈₀(q̇ + εv) − f̈₀(q̇)) / ε → 2 J̇ v
    c = lever_compiled
    ctl = Controller(c, collisions=False)
    grasp = next(m.index for m in c.graph.modes if m.held())
    ineq = ctl.plans.pos_ineq[grasp]
    assert len(ineq)
    rng = np.random.default_rng(4)
    q, qd = _start(c)
    q = q + rng.normal(0.0, 0.2, len(q))
    qd = rng.normal(0.0, 0.5, len(q))
    v = rng.normal(0.0, 1.0, len(q))
    f, jac, fd, fdd0 = (np.array(x) for x in ctl.evaluate(grasp, q, qd, 0.0)[:4])
    hot = Hot(ineq, jac[ineq], fdd0.ravel()[ineq], np.zeros(len(ineq)))
    g, rhs = Governor(ctl.hard).rows(grasp, q, qd, 0.0, hot)
    eps = 1e-6
    up = np.array(ctl.evaluate(grasp, q, qd + eps * v, 0.0)[3]).ravel()[ineq]
    np.testing.assert_allclose(g @ v, (up - fdd0.ravel()[ineq]) / eps, rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose(rhs, -fdd0.ravel()[ineq] / ctl.tau)
