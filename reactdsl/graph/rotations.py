"""Rotation errors used by equality constraints.

For a rotation error matrix E (identity when satisfied) of angle θ about the unit axis a,
``rotation_error(E) = θ · a`` (the logarithm of E, rad), computed as
``θ / sin θ · ½ vee(E − Eᵀ)`` because ``½ vee(E − Eᵀ) = sin θ · a``. It is zero only at the
solution, with the identity as its Jacobian there (in the body rates), and its norm θ falls
at the commanded rate from any angle. The plain vee error sin θ · a does not: it also
vanishes at θ = π, and for θ > 90° its damped dynamics drive θ *towards* π — measured on
the lever task, the scripted grasp failed from 29 of 30 random starts, most of those
inspected at rest with the tool flipped (−cos θ ≈ 0.9–0.99). θ / sin θ is a
smooth function of c = cos θ on (−1, 1]; near c = 1 it is evaluated by its Taylor series
1 + (1 − c)/3 + 2(1 − c)²/15, near c = −1 it is capped (the exact flip is one point).

``cos_angle(E) = (tr E − 1)/2`` gives cos θ for inequality constraints θ ≤ θ_max written as
cos θ_max − cos θ ≤ 0. Every rotation equality still comes with the companion inequality
``−cos θ ≤ 0`` (θ ≤ 90°, ``not_flipped``): mode tracking and random states then never count
a far-off rotation as holding, and it is never active near the real solution.
"""

from __future__ import annotations

import casadi as ca

AXES = {"x": 0, "y": 1, "z": 2}


SERIES_BELOW = 1e-4
"""Use the Taylor series of θ / sin θ where 1 − cos θ is below this (θ < 0.8°)."""
FLIP_CAP = 1e-9
"""cos θ is capped at −1 + FLIP_CAP: θ / sin θ stays finite at the flip."""


def angle_over_sine(c: ca.SX) -> ca.SX:
    """θ / sin θ as a function of c = cos θ (dimensionless, ≥ 1)."""
    x = 1 - c
    series = 1 + x / 3 + 2 * x * x / 15
    cs = ca.fmax(ca.fmin(c, 1 - SERIES_BELOW), -1 + FLIP_CAP)
    exact = ca.acos(cs) / ca.sqrt(1 - cs * cs)
    return ca.if_else(x < SERIES_BELOW, series, exact)


def vee(e: ca.SX) -> ca.SX:
    """½ vee(E − Eᵀ) = sin θ · axis (3x1)."""
    return 0.5 * ca.vertcat(e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1])


def rotation_error(e: ca.SX) -> ca.SX:
    """θ · axis of E (rad, 3x1): the logarithm map."""
    return angle_over_sine(cos_angle(e)) * vee(e)


def direction_error(e: ca.SX, a: int) -> ca.SX:
    """φ · (the two components of E e_a orthogonal to e_a) / sin φ, with cos φ = E[a, a]:
    the angle (rad) between the axis a and its image, along the direction to turn it."""
    comps = ca.vertcat(*[e[k, a] for k in range(3) if k != a])
    return angle_over_sine(e[a, a]) * comps


def cos_angle(e: ca.SX) -> ca.SX:
    """cos θ of the rotation E: (trace E − 1) / 2."""
    return 0.5 * (e[0, 0] + e[1, 1] + e[2, 2] - 1)


def not_flipped(e: ca.SX) -> ca.SX:
    """``−cos θ`` of E (≤ 0 excludes the spurious zero of ``vee_error`` at θ = π)."""
    return -cos_angle(e)


def relative(pa: ca.SX, ra: ca.SX, pb: ca.SX, rb: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Pose of b in a: ``(Raᵀ (pb − pa), Raᵀ Rb)``."""
    return ra.T @ (pb - pa), ra.T @ rb
