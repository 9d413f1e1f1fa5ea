"""The policy's observation: normalised q, q̇, t and a one-hot of the tracked mode (paper §IV-B).

With coordinate limits [l, u] (unbounded revolute: the angle wrapped to [−π, π), so l = −π,
u = π; unbounded prismatic: l = −1 m, u = 1 m), velocity bounds v and the horizon T:

    o = [2 (q − l)/(u − l) − 1,  q̇ / v,  2 t / T − 1,  onehot(σ)]   (dimensionless)

Every entry is about in [−1, 1] for valid states; the vector is clipped to ±``BOUND`` so that it
always lies in the observation space (a far-off unbounded coordinate saturates).
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from ..compiler import CompiledTask
from ..sim.state import State

BOUND = 5.0


class ObservationMap:
    def __init__(self, compiled: CompiledTask, horizon_s: float):
        coords = compiled.world.coordinates
        self.wrap = np.array([c.wraps for c in coords])
        unbounded = np.where(self.wrap, math.pi, 1.0)
        bounded = np.array([c.bounded for c in coords])
        self.lo = np.where(bounded, [c.lower if c.bounded else 0.0 for c in coords], -unbounded)
        self.hi = np.where(bounded, [c.upper if c.bounded else 0.0 for c in coords], unbounded)
        self.vmax = np.array([c.velocity for c in coords])
        self.horizon = float(horizon_s)
        self.n_modes = len(compiled.graph.modes)
        self.nq = len(coords)
        self.dim = 2 * self.nq + 1 + self.n_modes
        self.space = spaces.Box(-BOUND, BOUND, shape=(self.dim,), dtype=np.float32)

    def __call__(self, state: State) -> np.ndarray:
        q = np.where(self.wrap, np.mod(state.q + math.pi, 2 * math.pi) - math.pi, state.q)
        out = np.zeros(self.dim, dtype=np.float64)
        n = self.nq
        out[:n] = 2.0 * (q - self.lo) / (self.hi - self.lo) - 1.0
        out[n:2 * n] = state.qd / self.vmax
        out[2 * n] = 2.0 * state.t / self.horizon - 1.0
        out[2 * n + 1 + state.mode] = 1.0
        return np.clip(out, -BOUND, BOUND).astype(np.float32)

    def to_json(self) -> dict:
        return {"lo": self.lo.tolist(), "hi": self.hi.tolist(), "vmax": self.vmax.tolist(),
                "horizon_s": self.horizon, "n_modes": self.n_modes}
