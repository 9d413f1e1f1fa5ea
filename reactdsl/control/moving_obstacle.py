"""Rigid motion of an obstacle attached to a moving named frame F(t), analytic in t.

For F's world pose ``(p_F(t), R_F(t))`` (``FrameTree.world_pose``, CasADi in t) this compiles
once, per frame, ``t -> (p_F, R_F, ṗ_F, ω_F, p̈_F, α_F)`` with

    [ω_F]× = Ṙ_F R_Fᵀ,    [α_F]× = d/dt(Ṙ_F R_Fᵀ) = R̈_F R_Fᵀ + Ṙ_F Ṙ_Fᵀ

(skew parts taken, so rounding cannot leak a symmetric part). A point x fixed in F then has
velocity ``ṗ_F + ω_F × r`` and acceleration ``p̈_F + α_F × r + ω_F × (ω_F × r)``, with
``r = x − p_F`` (all world frame, m, m/s, m/s²).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..world.moving_frames import FrameTree


def _vee(m: ca.SX) -> ca.SX:
    """Axial vector of the skew part of a 3×3 matrix."""
    return 0.5 * ca.vertcat(m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1])


@dataclass
class FrameMotion:
    """Numeric pose and first/second time derivatives of one moving frame."""

    name: str
    function: ca.Function

    @classmethod
    def build(cls, frames: FrameTree, name: str) -> FrameMotion:
        t = ca.SX.sym("t")
        p, r = frames.world_pose(name, t)
        pd, rd = ca.jacobian(p, t), ca.reshape(ca.jacobian(ca.vec(r), t), 3, 3)
        pdd = ca.jacobian(pd, t)
        rdd = ca.reshape(ca.jacobian(ca.vec(rd), t), 3, 3)
        w = _vee(rd @ r.T)
        a = _vee(rdd @ r.T + rd @ rd.T)
        return cls(name, ca.Function(f"motion_{abs(hash(name))}", [t], [p, r, pd, w, pdd, a]))

    def at(self, t: float) -> tuple[np.ndarray, ...]:
        """``(p, R, ṗ, ω, p̈, α)`` at time t (s) as numpy arrays."""
        out = self.function(float(t))
        p, r, pd, w, pdd, a = (np.asarray(x, dtype=float) for x in out)
        return p.reshape(3), r, pd.reshape(3), w.reshape(3), pdd.reshape(3), a.reshape(3)


def point_motion(state: tuple[np.ndarray, ...], x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and acceleration (world, m/s and m/s²) of the F-fixed point now at ``x``."""
    p, _r, pd, w, pdd, a = state
    rel = x - p
    return pd + np.cross(w, rel), pdd + np.cross(a, rel) + np.cross(w, np.cross(w, rel))
