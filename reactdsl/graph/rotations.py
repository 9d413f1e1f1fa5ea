"""Smooth rotation errors used by equality constraints.

For a rotation error matrix E (identity when satisfied), ``vee_error(E) = ½ vee(E − Eᵀ)``
equals sin(θ)·axis: zero at the solution, with a full-rank Jacobian there (unlike the angle
θ itself, whose gradient is undefined at zero). ``cos_angle(E) = (tr E − 1)/2`` gives cos θ
for inequality constraints θ ≤ θ_max written as cos θ_max − cos θ ≤ 0.

sin θ · axis vanishes at θ = π as well: a rotation equality alone also "holds" for the
frame turned upside down, where its Jacobian loses rank. Every rotation equality therefore
comes with the companion inequality ``−cos θ ≤ 0`` (θ ≤ 90°, ``not_flipped``), which
rejects that spurious solution in mode tracking and random states, pulls a target away
from it, and is never active near the real solution.
"""

from __future__ import annotations

import casadi as ca

AXES = {"x": 0, "y": 1, "z": 2}


def vee_error(e: ca.SX) -> ca.SX:
    """½ vee(E − Eᵀ) = sin θ · axis (3x1)."""
    return 0.5 * ca.vertcat(e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1])


def cos_angle(e: ca.SX) -> ca.SX:
    """cos θ of the rotation E: (trace E − 1) / 2."""
    return 0.5 * (e[0, 0] + e[1, 1] + e[2, 2] - 1)


def not_flipped(e: ca.SX) -> ca.SX:
    """``−cos θ`` of E (≤ 0 excludes the spurious zero of ``vee_error`` at θ = π)."""
    return -cos_angle(e)


def relative(pa: ca.SX, ra: ca.SX, pb: ca.SX, rb: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Pose of b in a: ``(Raᵀ (pb − pa), Raᵀ Rb)``."""
    return ra.T @ (pb - pa), ra.T @ rb
