"""Decision states seen in an episode, and the actions taken from each (``avoid_repeats``).

The closed loop is deterministic: the controllers, the integrator and the policy (a function
of the state, apart from the time entry of its observation) give the same decision and the
same next state from the same state. An episode that comes back to a state it decided at
before, and takes the same action there again, is in a cycle it cannot leave: the paper's
failure mode of controllers taking turns (§V-B), and its limit case, one random target taken
again and again from the posture it leads to. With ``avoid_repeats`` the decision leaves out
the actions already taken from a matching earlier state (a tabu list), so a cycle is broken
after one lap.

Two decision states match when they are in the same mode σ and

    |q − q'|∞ ≤ tol_q (rad or m),   |q̇ − q̇'|∞ ≤ tol_qd (rad/s or m/s),
    |x(t) − x(t')|∞ ≤ tol_q for the world poses x of the task's moving frames

(positions in m, rotation matrix entries). In a time-variant world an unchanged robot is not
a repeat: waiting for a conveyor to bring a part is progress, so a belt that keeps moving makes
no two states match. Angles of continuous joints are compared as they are (not modulo 2π).
"""

from __future__ import annotations

import numpy as np

from ...compiler import CompiledTask
from ...sim.state import State


class Revisits:
    def __init__(self, compiled: CompiledTask, *, tol_q: float = 1e-2, tol_qd: float = 5e-2):
        self.tol_q = tol_q
        self.tol_qd = tol_qd
        frames = compiled.world.frames
        moving = frames.moving()
        self._frames = frames.pose_function(moving) if moving else None
        self._seen: list[tuple[int, np.ndarray, np.ndarray, np.ndarray, set[int]]] = []

    def clear(self) -> None:
        """Forget the episode (call at every reset)."""
        self._seen.clear()

    def _world(self, t: float) -> np.ndarray:
        if self._frames is None:
            return np.zeros(0)
        return np.asarray(self._frames(t)).ravel()

    def _matches(self, s: State, x: np.ndarray):
        for entry in self._seen:
            mode, q, qd, xw, _ = entry
            if mode == s.mode and np.max(np.abs(q - s.q), initial=0.0) <= self.tol_q and \
                    np.max(np.abs(qd - s.qd), initial=0.0) <= self.tol_qd and \
                    np.max(np.abs(xw - x), initial=0.0) <= self.tol_q:
                yield entry

    def taken(self, s: State) -> set[int]:
        """Actions taken before from states matching ``s`` (empty: a new state)."""
        out: set[int] = set()
        for entry in self._matches(s, self._world(s.t)):
            out |= entry[4]
        return out

    def record(self, s: State, action: int) -> None:
        """``action`` was taken from ``s``."""
        x = self._world(s.t)
        entry = next(self._matches(s, x), None)
        if entry is None:
            self._seen.append((s.mode, s.q.copy(), s.qd.copy(), x, {action}))
        else:
            entry[4].add(action)
