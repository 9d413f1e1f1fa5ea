"""Derivatives of a constraint stack for the acceleration-level controller
(docs/architecture.md, "Derivatives").

For position-level rows f(q, t), with z = [q; t] and ż = [q̇; 1]:

    J = ∂f/∂q,   ḟ = J q̇ + ∂f/∂t = jtimes(f, z, ż),
    f̈ = J q̈ + f̈₀,   f̈₀ = jtimes(ḟ, z, ż)   (q̇ held constant)
       = q̇ᵀ(∂²f/∂q²)q̇ + 2 (∂²f/∂q∂t) q̇ + ∂²f/∂t².

For velocity-level rows g(q, q̇, t) (affine in q̇): ġ = G q̈ + ġ₀ with G = ∂g/∂q̇ and
ġ₀ = ∂g/∂q q̇ + ∂g/∂t = jtimes(g, z, ż).
"""

from __future__ import annotations

import casadi as ca

from .constraint import Constraint
from .symbols import SymbolicWorld

OUTPUTS = ("f", "J", "fd", "fdd0", "g", "G", "gd0")


def stack_expr(cs: list[Constraint]) -> ca.SX:
    return ca.vertcat(*[c.expr for c in cs]) if cs else ca.SX(0, 1)


def derivative_function(sw: SymbolicWorld, name: str, position: list[Constraint],
                        velocity: list[Constraint]) -> ca.Function:
    """``name(q, qd, t) -> (f, J, fd, fdd0, g, G, gd0)`` for one stack."""
    f = stack_expr(position)
    fd = ca.jtimes(f, sw.z, sw.zdot) if f.numel() else ca.SX(0, 1)
    fdd0 = ca.jtimes(fd, sw.z, sw.zdot) if f.numel() else ca.SX(0, 1)
    jac = ca.jacobian(f, sw.q) if f.numel() else ca.SX(0, sw.world.nq)
    g = stack_expr(velocity)
    big_g = ca.jacobian(g, sw.qd) if g.numel() else ca.SX(0, sw.world.nq)
    gd0 = ca.jtimes(g, sw.z, sw.zdot) if g.numel() else ca.SX(0, 1)
    return ca.Function(name, [sw.q, sw.qd, sw.t], [f, jac, fd, fdd0, g, big_g, gd0],
                       ["q", "qd", "t"], list(OUTPUTS))
