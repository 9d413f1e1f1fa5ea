"""Mode tracking: when does the system count as being in mode σ'?

σ' holds at (q, q̇, t) when every position row of σ' holds within the position tolerance
(|f| ≤ tol_p for equalities, f ≤ tol_p for inequalities), the rate of its equality rows is
small (|ḟ| ≤ tol_v), and its velocity-level rows hold within the velocity tolerance. The
simulator then switches the tracked mode to σ' (paper §IV-A: the mode-switch controller).
"""

from __future__ import annotations

import numpy as np

from ..spec.controller import Tolerance


def holds(outputs, pos_eq: np.ndarray, vel_eq: np.ndarray, tol: Tolerance) -> bool:
    """Whether a mode's constraints hold, given its function's outputs
    ``(f, J, ḟ, f̈₀, g, G, ġ₀)``."""
    f, _, fd, _, g, _, _ = outputs
    f, fd, g = f.ravel(), fd.ravel(), g.ravel()
    if f.size:
        if np.any(np.abs(f[pos_eq]) > tol.position) or np.any(f[~pos_eq] > tol.position):
            return False
        if np.any(np.abs(fd[pos_eq]) > tol.velocity):
            return False
    if g.size:
        if np.any(np.abs(g[vel_eq]) > tol.velocity) or np.any(g[~vel_eq] > tol.velocity):
            return False
    return True
