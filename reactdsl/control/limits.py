"""Box bounds on q̈ from the joint limits (one coordinate each, so no QP rows).

For coordinate i with position limits [l, u], velocity bound v and acceleration bound a,
and the critically damped gains Kp = 1/τ², Kd = 2/τ:

- position (second order, like every ``f ≤ 0`` row): ``q̈ ≤ −Kp (q − u) − Kd q̇`` and
  ``q̈ ≥ −Kp (q − l) − Kd q̇``;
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

    def box(self, q: np.ndarray, qd: np.ndarray, kp: float, kd: float, tau: float
            ) -> tuple[np.ndarray, np.ndarray]:
        """(lb, ub) on q̈ for the state (q, q̇)."""
        with np.errstate(invalid="ignore"):
            ub = np.minimum(self.accel, (self.velocity - qd) / tau)
            lb = np.maximum(-self.accel, (-self.velocity - qd) / tau)
            pos_ub = np.where(self.bounded, -kp * (q - self.upper) - kd * qd, np.inf)
            pos_lb = np.where(self.bounded, -kp * (q - self.lower) - kd * qd, -np.inf)
        ub = np.minimum(ub, pos_ub)
        lb = np.maximum(lb, pos_lb)
        crossed = lb > ub
        if crossed.any():
            mid = np.clip(0.5 * (lb + ub), -self.accel, self.accel)
            lb = np.where(crossed, mid, lb)
            ub = np.where(crossed, mid, ub)
        return np.maximum(lb, -self.accel), np.minimum(ub, self.accel)
