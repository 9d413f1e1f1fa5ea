"""The state half a control period ahead, where a step evaluates its constraint rows."""

from __future__ import annotations

import numpy as np

from .capacity import NullSpace


class Midpoint:
    """(q_m, q̇_m, t_m) = (q + h q̇ + ½h² q̈₋, q̇ + h q̈₋, t + h), h = Δt/2, q̈₋ the previous q̈.

    q̈ is held over a period Δt, so rows evaluated at the start of it leave an error of
    order Δt·f⃛ per step, which the damped dynamics settle at ~Δt·f⃛/(6 Kp) — about 1 mm
    for an arm at 1.5 rad/s at 200 Hz. Evaluating the constraint rows at the midpoint
    makes the held q̈ right on average over the period (second order in Δt). After a
    jump of the state (a new episode, a disturbance: t not within 1.5 Δt after the last
    step) the previous q̈ is not used, and the null space is recomputed."""

    def __init__(self, dt: float, null_space: NullSpace):
        self.dt = dt
        self.null_space = null_space
        self.last: tuple[float, np.ndarray] | None = None
        """(t, q̈) of the last step."""

    def reset(self) -> None:
        self.last = None

    def follows(self, t: float) -> bool:
        """Whether a step at t continues the last one (no jump of the state)."""
        last = self.last
        return last is not None and 0.0 < t - last[0] <= 1.5 * self.dt

    def __call__(self, q: np.ndarray, qd: np.ndarray, t: float
                 ) -> tuple[np.ndarray, np.ndarray, float]:
        if not self.follows(t):
            qdd = np.zeros_like(qd)
            self.null_space.reset()            # a jump: P of this state, not a kept one
        else:
            qdd = self.last[1]
        h = 0.5 * self.dt
        return q + h * qd + 0.5 * h * h * qdd, qd + h * qdd, t + h
