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

Where an inequality row's velocity-product term f̈₀ outgrows what the barrier leaves for it,
governor rows ``2 J̇ q̈ ≤ −(f̈₀ − (1 − β) c)/τ`` slow down the motion that feeds it
(``_governor``).

In a mode with equality rows (a grasp, a closed chain) the braking capacities of the
collision rows, of σ's position-level inequality rows (also held by the braking barrier) and
of the joint-limit barriers are taken over the constrained motion (``capacity.py``), not
over the box alone: a held object moves only as fast as its holders can move it.

The target rows of a switch σ → σ' are the rows of σ' whose constraints σ lacks. When the QP
fails, the controller brakes (``fallback.py``): a QP with the equality rows of σ and the box
hard (so a held object stays held) and the collision and inequality rows soft (solver
``auto``: DAQP, then PIQP — PIQP alone reported some feasible held-cube QPs infeasible); if
that fails, the equality rows become least squares within the box; only if no solver
answers, q̈ = clip(−q̇/τ) within the box. It never returns NaN and reports what happened.

This class is the reference implementation. The simulator runs its C mirror by default
(``native_core.NativeCore``, ``native_core()``: the same blocks in ``csrc/step.c``, one call
per decision); ``step`` here is what the tests hold it to.

Cost of a step (issue #4 item 7). Everything that depends only on (σ, kind of target) is
kept in a ``_Plan``: the row selections and, without target equalities (or for k_q'),
H itself, which DAQP then neither compares nor refactors. The box, the collision rows
(broad phase, witness points) and their barrier run in the C kernels of ``native`` where
they build, numpy otherwise (the same formulas; ``tests/control/test_native.py``), and the
QP is handed over without the checks of the ``QP`` constructor (``QP.trusted``). What is
left per step is ~2 evaluations of the compiled mode functions, pinocchio's kinematics,
coal's distances, DAQP and a few dozen small numpy operations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..compiler import CompiledTask
from .barrier import BRAKING_FRACTION, CAPACITY_RESERVE, BrakingBarrier, braking_barrier
from .capacity import NullSpace
from .collision import CollisionRows
from .drift_observer import DriftObserver
from .fallback import Fallback
from .limits import AccelerationBounds
from .native_core import NativeCore, NativeUnavailable
from .qp.problem import QP
from .qp.select import make_solver
from .rows import ModeRows
from .targets import ConfigTarget, ModeTarget, Target

GOVERNOR_HORIZON = 0.5
"""T (s): an inequality row gets governor rows while e < f̈₀ T² (``Controller._governor``)."""
GOVERNOR_STEP = 1e-4
"""h (s) of the forward difference J̇ ≈ (J(q + h q̇, t + h) − J(q, t)) / h."""
_EMPTY = np.zeros(0)
_EMPTY.flags.writeable = False


@dataclass
class _Plan:
    """What the QP of one (mode σ, target) pair keeps from step to step.

    Rows index ``Controller._rows`` of σ (``eq``, ``ineq``) and of σ' (``t_eq``: least
    squares, ``t_ineq``: with slacks); ``target`` is σ' when it has rows σ lacks (else no
    evaluation of σ'), ``config`` marks k_q'. ``hessian`` is H when it does not depend on
    the state (read-only), ``neg_eye`` the −I of the k slack columns."""

    eq: np.ndarray
    ineq: np.ndarray
    target: int | None
    t_eq: np.ndarray
    t_ineq: np.ndarray
    k: int
    hessian: np.ndarray | None
    neg_eye: np.ndarray
    config: bool


@dataclass
class StepResult:
    """One control step: the acceleration and what the solver did."""

    qdd: np.ndarray
    status: str
    """'solved', or what ``fallback.Fallback`` did: 'braked' (equality rows and box hard),
    'relaxed' (the equality rows as least squares within the box), 'clipped'."""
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
        self.fallback = Fallback(self.nq, self.w_acc, self.w_zero, self.tau, self.bounds.accel,
                                 self.brake_solver)
        self.null_space = NullSpace(self.bounds.accel)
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
        self._plans: dict[tuple[int, int], _Plan] = {}
        self._minus_inf: dict[int, np.ndarray] = {}
        self._no_rows = np.zeros((0, self.nq))
        self._no_rows.flags.writeable = False
        self._robot_float = self.robot.astype(float)
        self._n_robot = int(self.robot.sum())
        self._pos_ineq = [np.flatnonzero(~lay.equality) for lay in self.rows.position]
        self._eq_rows = [np.flatnonzero(np.concatenate((p.equality, v.equality)))
                         for p, v in zip(self.rows.position, self.rows.velocity, strict=True)]
        self._native: NativeCore | None | bool = None   # False: unavailable here
        self.native_unavailable = ""

    def native_core(self) -> NativeCore | None:
        """The C core of this controller (``native_core.NativeCore``, built on first use), or
        None where it is unavailable (``REACTDSL_NATIVE=0``, no library, an unsupported
        task: the reason is ``native_unavailable``)."""
        core = self._native
        if core is None:
            try:
                core = self._native = NativeCore(self)
            except NativeUnavailable as exc:
                self.native_unavailable = str(exc)
                core = self._native = False
        return core or None

    def use_collisions(self, collisions: CollisionRows | None) -> None:
        """Replace the collision rows (a changed world: ``sim.obstacles.add_to_controller``).
        Pair ids change, so everything carried from step to step starts afresh, and the
        native core is rebuilt on its next use."""
        self.collisions = collisions
        if self._native:
            self._native.close()
        self._native = None
        self.reset()

    def reset(self) -> None:
        """Forget everything carried from one step to the next (the state jumped: a new
        episode or a disturbance): the previous q̈, the drift observer, the QP solvers' working
        sets (DAQP hot-starts from the last one) and coal's GJK guesses. After a reset the
        steps depend on the state alone, not on what ran before (measured: without the last
        two, the same episode differed by ~1e-31 in q̇ after one decision, then by more)."""
        self._last = None
        self.observer.reset()
        self.null_space.reset()
        self.solver.reset()
        self.fallback.reset()
        if self.collisions is not None:
            self.collisions.forget_warm_starts()
        if self._native:
            self._native.reset()

    # ---- evaluation ----------------------------------------------------------------------
    def evaluate(self, mode: int, q: np.ndarray, qd: np.ndarray, t: float):
        """``(f, J, ḟ, f̈₀, g, G, ġ₀)`` of a mode at the state (views: copy to keep)."""
        fn = self._fns[mode]
        inputs = fn.inputs
        try:
            # the compiled function's own fastest path (``CompiledFunction``: write the input
            # buffers, ``eval``, read the outputs); ``call_views`` also reshapes odd inputs
            inputs[0][...] = q
            inputs[1][...] = qd
            inputs[2][...] = t
        except ValueError:
            self._t[0] = t
            return fn.call_views(q, qd, self._t)
        fn.eval()
        return fn.outputs

    def _rows(self, mode: int, q: np.ndarray, qd: np.ndarray, t: float
              ) -> tuple[np.ndarray, np.ndarray]:
        """All rows of a mode as ``rows q̈ (= or ≤) rhs``: ``[J; G]`` and
        ``[−Kp f − Kd ḟ − f̈₀; −g/τ − ġ₀]`` (fresh arrays, position rows first)."""
        f, jac, fd, fdd0, g, big_g, gd0 = self.evaluate(mode, q, qd, t)
        b = -self.kp * f.ravel() - self.kd * fd.ravel() - fdd0.ravel()
        bv = -g.ravel() / self.tau - gd0.ravel()
        return np.concatenate((jac, big_g)), np.concatenate((b, bv))

    def _hard_rows(self, mode: int, q: np.ndarray, qd: np.ndarray, t: float
                   ) -> tuple[np.ndarray, np.ndarray, tuple | None]:
        """``_rows`` of the current mode σ, with its position-level inequalities f ≤ 0 held
        by the braking barrier (``barrier.braking_barrier`` on e = −f, design deceleration
        β × the row's capacity over the constrained motion): ``J q̈ ≤ −r(−f, −ḟ) − f̈₀``,
        the damped row ``−Kp f − Kd ḟ − f̈₀`` near and beyond the boundary, a bound on the
        approach speed farther inside (a pointing cone approached fast overshot by 0.06 rad
        with the damped row). Sets ``null_space`` from σ's equality rows. The third item:
        the governor rows of those inequalities (``_governor``), or None."""
        f, jac, fd, fdd0, g, big_g, gd0 = self.evaluate(mode, q, qd, t)
        rows = np.concatenate((jac, big_g))
        rhs = np.concatenate((-self.kp * f.ravel() - self.kd * fd.ravel() - fdd0.ravel(),
                              -g.ravel() / self.tau - gd0.ravel()))
        self.null_space.update(rows, key=mode, select=self._eq_rows[mode])
        ineq = self._pos_ineq[mode]
        governor = None
        if len(ineq):
            cap = self.null_space.capacity(rows[ineq])
            a = np.maximum(BRAKING_FRACTION * cap, 1e-3)
            e, drift = -f.ravel()[ineq], fdd0.ravel()[ineq]
            r = braking_barrier(e, -fd.ravel()[ineq], a, self.tau)
            rhs[ineq] = -r - drift
            left = (1.0 - BRAKING_FRACTION) * cap           # what the design leaves for f̈₀
            hot = (drift > left) & (e < drift * GOVERNOR_HORIZON**2)
            if hot.any():
                idx = ineq[hot]
                governor = self._governor(mode, q, qd, t, idx, rows[idx], drift[hot],
                                          left[hot])
        return rows, rhs, governor

    def _governor(self, mode: int, q: np.ndarray, qd: np.ndarray, t: float, idx: np.ndarray,
                  jac: np.ndarray, drift: np.ndarray, allowed: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
        """Rows that slow down the motion feeding an inequality row's velocity-product term.

        For f ≤ 0 the term f̈₀ = q̇ᵀ M q̇ (M the Hessian of f) is the part of f̈ that no q̈
        changes; where it exceeds the share (1 − β) c of the row's capacity c that the
        barrier's design β c leaves for it, the row crosses its boundary whatever the QP does
        (measured on pr2: the camera cone 1.8e-3 inside, f̈₀ = 1.14 against a capacity of
        0.83). Since d f̈₀/dt = 2 J̇ q̈ + O(|q̇|³) with J̇ = q̇ᵀM, the rows
        ``2 J̇ q̈ ≤ −(f̈₀ − (1 − β) c)/τ`` drive f̈₀ back under (1 − β) c at the rate of the
        controller's dynamics (clipped in ``_step`` to what the box allows). J̇ by a forward
        difference along the motion, ``(J(q + h q̇, t + h) − J(q, t)) / h``. They are made for
        rows within the distance the drift covers in ``GOVERNOR_HORIZON`` (e < f̈₀ T²)."""
        h = GOVERNOR_STEP
        jac2 = self.evaluate(mode, q + h * qd, qd, t + h)[1][idx]
        g = 2.0 * (jac2 - jac) / h
        return g, -(drift - allowed) / self.tau

    def _plan(self, mode: int, target: Target) -> _Plan:
        """The cached ``_Plan`` of mode σ with this kind of target."""
        if isinstance(target, ConfigTarget):
            key: tuple[int, int] = (mode, -1)
        else:
            assert isinstance(target, ModeTarget)
            key = (mode, target.mode)
        plan = self._plans.get(key)
        if plan is None:
            plan = self._plans[key] = self._make_plan(mode, key[1])
        return plan

    def _make_plan(self, mode: int, target: int) -> _Plan:
        """Row selections of σ = ``mode`` and σ' = ``target`` (−1: a configuration target),
        and the cost when it does not depend on the state."""
        n = self.nq
        pos, vel = self.rows.position[mode].equality, self.rows.velocity[mode].equality
        eq = np.concatenate((pos, vel))
        none = np.zeros(0, dtype=int)
        t_mode, t_eq, t_in = None, none, none
        if target >= 0 and target != mode:
            prow, vrow = self.rows.target_rows(mode, target)
            tpos = self.rows.position[target].equality
            tvel = self.rows.velocity[target].equality
            shift = len(tpos)                      # velocity rows follow the position rows
            t_eq = np.concatenate((prow[tpos[prow]], shift + vrow[tvel[vrow]])).astype(int)
            t_in = np.concatenate((prow[~tpos[prow]], shift + vrow[~tvel[vrow]])).astype(int)
            if len(prow) + len(vrow):
                t_mode = target
        k = len(t_in)
        hessian = None
        if target < 0 or not len(t_eq):
            # no target equalities, or k_q' (M: the robot rows of the identity): H is the
            # same at every step; kept read-only so the solver may recognise it
            m_rows = self._robot_rows if target < 0 else np.zeros((0, n))
            hessian = self._hessian(m_rows, k)
            hessian.flags.writeable = False
        return _Plan(eq=self._eq_rows[mode], ineq=np.flatnonzero(~eq), target=t_mode,
                     t_eq=t_eq, t_ineq=t_in, k=k, hessian=hessian,
                     neg_eye=-np.eye(k), config=target < 0)

    def _hessian(self, m_rows: np.ndarray, k: int) -> np.ndarray:
        """H of ``w_a‖q̈‖² + w_0‖q̈ + q̇/τ‖² + w_s‖M q̈ − m‖² + w_s‖ε‖²`` (½xᵀHx form)."""
        n = self.nq
        h = np.zeros((n + k, n + k))
        h[:n, :n] = 2 * self.w_slack * (m_rows.T @ m_rows)
        h[np.arange(n), np.arange(n)] += 2 * (self.w_acc + self.w_zero)
        h[np.arange(n, n + k), np.arange(n, n + k)] = 2 * self.w_slack
        return h

    def _no_lower(self, m: int) -> np.ndarray:
        """−inf (m,), read-only and shared: the lower bounds of the inequality rows."""
        v = self._minus_inf.get(m)
        if v is None:
            v = self._minus_inf[m] = np.full(m, -np.inf)
            v.flags.writeable = False
        return v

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
            self.null_space.reset()            # a jump: P of this state, not a kept one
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
        qm, qdm, tm = self._midpoint(q, qd, t)
        plan = self._plan(mode, target)
        rows, rhs, governor = self._hard_rows(mode, qm, qdm, tm)
        ns = self.null_space
        lb, ub = self.bounds.box(q, qd, self.tau,
                                 ns.coordinate_capacity() if ns.coupled else None)
        a_rows, a_rhs = rows[plan.eq], rhs[plan.eq]
        c_rows, c_rhs = rows[plan.ineq], rhs[plan.ineq]
        if governor is not None:
            g_rows, g_rhs = governor
            # never ask a reduction the box cannot give: at most what it allows, as collision
            # rows do
            low = np.minimum(g_rows * lb, g_rows * ub).sum(axis=1)
            g_rhs = np.maximum(g_rhs, low + CAPACITY_RESERVE * np.abs(low))
            c_rows, c_rhs = np.concatenate((c_rows, g_rows)), np.concatenate((c_rhs, g_rhs))
        min_d, coll = np.inf, 0
        coll_rows, coll_rhs = self._no_rows, _EMPTY
        if self.collisions is not None:
            d, jd, dd, drift = self.collisions.rows(q, qd, t, mode, braking=self.braking_act)
            pairs = self.collisions.last_pairs
            if len(d):
                keep, a_k = self.barrier.select(d, jd, dd,
                                                ns.capacity(jd) if ns.coupled else None)
                if keep is not None:
                    d, jd, dd, drift, pairs = d[keep], jd[keep], dd[keep], drift[keep], \
                        pairs[keep]
            coll = len(d)
            if coll:
                min_d = float(d.min())
                drift = drift + self.observer.correction(pairs, dd, t)
                coll_rows = -jd
                coll_rhs = self.barrier.rhs(d, jd, dd, drift, a_k, lb, ub, ns.coupled)
        # soft target: least-squares rows M q̈ ≈ m and slackened rows D q̈ − ε ≤ e
        k = plan.k
        m_count = 0
        if plan.target is not None:
            t_rows, t_rhs = self._rows(plan.target, qm, qdm, tm)
            m_rows, m_rhs = t_rows[plan.t_eq], t_rhs[plan.t_eq]
            d_rows, d_rhs = t_rows[plan.t_ineq], t_rhs[plan.t_ineq]
            m_count = len(plan.t_eq)
        # cost: w_a‖q̈‖² + w_0‖q̈ + q̇/τ‖² + w_s‖M q̈ − m‖² + w_s‖ε‖²  (½xᵀHx + gᵀx form)
        grad = 2 * self.w_zero * qd / self.tau
        if plan.config:
            # M = the robot rows of the identity: Mᵀm is m on the robot coordinates, 0 else
            m_all = -self.kp * (qm - target.q) - self.kd * qdm  # type: ignore[union-attr]
            grad = grad - 2 * self.w_slack * (m_all * self._robot_float)
            m_count = self._n_robot
        elif m_count:
            grad = grad - 2 * self.w_slack * (m_rows.T @ m_rhs)
        h = plan.hessian
        if h is None:
            h = self._hessian(m_rows, k)
        mh = len(c_rows)
        if k:
            width = n + k
            c_all = np.zeros((mh + coll + k, width))
            c_all[:mh, :n] = c_rows
            c_all[mh:mh + coll, :n] = coll_rows
            c_all[mh + coll:, :n] = d_rows
            c_all[mh + coll:, n:] = plan.neg_eye
            u_all = np.concatenate((c_rhs, coll_rhs, d_rhs))
            a_all = np.zeros((len(plan.eq), width))
            a_all[:, :n] = a_rows
            grad = np.concatenate((grad, np.zeros(k)))
            lbx, ubx = np.concatenate((lb, np.zeros(k))), np.concatenate((ub, np.full(k, np.inf)))
        else:
            c_all = np.concatenate((c_rows, coll_rows)) if coll else c_rows
            u_all = np.concatenate((c_rhs, coll_rhs)) if coll else c_rhs
            a_all, lbx, ubx = a_rows, lb, ub
        qp = QP.trusted(h, grad, a_all, a_rhs, c_all, self._no_lower(len(u_all)), u_all,
                        lbx, ubx)
        sol = self.solver.solve(qp)
        ok = sol.ok
        rows_count = (len(plan.eq) + mh + coll, m_count + k)
        if ok:
            qdd, status, backend = sol.x[:n].copy(), "solved", sol.backend
        else:
            soft = np.concatenate((coll_rows, c_rows)) if len(c_rows) else coll_rows
            soft_rhs = np.concatenate((coll_rhs, c_rhs)) if len(c_rows) else coll_rhs
            qdd, status, backend = self.fallback.brake(qd, lb, ub, a_rows, a_rhs, soft, soft_rhs)
        if coll:
            self.observer.predicted(pairs, jd @ qdd + drift)
        return StepResult(qdd, status, backend, rows_count[0], rows_count[1], coll, min_d)
