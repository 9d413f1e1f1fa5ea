"""The acceleration-resolved QP controllers k_σ' and k_q' (paper §IV-A, eq. 5/6).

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
(``blocks.governor``).

In a mode with equality rows (a grasp, a closed chain) the braking capacities of the
collision rows, of σ's position-level inequality rows (also held by the braking barrier) and
of the joint-limit barriers are taken over the constrained motion (``capacity.py``), not
over the box alone: a held object moves only as fast as its holders can move it.

The target rows of a switch σ → σ' are the rows of σ' whose constraints σ lacks. When the QP
fails, the controller brakes (``fallback.py``): a QP with the equality rows of σ and the box
hard (so a held object stays held) and the collision and inequality rows soft (solver
``auto``: DAQP, then PIQP — PIQP alone reported some feasible held-cube QPs infeasible); if
that fails, the equality rows become least squares within the box; only if no solver
answers, q̈ = clip(−q̇/τ) within the box. The steps of the next ``fallback.BRAKE_HOLD_S``
brake as well, without trying the main QP. It never returns NaN and reports what happened.

The QP is put together from row blocks (``blocks``: one unit each for σ's rows, the joint
box, the governor, the collision barrier, the regularisation and the soft target, each
contributing rows or cost terms to a ``blocks.Stack``); ``step`` is a short stacker over them,
and the braking tiers are a choice of which blocks' rows turn soft (``fallback.TIERS``).

This class is the reference implementation. The simulator runs its C mirror by default
(``native_core.NativeCore``, ``native_core()``: the same blocks in ``csrc/step.c``, one call
per decision); ``step`` here is what the tests hold it to.

Cost of a step. Everything that depends only on (σ, kind of target) is
kept in a ``step_plan.StepPlan``: the row selections and, without target equalities (or for k_q'),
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
from .barrier import BrakingBarrier
from .blocks import (
    Block,
    CollisionBarrier,
    EqualityGovernor,
    Governor,
    HardRows,
    JointBox,
    Regularisation,
    SoftTarget,
    Stack,
)
from .capacity import NullSpace
from .collision import CollisionRows
from .drift_observer import DriftObserver
from .fallback import BRAKE_HOLD_S, Fallback
from .limits import AccelerationBounds
from .midpoint import Midpoint
from .native_core import NativeCore, NativeUnavailable
from .qp.select import make_solver
from .rows import ModeRows
from .step_plan import StepPlan, StepPlans
from .targets import Target

__all__ = ["Controller", "StepResult"]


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
        self.dt = 1.0 / spec.rate_hz
        self.rows = ModeRows.from_library(compiled.constraints)
        self.plans = StepPlans(self.rows, self.w_slack)
        self.bounds = AccelerationBounds.from_coordinates(compiled.world.coordinates)
        self.robot = np.array([c.owner != "object" for c in compiled.world.coordinates])
        self.solver = make_solver(solver or spec.solver)
        self.fallback = Fallback(self.nq, self.w_acc, self.w_zero, self.tau, self.bounds.accel,
                                 make_solver("auto"))
        self.brake_hold = max(0, round(BRAKE_HOLD_S / self.dt))
        """Steps that brake after a failed main QP without trying it (``fallback``)."""
        self._brake_left = 0
        self.null_space = NullSpace(self.bounds.accel)
        self.midpoint = Midpoint(self.dt, self.null_space)
        spec_c = compiled.task.collision
        self.margin = spec_c.margin
        tau_c = spec_c.time_constant_s or self.tau
        self.barrier = BrakingBarrier(self.margin, spec_c.activation_distance, tau_c,
                                      self.bounds.accel)
        self.braking_act = self.barrier.activation_braking(compiled.world)
        if collisions is True:
            collisions = CollisionRows(compiled.world, compiled.collisions, compiled.graph,
                                       spec_c.margin, spec_c.activation_distance)
        self.observer = DriftObserver()
        fns = [compiled.mode_function(k) for k in range(len(compiled.graph.modes))]
        self.hard = HardRows(fns, self.plans, self.tau, self.null_space)
        self.collision_block = CollisionBarrier(collisions or None, self.barrier, self.observer,
                                                self.null_space, self.braking_act)
        self.target_block = SoftTarget(self.hard, self.w_slack, self.robot,
                                       np.array([c.wraps for c in compiled.world.coordinates]))
        self.blocks: tuple[Block, ...] = (
            self.hard, JointBox(self.bounds, self.tau, self.null_space), Governor(self.hard),
            EqualityGovernor(self.hard, self.null_space), self.collision_block,
            Regularisation(self.w_acc, self.w_zero, self.tau), self.target_block)
        """In the order they run: each may read what the earlier ones added."""
        self._native: NativeCore | None | bool = None   # False: unavailable here
        self.native_unavailable = ""
        self.last_stack: Stack | None = None
        """The blocks' QP of the last Python step (inspection: its row groups, box, cost)."""

    @property
    def collisions(self) -> CollisionRows | None:
        """The collision rows of the world (None: no collision rows)."""
        return self.collision_block.collisions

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
        self.collision_block.collisions = collisions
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
        self.midpoint.reset()
        self._brake_left = 0
        self.observer.reset()
        self.null_space.reset()
        self.solver.reset()
        self.fallback.reset()
        if self.collisions is not None:
            self.collisions.forget_warm_starts()
        if self._native:
            self._native.reset()

    def evaluate(self, mode: int, q: np.ndarray, qd: np.ndarray, t: float):
        """``(f, J, ḟ, f̈₀, g, G, ġ₀)`` of a mode at the state (views: copy to keep)."""
        return self.hard.evaluate(mode, q, qd, t)

    def plan(self, mode: int, target: Target) -> StepPlan:
        """The cached ``StepPlan`` of mode σ with this kind of target."""
        return self.plans.get(mode, target)

    # ---- one step ------------------------------------------------------------------------
    def step(self, mode: int, target: Target, q: np.ndarray, qd: np.ndarray, t: float
             ) -> StepResult:
        """q̈ for the current mode and target at state (q, q̇, t)."""
        res = self._step(mode, target, q, qd, t)
        self.midpoint.last = (t, res.qdd)
        return res

    def stack(self, mode: int, target: Target, q: np.ndarray, qd: np.ndarray, t: float
              ) -> Stack:
        """The blocks' QP of a step at (q, q̇, t), not solved. It advances what the blocks
        carry from step to step (the drift observer's history), as a step would."""
        qm, qdm, tm = self.midpoint(q, qd, t)
        stack = Stack(mode, target, self.plans.get(mode, target), q, qd, t, qm, qdm, tm)
        for block in self.blocks:
            block.contribute(stack)
        return stack

    def _step(self, mode: int, target: Target, q: np.ndarray, qd: np.ndarray, t: float
              ) -> StepResult:
        holding = self._brake_left > 0 and self.midpoint.follows(t)
        stack = self.last_stack = self.stack(mode, target, q, qd, t)
        sol = None if holding else self.solver.solve(stack.qp())
        if sol is not None and sol.ok:
            qdd, status, backend = sol.x[:self.nq].copy(), "solved", sol.backend
            self._brake_left = 0
        else:
            assert stack.lb is not None and stack.ub is not None
            qdd, status, backend = self.fallback.brake(qd, stack.lb, stack.ub, stack.groups)
            self._brake_left = self._brake_left - 1 if holding else self.brake_hold
        self.collision_block.predicted(qdd)
        coll = stack.groups.get("collision")
        return StepResult(qdd, status, backend, stack.hard_rows, stack.target_rows,
                          0 if coll is None else len(coll.rhs), stack.min_distance)
