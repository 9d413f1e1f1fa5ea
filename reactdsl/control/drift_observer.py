"""Correcting the collision rows' drift with what the distance actually did.

The drift of a collision row, nᵀ(a_a − a_b) at q̈ = 0, treats the witness points as fixed on
their bodies. On curved surfaces they slide, and the true d̈ is lower by about
ρ |ω⊥|² (ρ: curvature radius, ω⊥: rotation rate across the normal) — enough for a fast arm
to creep under the margin while every QP is "solved". The observer compares, per pair, the
measured change of ḋ over the last step with the d̈ the QP predicted,

    e_k = (ḋ_k − ḋ_{k−1}) / Δt − (J_d q̈ + drift)_{k−1},

keeps only the unfavourable part (e < 0: the bodies approach faster than modelled), low-pass
filters it and adds it to the next drift. It only ever tightens a row, and it forgets pairs
that leave the active set or a state that jumps (Δt outside (0, MAX_DT]).
"""

from __future__ import annotations

import numpy as np

MAX_DT = 0.02
"""Longest step (s) between two calls that still counts as one continuous trajectory."""
MAX_CORRECTION = 5.0
"""Bound on |e| (m/s²): witness-point jumps between features give spikes, not drift."""
SMOOTHING = 0.5


class DriftObserver:
    def __init__(self) -> None:
        self._t: float | None = None
        self._dd: dict[int, float] = {}
        self._pred: dict[int, float] = {}
        self._err: dict[int, float] = {}

    def reset(self) -> None:
        self._t = None
        self._dd.clear()
        self._pred.clear()
        self._err.clear()

    def correction(self, pairs: np.ndarray, dd: np.ndarray, t: float) -> np.ndarray:
        """The correction e (≤ 0, m/s²) to add to the drift of each active pair."""
        dt = None if self._t is None else t - self._t
        if dt is None or not 0.0 < dt <= MAX_DT:
            self._dd.clear()
            self._pred.clear()
            self._err.clear()
        keys, speeds = pairs.tolist(), dd.tolist()
        out = [0.0] * len(keys)
        err: dict[int, float] = {}
        if dt is not None:
            last, pred, filt = self._dd, self._pred, self._err
            for i, k in enumerate(keys):
                if k in last and k in pred:
                    e = min(0.0, (speeds[i] - last[k]) / dt - pred[k])
                    e = max(e, -MAX_CORRECTION)
                    err[k] = out[i] = SMOOTHING * filt.get(k, 0.0) + (1 - SMOOTHING) * e
        self._err = err
        self._dd = dict(zip(keys, speeds, strict=True))
        self._t = t
        return np.array(out)

    def predicted(self, pairs: np.ndarray, ddd: np.ndarray) -> None:
        """Record the d̈ the step's solution predicts (model drift, without the correction)."""
        self._pred = dict(zip(pairs.tolist(), ddd.tolist(), strict=True))
