"""The log-map rotation error against pinocchio's log3, across the whole angle range."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from reactdsl.graph.rotations import direction_error, not_flipped, rotation_error

_E = ca.SX.sym("e", 3, 3)
_LOG = ca.Function("log", [_E], [rotation_error(_E)])
_JAC = ca.Function("dlog", [_E], [ca.jacobian(rotation_error(_E), _E)])


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    return pin.exp3(angle * axis / np.linalg.norm(axis))


def test_matches_log3_from_zero_to_near_flip() -> None:
    rng = np.random.default_rng(0)
    for angle in [0.0, 1e-9, 1e-5, 0.013, 0.5, 1.5, 2.5, 3.0, 3.1, 3.14]:
        r = _rot(rng.normal(size=3), angle)
        np.testing.assert_allclose(np.asarray(_LOG(r)).ravel(), pin.log3(r), atol=1e-8)


def test_finite_with_finite_jacobian_everywhere() -> None:
    for angle in [0.0, 1e-4, np.pi - 1e-6, np.pi]:
        r = _rot(np.array([0.3, -1.0, 0.2]), angle)
        assert np.all(np.isfinite(np.asarray(_LOG(r))))
        assert np.all(np.isfinite(np.asarray(_JAC(r))))


def test_damped_dynamics_turn_away_from_the_flip() -> None:
    """Driving the error to zero from 170° lowers the angle (the vee error sin θ·a would
    raise it towards 180°, where it also vanishes)."""
    axis = np.array([0.0, 0.0, 1.0])
    angle = np.deg2rad(170.0)
    for _ in range(200):
        r = _rot(axis, angle)
        f = np.asarray(_LOG(r)).ravel()
        angle -= 0.01 * f @ axis  # gradient step on ½|f|² along the axis
    assert angle < np.deg2rad(160.0)
    assert float(ca.Function("nf", [_E], [not_flipped(_E)])(_rot(axis, angle))) < 0.99


def test_direction_error_is_the_angle_between_axes() -> None:
    fn = ca.Function("dir", [_E], [direction_error(_E, 2)])
    for angle in [0.0, 0.3, 2.0, 3.1]:
        r = _rot(np.array([1.0, 0.0, 0.0]), angle)
        np.testing.assert_allclose(np.linalg.norm(np.asarray(fn(r)).ravel()), angle, atol=1e-8)
