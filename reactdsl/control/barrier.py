"""Velocity-aware collision barrier: what a collision row asks of d̈ (docs/architecture.md).

The critically damped row ``d̈ ≥ −(d − m)/τ² − 2ḋ/τ`` asks for a deceleration that grows
linearly with the approach speed, while what the arm can deliver along the normal is
bounded; a pair entering the activation distance at 1.5 m/s needs far more than the box
bounds give, the QP fails and the bodies penetrate. This module replaces it by a barrier on
the approach speed that the braking capacity can always honour (a control barrier function
with a braking-distance profile).

Notation, per active pair k: e = d − m (distance above the margin, m), ḋ (m/s), J_d (1 × nq),
a the joint acceleration bounds, τ_b the collision time constant (``collision.time_constant_s``
or the controller's τ).

Braking capacity and design deceleration::

    c_k = Σ_i |J_d,ki| a_i          (the largest d̈ the box |q̈| ≤ a can give the row alone)
    a_k = β c_k,   β = BRAKING_FRACTION

so the rows of several pairs, the mode's hard rows and the drift share the rest. In a mode
with equality rows (a grasp, a closed chain) c_k is instead the capacity over the
constrained motion (``capacity.NullSpace``; ``select(capacity=…)``, ``rhs(coupled=True)``): the box
overstates what a held object's row can get (measured on delta: 15.9 against 5.07 m/s²).

Speed profile and barrier. With δ = a_k τ_b² / 2,

    φ(e) = √(2 a_k (e + δ)) − √(2 a_k δ)   (e ≥ 0),      φ(e) = e / τ_b   (e < 0)
    h    = ḋ + φ(e) ≥ 0                                 (approach speed −ḋ ≤ φ(e))

φ is C¹ (φ'(0) = 1/τ_b): near the margin (e ≪ δ) it is the first-order profile ḋ ≥ −e/τ_b,
far from it the braking-distance profile −ḋ ≤ √(2 a_k e) of a body that decelerates at a_k.
The row asks ḣ ≥ −λ h with λ = 1/τ_b:

    d̈ ≥ r_k = −λ (ḋ + φ(e)) − φ'(e) ḋ,      φ'(e) = a_k / √(2 a_k (e + δ))  (e ≥ 0), 1/τ_b

- For e < 0 (and, to first order, for 0 ≤ e ≪ δ) r_k = −e/τ_b² − 2ḋ/τ_b: the old critically
  damped row, so close to the margin nothing changes.
- On the boundary h = 0 the row asks r_k = φ'(e) φ(e) ≤ a_k: never more than the design
  deceleration, however fast the pair approaches — the set h ≥ 0 is kept by a bounded
  deceleration, so the rows stay feasible (invariance of {h ≥ 0} when a_k is available).
- Inside (h > 0) the row is looser than the old one when moving fast far away.

Activation. A pair must have a row as soon as it could need braking: besides ``e < D − m``
(D: ``activation_distance``), a row is active while its stopping distance reaches the
activation zone, ``e < D − m + ḋ⁻²/(2 a_k) + ḋ⁻ Δ`` (ḋ⁻ = max(−ḋ, 0), Δ = SPEED_HORIZON).
Before any exact distance, ``CollisionRows.rows(braking=a_act)`` widens the broad phase per
pair with a bound s on the relative speed of the two bounding spheres,
``D + s²/(2 a_act) + s Δ``, a_act = ``activation_braking`` (a lower bound of a_k over the
task's links: β × median joint acceleration bound × LEVER_ARM; a pair whose a_k is
lower may activate late, the feasibility clip then brakes as hard as the box allows).

Feasibility clip (in the controller). With the actual box [lb, ub] of this step, the row
alone can reach at most ``ĉ_k = Σ max(J_d,ki lb_i, J_d,ki ub_i) + drift_k``; a request above it
(a late activation, a drift spike) is lowered to ``ĉ_k − CAPACITY_RESERVE |ĉ_k|``: brake
nearly as hard as the box allows instead of failing the QP.
"""

from __future__ import annotations

import numpy as np

from ..world.assemble import World
from . import native

