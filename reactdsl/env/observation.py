"""The policy's observation: normalised q, q̇, t and a one-hot of the tracked mode (paper §IV-B).

With coordinate limits [l, u] (unbounded revolute: the angle wrapped to [−π, π), so l = −π,
u = π; unbounded prismatic: l = −1 m, u = 1 m), velocity bounds v and the horizon T:

    o = [2 (q − l)/(u − l) − 1,  q̇ / v,  2 t / T − 1,  onehot(σ)]   (dimensionless)

Every entry is about in [−1, 1] for valid states; the vector is clipped to ±``BOUND`` so that it
always lies in the observation space (a far-off unbounded coordinate saturates).

The time entry can be left out (``time=False``) where nothing in the world depends on t: then
the dynamics, the constraints and the reward are the same at every t, and the entry only lets
the network key on how long an episode has run (offline episodes start at t = 0 and last
``max_steps`` decisions, so an evaluation past that time shows the network times it never
saw). ``learning.observe_time`` chooses: ``always`` (the default, the paper's), ``auto`` (t
exactly when the task has a moving frame, ``world.moving_frames``) or ``never``. Measured on
pr2 (docs/results.md, sessions 10–11): the same data without t gave 42 % against 69 % with
it (seed 1), and K = 3 policies without t 80 / 42 / 67 %, no better than with t; the failures
still hold a handle and stay (what the roll-out's standstills and detours resolved, session 12:
98 / 100 / 96 % on the same policies without t).
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from ..compiler import CompiledTask
from ..sim.state import State

BOUND = 5.0


def observes_time(compiled: CompiledTask, setting: str | None = None) -> bool:
    """Whether the observation has the time entry: ``setting`` ("auto", "always" or "never";
    None: the task's ``learning.observe_time``). "auto": exactly when a frame moves."""
    setting = compiled.task.learning.observe_time if setting is None else setting
    if setting == "auto":
        return bool(compiled.world.frames.moving())
    if setting in ("always", "never"):
        return setting == "always"
    raise ValueError(f"observe_time must be 'auto', 'always' or 'never', not {setting!r}")


def time_entry(observation: dict) -> bool:
    """Whether a policy's recorded observation (``ObservationMap.to_json``) has the time entry;
    files written before the choice existed have no ``time`` key and all observed t."""
    time = observation.get("time", True)
    if not isinstance(time, bool):
        raise TypeError(f"observation.time must be true or false, not {time!r}")
    return time


class ObservationMap:
    """``o(s)`` above; ``time``: whether the entry 2 t / T − 1 is in it (None: the task's
    ``learning.observe_time``, see ``observes_time``)."""

    def __init__(self, compiled: CompiledTask, horizon_s: float, time: bool | None = None):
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
        self.time = observes_time(compiled) if time is None else bool(time)
        self.dim = 2 * self.nq + int(self.time) + self.n_modes
        self.space = spaces.Box(-BOUND, BOUND, shape=(self.dim,), dtype=np.float32)

    @property
    def time_index(self) -> int | None:
        """Where the entry 2 t / T − 1 sits in the observation (None: not observed)."""
        return 2 * self.nq if self.time else None

    def __call__(self, state: State) -> np.ndarray:
        q = np.where(self.wrap, np.mod(state.q + math.pi, 2 * math.pi) - math.pi, state.q)
        out = np.zeros(self.dim, dtype=np.float64)
        n = self.nq
        out[:n] = 2.0 * (q - self.lo) / (self.hi - self.lo) - 1.0
        out[n:2 * n] = state.qd / self.vmax
        if self.time:
            out[2 * n] = 2.0 * state.t / self.horizon - 1.0
        out[2 * n + int(self.time) + state.mode] = 1.0
        return np.clip(out, -BOUND, BOUND).astype(np.float32)

    def to_json(self) -> dict:
        return {"lo": self.lo.tolist(), "hi": self.hi.tolist(), "vmax": self.vmax.tolist(),
                "horizon_s": self.horizon, "n_modes": self.n_modes, "time": self.time}
