"""Rigid motion of an obstacle attached to a moving named frame F(t), analytic in t.

For F's world pose ``(p_F(t), R_F(t))`` (``FrameTree.world_pose``, CasADi in t) this compiles
once, per frame, ``t -> (p_F, R_F, ṗ_F, ω_F, p̈_F, α_F)`` with

    [ω_F]× = Ṙ_F R_Fᵀ,    [α_F]× = d/dt(Ṙ_F R_Fᵀ) = R̈_F R_Fᵀ + Ṙ_F Ṙ_Fᵀ

(skew parts taken, so rounding cannot leak a symmetric part). A point x fixed in F then has
velocity ``ṗ_F + ω_F × r`` and acceleration ``p̈_F + α_F × r + ω_F × (ω_F × r)``, with
``r = x − p_F`` (all world frame, m, m/s, m/s²).

The collision rows evaluate the motion once per control step and per frame: ``flat(t)`` gives
all of it as one dense vector ``[p, vec(R) (column-major), ṗ, ω, p̈, α]`` (24 numbers, the
``FLAT_*`` slices) through a CasADi buffer (~0.3 µs, against ~60 µs for ``at`` with its DM
conversions), and ``points_motion`` moves many points at once.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..world.moving_frames import FrameTree

FLAT_P, FLAT_R, FLAT_PD, FLAT_W, FLAT_PDD, FLAT_A = (
    slice(0, 3), slice(3, 12), slice(12, 15), slice(15, 18), slice(18, 21), slice(21, 24))
"""Slices of ``FrameMotion.flat``: position, rotation (column-major), velocity, angular
velocity, acceleration, angular acceleration."""
FLAT_SIZE = 24


def _vee(m: ca.SX) -> ca.SX:
    """Axial vector of the skew part of a 3×3 matrix."""
    return 0.5 * ca.vertcat(m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1])


@dataclass
class FrameMotion:
    """Numeric pose and first/second time derivatives of one moving frame."""

    name: str
    function: ca.Function
    _flat: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # the same expressions as one dense output, evaluated through a kept buffer: the
        # numbers are those of ``at`` (same SX graph), without DM/numpy conversions
        t = ca.SX.sym("t")
        outs = self.function.call([t])
        flat = ca.Function(f"{self.function.name()}_flat", [t],
                           [ca.densify(ca.vertcat(*[ca.vec(o) for o in outs]))])
        buf, run = flat.buffer()
        arg, res = np.zeros(1), np.zeros(FLAT_SIZE)
        buf.set_arg(0, memoryview(arg))
        buf.set_res(0, memoryview(res))
        self._flat = (flat, buf, run, arg, res)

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

    def flat(self, t: float, out: np.ndarray | None = None) -> np.ndarray:
        """``[p, vec(R), ṗ, ω, p̈, α]`` at time t (24,), written into ``out`` when given (else
        a fresh array)."""
        _f, _buf, run, arg, res = self._flat
        arg[0] = t
        run()
        if out is None:
            return res.copy()
        out[:] = res
        return out


def point_motion(state: tuple[np.ndarray, ...], x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and acceleration (world, m/s and m/s²) of the F-fixed point now at ``x``."""
    p, _r, pd, w, pdd, a = state
    rel = x - p
    return pd + np.cross(w, rel), pdd + np.cross(a, rel) + np.cross(w, np.cross(w, rel))


_I1 = np.array([1, 2, 0])
_I2 = np.array([2, 0, 1])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (N, 3) arrays (the component formula of ``np.cross``)."""
    return a.take(_I1, 1) * b.take(_I2, 1) - a.take(_I2, 1) * b.take(_I1, 1)


def points_motion(flat: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``point_motion`` of N points at once: ``flat`` (N, 24) the ``FrameMotion.flat`` of each
    point's frame, ``x`` (N, 3) the points; velocities and accelerations (N, 3) each."""
    rel = x - flat[:, FLAT_P]
    w = flat[:, FLAT_W]
    wr = _cross(w, rel)
    return (flat[:, FLAT_PD] + wr,
            flat[:, FLAT_PDD] + _cross(flat[:, FLAT_A], rel) + _cross(w, wr))
