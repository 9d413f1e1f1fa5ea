"""SymbolicKinematics against pinocchio, numerically.

Compared, for 20 random q per model, over every frame:
- poses: ``p``, ``R`` vs ``pin.forwardKinematics`` + ``pin.updateFramePlacements`` (1e-9);
- Jacobians: ours (``ca.jacobian`` of p; ω from ``∂R/∂q Rᵀ``) vs
  ``pin.computeFrameJacobian(..., LOCAL_WORLD_ALIGNED) @ T(q)`` (1e-9), where ``T`` maps our q̇
  to pinocchio's v. For revolute/prismatic-only models ``T`` is asserted to be the identity, so
  that comparison is direct; for continuous / planar / free joints ``T`` is itself checked
  against ``pin.difference`` and the Jacobian also against central finite differences of
  pinocchio's own poses through ``to_pin_q`` (1e-6).
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from reactdsl.spec.urdf import package_dir
from reactdsl.world.kinematics import SymbolicKinematics, UnsupportedJointError

ROBOTS = package_dir("example-robot-data") / "robots"

URDFS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None),
    "panda": ("panda_description/urdf/panda.urdf", None),
    "pr2": ("pr2_description/urdf/pr2.urdf", None),
    "pr2_planar": ("pr2_description/urdf/pr2.urdf", "planar"),
    "ur5_free": ("ur_description/urdf/ur5_robot.urdf", "free"),
}
N_Q, TOL = 20, 1e-9


def _hand_built() -> pin.Model:
    """Every supported joint type, random axes and placements, a base offset, a 2nd root."""
    rng = np.random.default_rng(7)
    pin.seed(7)

    def axis() -> np.ndarray:
        a = rng.normal(size=3)
        return a / np.linalg.norm(a)

    m = pin.Model()
    joints = [pin.JointModelPlanar(), pin.JointModelRevoluteUnaligned(axis()),
              pin.JointModelPrismaticUnaligned(axis()), pin.JointModelRUBY(), pin.JointModelRUBZ(),
              pin.JointModelRevoluteUnboundedUnaligned(), pin.JointModelPX(), pin.JointModelRX(),
              pin.JointModelPZ(), pin.JointModelRY()]
    parent = 0
    for i, jm in enumerate(joints):
        parent = m.addJoint(parent, jm, pin.SE3.Random(), f"j{i}")
        m.addFrame(pin.Frame(f"f{i}", parent, pin.SE3.Random(), pin.FrameType.OP_FRAME))
    ff = m.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Random(), "ff")
    tip = m.addJoint(ff, pin.JointModelRZ(), pin.SE3.Random(), "ff_rz")
    m.addFrame(pin.Frame("ff_tip", tip, pin.SE3.Random(), pin.FrameType.OP_FRAME))
    m.addFrame(pin.Frame("fixed_in_world", 0, pin.SE3.Random(), pin.FrameType.OP_FRAME))
    return m


@cache
def setup(case: str) -> tuple[pin.Model, SymbolicKinematics, ca.Function]:
    """Model, kinematics and the all-frames Function (with Jacobians), built once per case."""
    if case == "hand_built":
        model = _hand_built()
    else:
        path, root = URDFS[case]
        roots = {"planar": pin.JointModelPlanar(), "free": pin.JointModelFreeFlyer()}
        model = (pin.buildModelFromUrdf(str(ROBOTS / path), roots[root]) if root
                 else pin.buildModelFromUrdf(str(ROBOTS / path)))
    kin = SymbolicKinematics(model)
    return model, kin, kin.casadi_function(jacobian=True)


def sample_q(kin: SymbolicKinematics, rng: np.random.Generator) -> np.ndarray:
    """Uniform within finite joint limits, else angles in (-π, π) and translations in (-1, 1) m."""
    lo, hi = kin.position_limits()
    finite = (np.abs(lo) < 1e3) & (np.abs(hi) < 1e3)
    q = rng.uniform(-np.pi, np.pi, kin.nq)
    q[finite] = rng.uniform(lo[finite], hi[finite])
    for j in kin.joints:
        if j.kind in ("planar", "free"):
            q[j.q_index : j.q_index + (2 if j.kind == "planar" else 3)] = rng.uniform(-1, 1)
        if j.kind == "free":  # pitch in (-π/2, π/2) keeps rpy <-> matrix one-to-one
            q[j.q_index + 4] = rng.uniform(-1.5, 1.5)
    return q


ALL = [*URDFS, "hand_built"]


@pytest.mark.parametrize("case", ALL)
def test_poses_match_pinocchio(case: str) -> None:
    model, kin, fk = setup(case)
    data, rng = model.createData(), np.random.default_rng(0)
    err_p = err_r = 0.0
    for _ in range(N_Q):
        q = sample_q(kin, rng)
        pin.forwardKinematics(model, data, kin.to_pin_q(q))
        pin.updateFramePlacements(model, data)
        P, R, _ = (np.asarray(x) for x in fk(q))
        for f in range(model.nframes):
            err_p = max(err_p, np.abs(P[:, f] - data.oMf[f].translation).max())
            err_r = max(err_r, np.abs(R[:, 3 * f : 3 * f + 3] - data.oMf[f].rotation).max())
    print(f"{case}: max |Δp| = {err_p:.1e} m, max |ΔR| = {err_r:.1e}")
    assert err_p < TOL and err_r < TOL


@pytest.mark.parametrize("case", ALL)
def test_jacobians_match_pinocchio(case: str) -> None:
    model, kin, fk = setup(case)
    data, rng = model.createData(), np.random.default_rng(1)
    simple = all(j.kind in ("revolute", "prismatic") and not j.continuous for j in kin.joints)
    err = 0.0
    for _ in range(N_Q):
        q = sample_q(kin, rng)
        qp, T = kin.to_pin_q(q), kin.velocity_map(q)
        if simple:
            assert np.array_equal(T, np.eye(kin.nq))
        J = np.asarray(fk(q)[2])
        for f in range(model.nframes):
            J_pin = pin.computeFrameJacobian(model, data, qp, f, pin.LOCAL_WORLD_ALIGNED)
            err = max(err, np.abs(J[6 * f : 6 * f + 6] - J_pin @ T).max())
    print(f"{case}: max |ΔJ| = {err:.1e}")
    assert err < TOL


@pytest.mark.parametrize("case", ["pr2_planar", "ur5_free", "hand_built"])
def test_velocity_map_and_finite_differences(case: str) -> None:
    """T(q) q̇ = pin.difference(q, q + h q̇)/h; Jacobians = central differences of pin's poses."""
    model, kin, fk = setup(case)
    data, rng, h = model.createData(), np.random.default_rng(2), 1e-6

    def poses(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pin.framesForwardKinematics(model, data, kin.to_pin_q(q))
        return (np.array([f.translation for f in data.oMf]),
                np.array([f.rotation for f in data.oMf]))

    err_t = err_j = 0.0
    for _ in range(3):
        q, dq = sample_q(kin, rng), rng.normal(size=kin.nq)
        v = pin.difference(model, kin.to_pin_q(q - h * dq), kin.to_pin_q(q + h * dq)) / (2 * h)
        err_t = max(err_t, np.abs(kin.velocity_map(q) @ dq - v).max())
        J = np.asarray(fk(q)[2]).reshape(model.nframes, 6, kin.nq)
        _, R0 = poses(q)
        for k in range(kin.nq):
            e = np.zeros(kin.nq)
            e[k] = h
            (pa, Ra), (pb, Rb) = poses(q + e), poses(q - e)
            W = np.einsum("fij,fkj->fik", (Ra - Rb) / (2 * h), R0)  # [ω]× = Ṙ Rᵀ
            w = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1)
            err_j = max(err_j, np.abs(J[:, :3, k] - (pa - pb) / (2 * h)).max(),
                        np.abs(J[:, 3:, k] - w).max())
    print(f"{case}: max |T q̇ - v| = {err_t:.1e}, max |J - J_fd| = {err_j:.1e}")
    assert err_t < 1e-6 and err_j < 1e-6


