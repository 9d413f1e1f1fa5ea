"""Rigid transforms from DSL poses (pinocchio SE3; rotations R = Rz(yaw) Ry(pitch) Rx(roll))."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..spec.common import PoseFields


def rotation(rpy: tuple[float, float, float]) -> np.ndarray:
    """3x3 rotation matrix of fixed-axis roll, pitch, yaw (rad)."""
    return pin.rpy.rpyToMatrix(*rpy)


def se3(pose: PoseFields) -> pin.SE3:
    """The transform of an inline pose: ``xyz`` (m) and ``rpy`` or ``quat``."""
    return pin.SE3(rotation(pose.rotation_rpy()), np.asarray(pose.xyz, dtype=float))
