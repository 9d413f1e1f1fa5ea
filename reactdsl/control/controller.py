"""The acceleration-resolved QP controllers k_σ' and k_q' (paper §IV-A, eq. 5/6; DESIGN §3).

Decision variable x = [q̈, ε] (ε: slacks of the soft target inequalities). With the current
mode σ, Kp = 1/τ², Kd = 2/τ, per step:

    hard, position rows of σ:   J q̈ (= or ≤) −Kp f − Kd ḟ − f̈₀
    hard, velocity rows of σ:   G q̈ (= or ≤) −g/τ − ġ₀
    collision rows:            −J_d q̈ ≤ drift + e − r_k   (d̈ ≥ r_k; e: drift_observer)
    box bounds on q̈:            joint position, velocity and acceleration limits (limits.py)
    soft target, equalities:    w_s ‖J' q̈ − b'‖²  (least squares: no slack, no row)
    soft target, inequalities:  J' q̈ − ε ≤ b',  ε ≥ 0,  cost w_s ‖ε‖²
    k_q':                       w_s ‖q̈_r + Kp (q_r − q'_r) + Kd q̇_r‖² on robot coordinates r
    regularisation:             w_a ‖q̈‖² + w_0 ‖q̈ + q̇/τ‖²  (soft zero velocity)

r_k is the velocity-aware braking barrier of ``barrier.py``: close to the margin the critically
damped d̈ ≥ −(d − m)/τ_c² − 2ḋ/τ_c (τ_c: ``collision.time_constant_s`` or τ), farther away a
bound −ḋ ≤ √(2 a_k (d − m)) on the approach speed, with a_k half of the row's braking
capacity Σ|J_d,i| a_i, so that the rows never ask more deceleration than a_k. Pairs are
active inside ``activation_distance`` and, beyond it, while they could not stop before it
(speed-aware broad phase, ``CollisionRows.rows(braking=...)``). A request above what the
step's box can give the row alone, ĉ_k = Σ max(J_d lb, J_d ub) + drift, is lowered to
0.95 ĉ_k (brake as hard as possible rather than fail).

The target rows of a switch σ → σ' are the rows of σ' whose constraints σ lacks. When the QP
fails, the controller brakes: first a QP with only the equality rows of σ and the box (so a
held object stays held) and the collision rows softened by slacks of weight 10⁴ (solver
``auto``: DAQP, then PIQP — PIQP alone reported some feasible held-cube QPs infeasible), then,
if that fails too, q̈ = clip(−q̇/τ) within the box. It never returns NaN and reports what
happened.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..compiler import CompiledTask
from .barrier import CAPACITY_RESERVE, BrakingBarrier
from .collision import CollisionRows
from .drift_observer import DriftObserver
from .limits import AccelerationBounds
from .qp.problem import QP
from .qp.select import make_solver
from .rows import ModeRows
from .targets import ConfigTarget, ModeTarget, Target

BRAKE_SLACK_WEIGHT = 1e4
"""Weight of collision-row slacks when braking: violation is allowed only when unavoidable."""


@dataclass
class StepResult:
    """One control step: the acceleration and what the solver did."""

    qdd: np.ndarray
    status: str
    """'solved', 'braked' (equality-only QP) or 'clipped' (no QP could be solved)."""
    backend: str
    hard_rows: int
    target_rows: int
    collision_rows: int
    min_distance: float


class Controller:
    """Builds and solves the QP of one step for any target; state-free apart from solver
    workspaces, so one controller serves every action of a policy."""

    def __init__(self, compiled: CompiledTask, *, solver: str | None = None,
                 collisions: CollisionRows | bool = True):
        spec = compiled.task.controller
        self.compiled = compiled
        self.nq = compiled.world.nq
        self.tau = spec.time_constant_s
        self.kp = 1.0 / self.tau**2
        self.kd = 2.0 / self.tau
        self.w_acc = spec.weights.acceleration
        self.w_slack = spec.weights.slack
        self.w_zero = spec.zero_velocity_weight
        self.rows = ModeRows.from_library(compiled.constraints)
        self.bounds = AccelerationBounds.from_coordinates(compiled.world.coordinates)
        self.robot = np.array([c.owner != "object" for c in compiled.world.coordinates])
        self._robot_rows = np.eye(self.nq)[self.robot]
        self.solver = make_solver(solver or spec.solver)
        self.brake_solver = make_solver("auto")
        spec_c = compiled.task.collision
        self.margin = spec_c.margin
        tau_c = spec_c.time_constant_s or self.tau
        self.kp_c, self.kd_c = 1.0 / tau_c**2, 2.0 / tau_c
        self.barrier = BrakingBarrier(self.margin, spec_c.activation_distance, tau_c,
                                      self.bounds.accel)
        self.braking_act = self.barrier.activation_braking(compiled.world)
        if collisions is True:
            collisions = CollisionRows(compiled.world, compiled.collisions, compiled.graph,
                                       spec_c.margin, spec_c.activation_distance)
        self.collisions = collisions or None
        self.observer = DriftObserver()
        self.dt = 1.0 / spec.rate_hz
        self._last: tuple[float, np.ndarray] | None = None
        self._fns = [compiled.mode_function(k) for k in range(len(compiled.graph.modes))]
        self._t = np.zeros(1)

    def reset(self) -> None:
        """Forget the previous step (the state jumped: a new episode or a disturbance)."""
        self._last = None
        self.observer.reset()

    # ---- evaluation ----------------------------------------------------------------------
    def evaluate(self, mode: int, q: np.ndarray, qd: np.ndarray, t: float):
        """``(f, J, ḟ, f̈₀, g, G, ġ₀)`` of a mode at the state (views: copy to keep)."""
        self._t[0] = t
        return self._fns[mode].call_views(q, qd, self._t)

    def _hard(self, mode: int, q, qd, t):
        f, jac, fd, fdd0, g, big_g, gd0 = self.evaluate(mode, q, qd, t)
        b = -self.kp * f.ravel() - self.kd * fd.ravel() - fdd0.ravel()
        bv = -g.ravel() / self.tau - gd0.ravel()
        pos, vel = self.rows.position[mode].equality, self.rows.velocity[mode].equality
        a_rows = np.vstack([jac[pos], big_g[vel]])
        a_rhs = np.concatenate([b[pos], bv[vel]])
        c_rows = np.vstack([jac[~pos], big_g[~vel]])
        c_rhs = np.concatenate([b[~pos], bv[~vel]])
        return a_rows, a_rhs, c_rows, c_rhs

    def _target(self, current: int, target: Target, q, qd, t):
        """(least-squares rows M, rhs m; inequality rows D, rhs e) of the target."""
        n = self.nq
        if isinstance(target, ConfigTarget):
            m_rhs = (-self.kp * (q - target.q) - self.kd * qd)[self.robot]
            return self._robot_rows, m_rhs, np.zeros((0, n)), np.zeros(0)
        assert isinstance(target, ModeTarget)
        if target.mode == current:
            return np.zeros((0, n)), np.zeros(0), np.zeros((0, n)), np.zeros(0)
        prow, vrow = self.rows.target_rows(current, target.mode)
        f, jac, fd, fdd0, g, big_g, gd0 = self.evaluate(target.mode, q, qd, t)
        b = -self.kp * f.ravel() - self.kd * fd.ravel() - fdd0.ravel()
        bv = -g.ravel() / self.tau - gd0.ravel()
        pos = self.rows.position[target.mode].equality
        vel = self.rows.velocity[target.mode].equality
        peq, pin_ = prow[pos[prow]], prow[~pos[prow]]
        veq, vin = vrow[vel[vrow]], vrow[~vel[vrow]]
        m_rows = np.vstack([jac[peq], big_g[veq]])
        m_rhs = np.concatenate([b[peq], bv[veq]])
        d_rows = np.vstack([jac[pin_], big_g[vin]])
        d_rhs = np.concatenate([b[pin_], bv[vin]])
        return m_rows, m_rhs, d_rows, d_rhs

    # ---- one step ------------------------------------------------------------------------
    def _midpoint(self, q: np.ndarray, qd: np.ndarray, t: float):
        """The state half a control period ahead, with the previous step's q̈.

        q̈ is held over a period Δt, so rows evaluated at the start of it leave an error of
        order Δt·f⃛ per step, which the damped dynamics settle at ~Δt·f⃛/(6 Kp) — about 1 mm
        for an arm at 1.5 rad/s at 200 Hz. Evaluating the constraint rows at the midpoint
        makes the held q̈ right on average over the period (second order in Δt). After a
        jump of the state (a new episode, a disturbance) the previous q̈ is not used."""
        last = self._last
        if last is None or not 0.0 < t - last[0] <= 1.5 * self.dt:
            qdd = np.zeros_like(qd)
        else:
            qdd = last[1]
        h = 0.5 * self.dt
        return q + h * qd + 0.5 * h * h * qdd, qd + h * qdd, t + h

    def step(self, mode: int, target: Target, q: np.ndarray, qd: np.ndarray, t: float
             ) -> StepResult:
        """q̈ for the current mode and target at state (q, q̇, t)."""
        res = self._step(mode, target, q, qd, t)
        self._last = (t, res.qdd)
        return res

    def _step(self, mode: int, target: Target, q: np.ndarray, qd: np.ndarray, t: float
              ) -> StepResult:
        n = self.nq
        lb, ub = self.bounds.box(q, qd, self.tau)
        qm, qdm, tm = self._midpoint(q, qd, t)
        a_rows, a_rhs, c_rows, c_rhs = self._hard(mode, qm, qdm, tm)
        min_d, coll = np.inf, 0
        coll_rows, coll_rhs = np.zeros((0, n)), np.zeros(0)
        if self.collisions is not None:
            d, jd, dd, drift = self.collisions.rows(q, qd, t, mode, braking=self.braking_act)
            pairs = self.collisions.last_pairs
            if len(d):
                keep = self.barrier.active(d, jd, dd)
                if not keep.all():
                    d, jd, dd, drift, pairs = d[keep], jd[keep], dd[keep], drift[keep], \
                        pairs[keep]
            coll = len(d)
            if coll:
                min_d = float(np.min(d))
                drift = drift + self.observer.correction(pairs, dd, t)
                coll_rows = -jd
                need = self.barrier.required(d, jd, dd)           # d̈ ≥ need
                cap = np.maximum(jd * lb, jd * ub).sum(axis=1) + drift
                need = np.minimum(need, cap - CAPACITY_RESERVE * np.abs(cap))
                coll_rhs = drift - need
                c_rows = np.vstack([c_rows, coll_rows])
                c_rhs = np.concatenate([c_rhs, coll_rhs])
        m_rows, m_rhs, d_rows, d_rhs = self._target(mode, target, qm, qdm, tm)
        k = d_rows.shape[0]
        # cost: w_a‖q̈‖² + w_0‖q̈ + q̇/τ‖² + w_s‖M q̈ − m‖² + w_s‖ε‖²  (½xᵀHx + gᵀx form)
        h = np.zeros((n + k, n + k))
        h[:n, :n] = 2 * self.w_slack * (m_rows.T @ m_rows)
        h[np.arange(n), np.arange(n)] += 2 * (self.w_acc + self.w_zero)
        h[np.arange(n, n + k), np.arange(n, n + k)] = 2 * self.w_slack
        grad = np.zeros(n + k)
        grad[:n] = 2 * self.w_zero * qd / self.tau - 2 * self.w_slack * (m_rows.T @ m_rhs)
        pad = lambda rows: np.hstack([rows, np.zeros((rows.shape[0], k))])  # noqa: E731
        c_all = np.vstack([pad(c_rows), np.hstack([d_rows, -np.eye(k)])])
        u_all = np.concatenate([c_rhs, d_rhs])
        qp = QP(h, grad, A=pad(a_rows), b=a_rhs, C=c_all, u=u_all,
                lb=np.concatenate([lb, np.zeros(k)]), ub=np.concatenate([ub, np.full(k, np.inf)]))
        sol = self.solver.solve(qp)
        rows = (a_rows.shape[0] + c_rows.shape[0], m_rows.shape[0] + k)
        if coll:
            x = sol.x[:n] if sol.ok else np.zeros(n)
            self.observer.predicted(pairs, -coll_rows @ x + drift)
        if sol.ok:
            return StepResult(sol.x[:n].copy(), "solved", sol.backend, rows[0], rows[1],
                              coll, min_d)
        return self._brake(q, qd, lb, ub, a_rows, a_rhs, coll_rows, coll_rhs, rows, coll, min_d)

    def _brake(self, q, qd, lb, ub, a_rows, a_rhs, coll_rows, coll_rhs, rows, coll, min_d
               ) -> StepResult:
        """The main QP failed: keep the equality rows of σ, and the collision rows as soft
        (slack weight ``BRAKE_SLACK_WEIGHT``), and slow down."""
        n, k = self.nq, coll_rows.shape[0]
        h = np.zeros((n + k, n + k))
        h[np.arange(n), np.arange(n)] = 2 * (self.w_acc + self.w_zero)
        h[np.arange(n, n + k), np.arange(n, n + k)] = 2 * BRAKE_SLACK_WEIGHT
        grad = np.concatenate([2 * self.w_zero * qd / self.tau, np.zeros(k)])
        qp = QP(h, grad, A=np.hstack([a_rows, np.zeros((a_rows.shape[0], k))]), b=a_rhs,
                C=np.hstack([coll_rows, -np.eye(k)]), u=coll_rhs,
                lb=np.concatenate([lb, np.zeros(k)]), ub=np.concatenate([ub, np.full(k, np.inf)]))
        sol = self.brake_solver.solve(qp)
        if sol.ok:
            return StepResult(sol.x[:n].copy(), "braked", sol.backend, rows[0], rows[1], coll,
                              min_d)
        return StepResult(np.clip(-qd / self.tau, lb, ub), "clipped", "none", rows[0], rows[1],
                          coll, min_d)
