"""Box bounds on q̈ from the joint limits (one coordinate each, so no QP rows).

For coordinate i with position limits [l, u], velocity bound v and acceleration bound a,
and the critically damped gains Kp = 1/τ², Kd = 2/τ:

- position: the braking barrier of ``barrier.braking_barrier`` on the distance to the limit,
  e = u − q (upper) and e = q − l (lower), with design deceleration β_q a
  (β_q = ``LIMIT_BRAKING_FRACTION``) and time constant τ: ``q̈ ≤ −r(u − q, −q̇)`` and
  ``q̈ ≥ r(q − l, q̇)``. Within ~β_q a τ²/2 of the limit, and beyond it, this is the critically
  damped ``q̈ ≤ −Kp (q − u) − Kd q̇`` (Kp = 1/τ², Kd = 2/τ); farther away it bounds the speed
  towards the limit by √(2 β_q a e) instead of asking a deceleration ∝ q̇ that the
  acceleration bound cannot give (a joint at 1.5 rad/s overshot its limit by 0.1 rad);
- velocity (first order, paper eq. 2): ``q̈ ≤ (v − q̇)/τ`` and ``q̈ ≥ (−v − q̇)/τ``;
- acceleration: ``−a ≤ q̈ ≤ a``.

Where the bounds cross (far outside a limit while moving fast) the acceleration bound wins
and the box collapses to the braking value nearest the crossing, so the QP stays feasible
in these rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..world.coordinates import Coordinate
from .barrier import braking_barrier

LIMIT_BRAKING_FRACTION = 0.7
"""β_q: share of a joint's acceleration bound its position-limit barrier is designed for."""


@dataclass(frozen=True)
class AccelerationBounds:
    lower: np.ndarray
    upper: np.ndarray
    accel: np.ndarray
    velocity: np.ndarray
    bounded: np.ndarray

    @classmethod
    def from_coordinates(cls, coords: list[Coordinate]) -> AccelerationBounds:
        return cls(
            lower=np.array([c.lower if c.bounded else -np.inf for c in coords]),
            upper=np.array([c.upper if c.bounded else np.inf for c in coords]),
            accel=np.array([c.acceleration for c in coords]),
            velocity=np.array([c.velocity for c in coords]),
            bounded=np.array([c.bounded for c in coords]),
        )

    def box(self, q: np.ndarray, qd: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray]:
        """(lb, ub) on q̈ for the state (q, q̇)."""
        with np.errstate(invalid="ignore"):
            ub = np.minimum(self.accel, (self.velocity - qd) / tau)
            lb = np.maximum(-self.accel, (-self.velocity - qd) / tau)
            a = LIMIT_BRAKING_FRACTION * self.accel
            pos_ub = np.where(self.bounded, -braking_barrier(self.upper - q, -qd, a, tau), np.inf)
            pos_lb = np.where(self.bounded, braking_barrier(q - self.lower, qd, a, tau), -np.inf)
        ub = np.minimum(ub, pos_ub)
        lb = np.maximum(lb, pos_lb)
        crossed = lb > ub
        if crossed.any():
            mid = np.clip(0.5 * (lb + ub), -self.accel, self.accel)
            lb = np.where(crossed, mid, lb)
            ub = np.where(crossed, mid, ub)
        return np.maximum(lb, -self.accel), np.minimum(ub, self.accel)