BRAKING_FRACTION = 0.5
"""β: share of a row's braking capacity the speed profile is designed for."""
LEVER_ARM = 0.5
"""m: distance of a collision point from the joint axes assumed for a_act."""
SPEED_HORIZON = 0.02
"""Δ (s): slack of the activation tests, in seconds of approach speed."""
CAPACITY_RESERVE = 0.05
"""Share of the step's capacity ĉ_k kept free when a request is clipped to it."""
MIN_BRAKING = 1e-3
"""m/s²: floor of a_k (a row whose Jacobian vanishes)."""


class BrakingBarrier:
    def __init__(self, margin: float, activation_distance: float, tau: float,
                 accel: np.ndarray, *, fraction: float = BRAKING_FRACTION):
        self.margin = float(margin)
        self.zone = float(activation_distance) - float(margin)
        self.tau = float(tau)
        self.lam = 1.0 / self.tau
        self.accel = np.asarray(accel, dtype=float)
        self.fraction = float(fraction)
        self._native: tuple | bool | None = None      # kernel buffers (False: no kernels)

    def activation_braking(self, world: World) -> float:
        """a_act (m/s²) for the broad phase: β × median joint acceleration bound × LEVER_ARM
        (the median: one slow joint, a PR2 torso at 0.1 m/s², must not activate every pair)."""
        return self.fraction * float(np.median(self.accel)) * LEVER_ARM

    def design(self, jd: np.ndarray) -> np.ndarray:
        """a_k = β Σ |J_d,ki| a_i (m/s²)."""
        return np.maximum(self.fraction * (np.abs(jd) @ self.accel), MIN_BRAKING)

    def active(self, d: np.ndarray, jd: np.ndarray, dd: np.ndarray) -> np.ndarray:
        """Which rows are active: inside the zone, or could brake into it."""
        return self._active(d, dd, self.design(jd))

    def _active(self, d: np.ndarray, dd: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``active`` with the design decelerations a_k given."""
        v = np.maximum(-dd, 0.0)
        return d - self.margin < self.zone + v * (v / (2.0 * a) + SPEED_HORIZON)

    def required(self, d: np.ndarray, jd: np.ndarray, dd: np.ndarray) -> np.ndarray:
        """r_k (m/s²): the rows ask d̈ ≥ r_k."""
        return braking_barrier(d - self.margin, dd, self.design(jd), self.tau)

    def active_design(self, d: np.ndarray, jd: np.ndarray, dd: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
        """``(active(d, jd, dd), design(jd))`` from one product |J_d| a (the controller
        needs both; the numbers are those of the two methods)."""
        a = self.design(jd)
        return self._active(d, dd, a), a

    def required_design(self, d: np.ndarray, dd: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``required`` with the design decelerations a_k given (a_k ≥ MIN_BRAKING > 0 and
        finite e, ė: nothing can make a NaN, so no floating-point guard is needed)."""
        return _braking_barrier(d - self.margin, dd, a, self.tau)

    # ---- the controller's collision rows (C kernels of ``native`` where available) ----
    def select(self, d: np.ndarray, jd: np.ndarray, dd: np.ndarray,
               capacity: np.ndarray | None = None) -> tuple[np.ndarray | None, np.ndarray]:
        """(indices of the active rows, None when all are active; a_k of the active rows):
        ``active`` and ``design`` (kernel ``rd_select``, else numpy: the same numbers).
        With ``capacity`` (a mode with equality rows: c_k over the constrained motion,
        ``capacity.NullSpace.capacity``) a_k = β c_k instead of β Σ|J_d| a."""
        k = self._kernel(len(d))
        if k is None:
            if capacity is None:
                keep, a = self.active_design(d, jd, dd)
            else:
                a = np.maximum(self.fraction * capacity, MIN_BRAKING)
                keep = self._active(d, dd, a)
            if keep.all():
                return None, a
            idx = np.flatnonzero(keep)
            return idx, a[idx]
        lib, buf, addr = k
        kk = len(d)
        buf["d"][:kk] = d
        buf["jd"][:kk] = jd
        buf["dd"][:kk] = dd
        cap = None
        if capacity is not None:
            buf["cap"][:kk] = capacity
            cap = addr["cap"]
        n = lib.rd_select(kk, len(self.accel), addr["d"], addr["jd"], addr["dd"],
                          addr["accel"], cap, self.margin, self.zone, self.fraction,
                          MIN_BRAKING, SPEED_HORIZON, addr["keep"], addr["a"])
        a = buf["a"][:n].copy()
        return (None, a) if n == kk else (buf["keep"][:n].astype(int), a)

    def rhs(self, d: np.ndarray, jd: np.ndarray, dd: np.ndarray, drift: np.ndarray,
            a: np.ndarray, lb: np.ndarray, ub: np.ndarray, coupled: bool = False
            ) -> np.ndarray:
        """The right-hand side ``drift − need`` of the collision rows ``−J_d q̈ ≤ drift − need``
        (d̈ ≥ need): need = min(r_k, ĉ_k − CAPACITY_RESERVE |ĉ_k|), r_k the barrier with the
        design decelerations ``a``, ĉ_k = Σ max(J_d lb, J_d ub) + drift the most the box
        [lb, ub] of the step can give the row alone; ``coupled`` (``a`` from capacities over
        the constrained motion): ĉ_k = min(Σ max(J_d lb, J_d ub), a_k / β) + drift, since
        the box alone overstates what a coupled row can get. a_k / β is a lower bound of
        that capacity (≥ 0.67 of it on random problems), so in an emergency the row may brake
        somewhat less hard than it could; measured on dual, dropping the cap made more QPs
        fail and a grasp give way by 0.048 (kernel ``rd_rhs``, else numpy)."""
        k = self._kernel(len(d))
        if k is None:
            need = self.required_design(d, dd, a)
            cap = np.maximum(jd * lb, jd * ub).sum(axis=1)
            if coupled:
                cap = np.minimum(cap, a / self.fraction)
            cap = cap + drift
            need = np.minimum(need, cap - CAPACITY_RESERVE * np.abs(cap))
            return drift - need
        lib, buf, addr = k
        kk = len(d)
        buf["d"][:kk] = d
        buf["jd"][:kk] = jd
        buf["dd"][:kk] = dd
        buf["drift"][:kk] = drift
        buf["a"][:kk] = a
        buf["lb"][:] = lb
        buf["ub"][:] = ub
        limit = None
        if coupled:
            buf["cap"][:kk] = a / self.fraction
            limit = addr["cap"]
        lib.rd_rhs(kk, len(self.accel), addr["d"], addr["jd"], addr["dd"], addr["drift"],
                   addr["a"], addr["lb"], addr["ub"], limit, self.margin, self.tau,
                   self.tau**2, CAPACITY_RESERVE, addr["rhs"])
        return buf["rhs"][:kk].copy()

    def _kernel(self, rows: int) -> tuple | None:
        """(library, buffers, their addresses) for ``rows`` rows (None: numpy)."""
        k = self._native
        if k is False:
            return None
        if k is None or len(k[1]["d"]) < rows:
            lib = native.library()
            if lib is None:
                self._native = False
                return None
            n, size = len(self.accel), max(16, 2 * rows)
            buf = {name: np.zeros(size) for name in ("d", "dd", "drift", "a", "rhs", "cap")}
            buf["jd"] = np.zeros((size, n))
            buf["keep"] = np.zeros(size, dtype=np.int32)
            buf["lb"], buf["ub"] = np.zeros(n), np.zeros(n)
            buf["accel"] = np.ascontiguousarray(self.accel, dtype=float)
            k = self._native = (lib, buf, {key: native.address(v) for key, v in buf.items()})
        return k


def braking_barrier(e: np.ndarray, ed: np.ndarray, a: np.ndarray | float, tau: float
                    ) -> np.ndarray:
    """r with ``ë ≥ r`` keeping ``ė + φ(e) ≥ 0`` (module docstring; e, ė, a elementwise)."""
    with np.errstate(invalid="ignore"):
        return _braking_barrier(e, ed, a, tau)


def _braking_barrier(e: np.ndarray, ed: np.ndarray, a: np.ndarray | float, tau: float
                     ) -> np.ndarray:
    """``braking_barrier`` without the floating-point guard (a = 0 makes 0/0 there)."""
    delta = 0.5 * a * tau**2
    root = np.sqrt(2.0 * a * (np.maximum(e, 0.0) + delta))
    pos = e >= 0.0
    phi = np.where(pos, root - np.sqrt(2.0 * a * delta), e / tau)
    dphi = np.where(pos, a / root, 1.0 / tau)
    return (ed + phi) / -tau - dphi * ed          # (= −(ė + φ)/τ − φ' ė, exactly)
