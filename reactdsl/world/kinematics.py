"""Symbolic (CasADi SX) forward kinematics built from a ``pinocchio.Model``'s data.

``pinocchio.casadi`` is not in the PyPI wheel, so the kinematic tree is rebuilt here from
``model.parents``, ``model.jointPlacements`` and each joint's type and axis.

Coordinates. Our flat ``q`` has one coordinate per degree of freedom, joints in pinocchio's
order (``JointInfo.q_index`` is the first one):

- revolute (RX/RY/RZ/RevoluteUnaligned) and continuous (RevoluteUnbounded*): one angle θ [rad]
  (pinocchio stores a continuous joint as ``(cos θ, sin θ)``);
- prismatic (PX/PY/PZ/PrismaticUnaligned): one displacement d [m] along the axis;
- planar: ``(x, y, yaw)`` [m, m, rad] in the parent frame (pinocchio: ``(x, y, cos, sin)``);
- free flyer: ``(x, y, z, roll, pitch, yaw)``, ``R = Rz(yaw) Ry(pitch) Rx(roll)``
  (pinocchio: ``(x, y, z, qx, qy, qz, qw)``).

Kinematics. Joint i with parent λ(i): ``oMi = oMλ(i) · jointPlacements[i] · Mj(q_i)``, with
``Mj = (Rodrigues(a, θ), 0)`` for revolute, ``(I, a d)`` for prismatic. A frame f on joint j:
``oMf = oMj · frames[f].placement``; frames on joint 0 (``universe``) are constant. A fixed base
offset is whatever ``jointPlacements`` of the root joints hold.

Jacobian (``LOCAL_WORLD_ALIGNED`` in pinocchio's words, w.r.t. our ``q̇``): linear rows
``∂p/∂q``, angular rows ``ω_k = vee(∂R/∂q_k Rᵀ)``. Pinocchio's Jacobians are w.r.t. its
velocity ``v = T(q) q̇``, with ``T = velocity_map(q)``; so ``J_ours = J_pin T``.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np
import pinocchio as pin

from reactdsl.errors import ReactdslError
from reactdsl.world.pose_algebra import (
    IDENTITY,
    Pose,
    axis_rotation,
    compose,
    constant_pose,
    mul,
    rpy_rotation,
    snap,
    to_casadi,
)

JointKind = Literal["revolute", "prismatic", "planar", "free"]
PoseOut = tuple[ca.SX, ca.SX] | tuple[ca.MX, ca.MX] | tuple[np.ndarray, np.ndarray]  # (p, R)

_KINDS: dict[str, tuple[JointKind, bool]] = {  # shortname -> (kind, continuous)
    **{f"JointModelR{a}": ("revolute", False) for a in "XYZ"},
    "JointModelRevoluteUnaligned": ("revolute", False),
    **{f"JointModelRUB{a}": ("revolute", True) for a in "XYZ"},
    "JointModelRevoluteUnboundedUnaligned": ("revolute", True),
    **{f"JointModelP{a}": ("prismatic", False) for a in "XYZ"},
    "JointModelPrismaticUnaligned": ("prismatic", False),
    "JointModelPlanar": ("planar", False),
    "JointModelFreeFlyer": ("free", False),
}
_NQ: dict[JointKind, int] = {"revolute": 1, "prismatic": 1, "planar": 3, "free": 6}


class UnsupportedJointError(ReactdslError, ValueError):
    """A joint type this module cannot express in flat coordinates."""


@dataclass(frozen=True, eq=False)
class JointInfo:
    """One pinocchio joint, as seen in our flat coordinates."""

    id: int  # pinocchio joint index (>= 1)
    name: str
    parent: int  # pinocchio parent joint index (0 = universe)
    kind: JointKind
    continuous: bool  # revolute without limits; (cos, sin) in pinocchio's q
    axis: np.ndarray | None  # unit axis in the joint frame (revolute / prismatic)
    q_index: int  # first coordinate in our q
    nq: int  # our coordinate count: 1, 3 or 6
    pin_idx_q: int
    pin_idx_v: int


def _joint_info(model: pin.Model, jid: int, q_index: int) -> JointInfo:
    jm = model.joints[jid]
    short = jm.shortname()
    if short not in _KINDS:
        raise UnsupportedJointError(
            f"joint {model.names[jid]!r} has type {short}; supported: {', '.join(_KINDS)}"
        )
    kind, continuous = _KINDS[short]
    axis = None
    if kind in ("revolute", "prismatic"):
        jd = jm.createData()
        jm.calc(jd, pin.neutral(model)[jm.idx_q : jm.idx_q + jm.nq])
        S = np.asarray(jd.S).reshape(6)  # motion subspace: (linear, angular)
        axis = S[3:] if kind == "revolute" else S[:3]
        axis = np.array([snap(float(a), 1e-12) for a in axis / np.linalg.norm(axis)])
    return JointInfo(jid, model.names[jid], int(model.parents[jid]), kind, continuous, axis,
                     q_index, _NQ[kind], jm.idx_q, jm.idx_v)


def _rz(c: float, s: float) -> np.ndarray:
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class SymbolicKinematics:
    """Forward kinematics of a ``pin.Model`` as CasADi SX expressions of our flat ``q``.

    Expressions built for the same ``q`` object (``is``) share every joint pose, so asking for
    many frames one by one costs no more than asking for them together. ``snap_tol`` rounds constant
    placement entries within ``snap_tol`` of 0 or ±1 (keeps expressions sparse; error ≤ it).
    """

    def __init__(self, model: pin.Model, *, snap_tol: float = 1e-12) -> None:
        self.model = model
        joints: list[JointInfo] = []
        k = 0
        for jid in range(1, model.njoints):
            joints.append(_joint_info(model, jid, k))
            k += joints[-1].nq
        self.joints: tuple[JointInfo, ...] = tuple(joints)
        self.nq: int = k
        self._placements = [constant_pose(M.rotation, M.translation, snap_tol)
                            for M in model.jointPlacements]
        self._frame_placements = [constant_pose(f.placement.rotation, f.placement.translation,
                                                snap_tol) for f in model.frames]
        self._cache: tuple[object, list[ca.SX], dict[int, Pose]] | None = None
        self._functions: dict[tuple[str, int], ca.Function] = {}

    # ---- names and indices -------------------------------------------------------------------
    @property
    def coordinate_names(self) -> list[str]:
        """One name per coordinate of our ``q`` (``<joint>`` or ``<joint>/<x|y|z|roll|...>``)."""
        sub = {"planar": ("x", "y", "yaw"), "free": ("x", "y", "z", "roll", "pitch", "yaw")}
        return [n for j in self.joints
                for n in ([j.name] if j.nq == 1 else [f"{j.name}/{s}" for s in sub[j.kind]])]

    def joint(self, joint: str | int) -> JointInfo:
        """The joint by name or pinocchio index."""
        jid = joint if isinstance(joint, int) else self._lookup(joint, list(self.model.names),
                                                                 "joint")
        if not 1 <= jid < self.model.njoints:
            raise KeyError(f"no joint with index {jid} (universe has no coordinates)")
        return self.joints[jid - 1]

    def q_slice(self, joint: str | int) -> slice:
        """The coordinates of ``joint`` in our ``q``."""
        j = self.joint(joint)
        return slice(j.q_index, j.q_index + j.nq)

    def frame_id(self, frame: str | int) -> int:
        """Pinocchio frame index by name (the first frame of that name) or index."""
        if isinstance(frame, int):
            if not 0 <= frame < self.model.nframes:
                raise KeyError(f"no frame with index {frame}")
            return frame
        return self._lookup(frame, [f.name for f in self.model.frames], "frame")

    @staticmethod
    def _lookup(name: str, names: list[str], what: str) -> int:
        if name in names:
            return names.index(name)
        close = difflib.get_close_matches(name, names, n=3)
        hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
        raise KeyError(f"unknown {what} {name!r}{hint}")

    # ---- coordinate maps (numeric) ----------------------------------------------------------
    def to_pin_q(self, q: np.ndarray) -> np.ndarray:
        """Our flat ``q`` (nq,) -> pinocchio's configuration (model.nq,)."""
        q = self._check_numeric(q, self.nq)
        out = np.zeros(self.model.nq)
        for j in self.joints:
            x, i = q[j.q_index : j.q_index + j.nq], j.pin_idx_q
            if j.kind == "planar":
                out[i : i + 4] = [x[0], x[1], np.cos(x[2]), np.sin(x[2])]
            elif j.kind == "free":
                quat = pin.Quaternion(pin.rpy.rpyToMatrix(*x[3:])).coeffs()  # (x, y, z, w)
                out[i : i + 7] = np.concatenate([x[:3], quat])
            elif j.continuous:
                out[i : i + 2] = [np.cos(x[0]), np.sin(x[0])]
            else:
                out[i] = x[0]
        return out

    def from_pin_q(self, q_pin: np.ndarray) -> np.ndarray:
        """Pinocchio's q -> our flat ``q``; angles in (-π, π], rpy via ``matrixToRpy``."""
        q_pin = self._check_numeric(q_pin, self.model.nq)
        out = np.zeros(self.nq)
        for j in self.joints:
            x, k = q_pin[j.pin_idx_q :], j.q_index
            if j.kind == "planar":
                out[k : k + 3] = [x[0], x[1], np.arctan2(x[3], x[2])]
            elif j.kind == "free":
                R = pin.XYZQUATToSE3(x[:7]).rotation
                out[k : k + 6] = np.concatenate([x[:3], pin.rpy.matrixToRpy(R)])
            elif j.continuous:
                out[k] = np.arctan2(x[1], x[0])
            else:
                out[k] = x[0]
        return out

    def velocity_map(self, q: np.ndarray) -> np.ndarray:
        """``T(q)`` (model.nv x nq) with pinocchio's velocity ``v = T(q) q̇``.

        Planar: ``(v_x, v_y) = Rz(yaw)ᵀ (ẋ, ẏ)``, ``ω = yaẇ`` (pinocchio's v is local). Free:
        ``v = Rᵀ ṗ``, ``ω_local = Rᵀ E ṙpy`` with ``E = [Rz Ry e_x, Rz e_y, e_z]``.
        """
        q = self._check_numeric(q, self.nq)
        T = np.zeros((self.model.nv, self.nq))
        for j in self.joints:
            x, k, v = q[j.q_index : j.q_index + j.nq], j.q_index, j.pin_idx_v
            if j.kind == "planar":
                T[v : v + 2, k : k + 2] = _rz(np.cos(x[2]), np.sin(x[2]))[:2, :2].T
                T[v + 2, k + 2] = 1.0
            elif j.kind == "free":
                Rz, Ry = _rz(np.cos(x[5]), np.sin(x[5])), pin.rpy.rpyToMatrix(0.0, x[4], 0.0)
                E = np.column_stack([Rz @ Ry[:, 0], Rz[:, 1], [0.0, 0.0, 1.0]])
                Rt = pin.rpy.rpyToMatrix(*x[3:]).T
                T[v : v + 3, k : k + 3] = Rt
                T[v + 3 : v + 6, k + 3 : k + 6] = Rt @ E
            else:
                T[v, k] = 1.0
        return T

    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` in our ``q`` from the model; ±inf for continuous/planar/free."""
        lo, hi = np.full(self.nq, -np.inf), np.full(self.nq, np.inf)
        for j in self.joints:
            if j.nq == 1 and not j.continuous:
                lo[j.q_index] = self.model.lowerPositionLimit[j.pin_idx_q]
                hi[j.q_index] = self.model.upperPositionLimit[j.pin_idx_q]
        return lo, hi

    @staticmethod
    def _check_numeric(x: np.ndarray, n: int) -> np.ndarray:
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.size != n:
            raise ValueError(f"expected a configuration of size {n}, got {x.size}")
        return x

    # ---- symbolic kinematics -----------------------------------------------------------------
    def _joint_motion(self, j: JointInfo, x: list[ca.SX]) -> Pose:
        """``Mj(q_j)``: the joint's own motion in its frame."""
        if j.kind == "revolute":
            return Pose(axis_rotation(j.axis, ca.cos(x[0]), ca.sin(x[0])), (0.0, 0.0, 0.0))
        if j.kind == "prismatic":
            return Pose(IDENTITY.R, tuple(mul(float(a), x[0]) for a in j.axis))
        if j.kind == "planar":
            c, s = ca.cos(x[2]), ca.sin(x[2])
            return Pose((c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0), (x[0], x[1], 0.0))
        return Pose(rpy_rotation(x[3], x[4], x[5]), (x[0], x[1], x[2]))

    def _pose_sym(self, jid: int, q: ca.SX) -> Pose:
        """``oMi`` for joint ``jid`` as a scalar Pose, memoised per ``q`` object."""
        if self._cache is None or self._cache[0] is not q:
            if q.shape != (self.nq, 1):
                raise ValueError(f"q must be {self.nq}x1, got {q.shape}")
            self._cache = (q, [q[k] for k in range(self.nq)], {0: IDENTITY})
        _, qs, poses = self._cache
        chain, up = [], jid
        while up not in poses:
            chain.append(up)
            up = self.joints[up - 1].parent
        for i in reversed(chain):
            j = self.joints[i - 1]
            base = compose(poses[j.parent], self._placements[i])
            poses[i] = compose(base, self._joint_motion(j, qs[j.q_index : j.q_index + j.nq]))
        return poses[jid]

    def _frame_sym(self, fid: int, q: ca.SX) -> Pose:
        return compose(self._pose_sym(self.model.frames[fid].parentJoint, q),
                       self._frame_placements[fid])

    def joint_pose(self, joint: str | int, q: ca.SX | ca.MX | np.ndarray) -> PoseOut:
        """World pose ``(p [m] 3x1, R 3x3)`` of a joint frame (after its motion). Universe: id 0."""
        jid = 0 if joint in (0, "universe") else self.joint(joint).id
        if isinstance(q, ca.SX):
            return to_casadi(self._pose_sym(jid, q))
        return self._via_function(("joint", jid), lambda s: to_casadi(self._pose_sym(jid, s)), q)

    def frame_pose(self, frame: str | int, q: ca.SX | ca.MX | np.ndarray) -> PoseOut:
        """World pose ``(p [m] 3x1, R 3x3)`` of a frame: ``oMf = oMparent · placement``.

        SX in, SX out (shared subexpressions); MX or numeric in: an SX Function is applied.
        """
        fid = self.frame_id(frame)
        if isinstance(q, ca.SX):
            return to_casadi(self._frame_sym(fid, q))
        return self._via_function(("frame", fid), lambda s: to_casadi(self._frame_sym(fid, s)), q)

    def frame_jacobian(self, frame: str | int, q: ca.SX) -> ca.SX:
        """6 x nq Jacobian w.r.t. our q̇: rows ``∂p/∂q`` then ω, ``[ω_k]× = ∂R/∂q_k Rᵀ``."""
        p, R = self.frame_pose(frame, q)
        return ca.vertcat(ca.jacobian(p, q), angular_jacobian(R, q))

    def casadi_function(self, frames: list[str | int] | None = None, *, jacobian: bool = False,
                        name: str = "fk") -> ca.Function:
        """``q (nq) -> p (3 x n), R (3 x 3n)`` [, ``J (6n x nq)``] for ``frames`` (default: all).

        Column k of ``p`` and block ``R[:, 3k:3k+3]`` are frame k's pose; ``J[6k:6k+6]`` its
        Jacobian as in :meth:`frame_jacobian`.
        """
        fids = [self.frame_id(f) for f in (frames if frames is not None
                                           else range(self.model.nframes))]
        q = ca.SX.sym("q", self.nq)
        poses = [self.frame_pose(f, q) for f in fids]
        outs = [ca.horzcat(*[p for p, _ in poses]), ca.horzcat(*[R for _, R in poses])]
        names = ["p", "R"]
        if jacobian:
            outs.append(ca.vertcat(*[ca.vertcat(ca.jacobian(p, q), angular_jacobian(R, q))
                                     for p, R in poses]))
            names.append("J")
        return ca.Function(name, [q], outs, ["q"], names)

    def _via_function(self, key: tuple[str, int], build: Callable[[ca.SX], tuple[ca.SX, ca.SX]],
                      q: ca.MX | np.ndarray) -> PoseOut:
        """Apply a cached SX Function of ``build`` to MX or numeric ``q``."""
        if key not in self._functions:
            s = ca.SX.sym("q", self.nq)
            self._functions[key] = ca.Function(f"{key[0]}_{key[1]}", [s], list(build(s)))
        out = self._functions[key](q if isinstance(q, ca.MX) else self._check_numeric(q, self.nq))
        if isinstance(q, ca.MX):
            return out
        return tuple(np.asarray(o, dtype=float) for o in out)


def angular_jacobian(R: ca.SX, q: ca.SX) -> ca.SX:
    """3 x nq world angular Jacobian from a rotation expression: ``[ω_k]× = ∂R/∂q_k Rᵀ``.

    ``ω_x = Σ_m ∂R[2,m] R[1,m]``, ``ω_y = Σ_m ∂R[0,m] R[2,m]``, ``ω_z = Σ_m ∂R[1,m] R[0,m]``.
    """
    dR = ca.jacobian(ca.vec(R), q)  # row i + 3m is ∂R[i, m]/∂q (column-major vec)

    def w(a: int, b: int) -> ca.SX:
        return sum(dR[a + 3 * m, :] * R[b, m] for m in range(3))

    return ca.vertcat(w(2, 1), w(0, 2), w(1, 0))