@pytest.mark.parametrize("case", ["pr2_planar", "ur5_free", "hand_built"])
def test_coordinate_maps_round_trip(case: str) -> None:
    model, kin, _ = setup(case)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = sample_q(kin, rng)
        assert np.allclose(kin.from_pin_q(kin.to_pin_q(q)), q, atol=1e-12)
        qp = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        back = kin.to_pin_q(kin.from_pin_q(qp))
        assert np.allclose(pin.difference(model, qp, back), 0.0, atol=1e-12)


def test_symbolic_mx_and_numeric_inputs_agree() -> None:
    model, kin, fk = setup("pr2")
    q = sample_q(kin, np.random.default_rng(4))
    f = kin.frame_id("r_gripper_tool_frame")
    p_ref = np.asarray(fk(q)[0])[:, f]
    p_np, R_np = kin.frame_pose("r_gripper_tool_frame", q)
    qmx = ca.MX.sym("q", kin.nq)
    p_mx, _ = kin.frame_pose("r_gripper_tool_frame", qmx)
    qsx = ca.SX.sym("q", kin.nq)
    p_sx, _ = kin.frame_pose(f, qsx)
    J = kin.frame_jacobian(f, qsx)
    assert J.shape == (6, kin.nq)
    for p in (p_np, ca.Function("a", [qmx], [p_mx])(q), ca.Function("b", [qsx], [p_sx])(q)):
        assert np.allclose(np.asarray(p).ravel(), p_ref, atol=1e-12)
    assert R_np.shape == (3, 3)
    p_j, _ = kin.joint_pose("r_wrist_roll_joint", q)
    assert p_j.shape == (3, 1)


def test_frames_on_universe_are_constant_and_names_help() -> None:
    model, kin, _ = setup("hand_built")
    p, R = kin.frame_pose("fixed_in_world", ca.SX.sym("q", kin.nq))
    M = model.frames[kin.frame_id("fixed_in_world")].placement
    assert p.is_constant() and R.is_constant()
    assert np.allclose(np.asarray(ca.evalf(p)).ravel(), M.translation)
    assert np.allclose(np.asarray(ca.evalf(R)), M.rotation)
    with pytest.raises(KeyError, match="did you mean 'ff_tip'"):
        kin.frame_id("ff_tp")
    assert kin.q_slice("ff") == slice(kin.joint("ff").q_index, kin.joint("ff").q_index + 6)
    assert len(kin.coordinate_names) == kin.nq


def test_unsupported_joint_fails_clearly() -> None:
    m = pin.Model()
    m.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(UnsupportedJointError, match="'ball' has type JointModelSpherical"):
        SymbolicKinematics(m)
