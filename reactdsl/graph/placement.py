"""Placement constraints: an object at rest (paper §III; docs/dsl.md, "Placements").

- discrete ``q``: ``q_o − q_p = 0`` (the object does not move: with the damped dynamics of
  the controller this also drives q̇_o to 0);
- fixed ``pose`` of a free object: position error ``p_O − p_T`` (m) and rotation error
  θ · axis of ``R_Tᵀ R_O`` (``rotations.rotation_error``, rad) are zero;
- ``surface`` S(t): with ``A = S(t)⁻¹ · O(q) · T_off⁻¹`` (the object's rest frame in the
  surface), height and tilt are fixed — ``p_A,z = 0``, ``R_A[0,2] = R_A[1,2] = 0`` — the
  in-plane position (x, y) and yaw ψ = atan2(R_A[1,0], R_A[0,0]) stay inside the region
  (inequalities), and the object does not slide on the surface: the velocity-level
  constraint ``d/dt (x, y, ψ) = 0`` (time-variant when S moves, e.g. a conveyor).
"""

from __future__ import annotations

import casadi as ca

from ..spec.objects import ObjectSpec, Placement
from ..world.transforms import se3
from .constraint import Constraint
from .rotations import not_flipped, relative, rotation_error
from .symbols import SymbolicWorld


def _range_rows(value: ca.SX, rng: list[float] | None) -> list[ca.SX]:
    if rng is None:
        return []
    return [rng[0] - value, value - rng[1]]


def placement_constraints(sw: SymbolicWorld, obj: ObjectSpec, name: str, pl: Placement
                          ) -> list[Constraint]:
    """The constraints that hold while ``obj`` rests in placement ``name``."""
    tag = f"{obj.name}@{name}"
    if pl.kind == "q":
        i = sw.world.index(obj.name)
        expr = sw.q[i] - float(pl.q[0])
        return [Constraint(tag, expr, True, source="placement")]
    po, ro = sw.pose(obj.name)
    if pl.kind == "pose":
        pp, rp = sw.pose(obj.joint.parent)
        m = se3(pl.pose)
        pt = pp + rp @ sw.constant(m.translation)
        rt = rp @ sw.constant(m.rotation)
        e = rt.T @ ro
        return [Constraint(tag, ca.vertcat(po - pt, rotation_error(e)), True, source="placement"),
                Constraint(f"{tag}/not_flipped", not_flipped(e), False, source="placement")]
    off = se3(pl.offset).inverse()
    p_rest = po + ro @ sw.constant(off.translation)
    r_rest = ro @ sw.constant(off.rotation)
    ps, rs = sw.pose(pl.surface)
    pa, ra = relative(ps, rs, p_rest, r_rest)
    out = [Constraint(f"{tag}/contact", ca.vertcat(pa[2], ra[0, 2], ra[1, 2]), True,
                      source="placement"),
           # R_A[2,2] = −1 also zeroes the tilt rows: the object upside down on the surface
           Constraint(f"{tag}/upright", -ra[2, 2], False, source="placement")]
    yaw = ca.atan2(ra[1, 0], ra[0, 0])
    region = [*_range_rows(pa[0], pl.region.x), *_range_rows(pa[1], pl.region.y),
              *_range_rows(yaw, pl.region.yaw)]
    if region:
        out.append(Constraint(f"{tag}/region", ca.vertcat(*region), False, source="placement"))
    slide = ca.jtimes(ca.vertcat(pa[0], pa[1], yaw), sw.z, sw.zdot)
    out.append(Constraint(f"{tag}/no_slip", slide, True, level="velocity", source="placement"))
    return out

